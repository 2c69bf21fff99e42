"""Solver-log parsing: simulated time, Courant number, cost, and the signs of a failed run."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

_TIME = re.compile(r"^Time = ([-+0-9.eE]+)\s*$")
_CO = re.compile(r"^Courant Number mean: (\S+) max: (\S+)")
_EXEC = re.compile(r"^ExecutionTime = (\S+) s\s+ClockTime = (\S+) s")
_NAN = re.compile(r"\b(nan|-nan|inf)\b", re.IGNORECASE)
_FRAME = re.compile(r"^\[\d+\] #\d+\s+(Foam::[\w:<>, ]+?)\(")
_FINAL = re.compile(r"Final residual = (\S+?),")
# A linear solver whose final residual ends this far above 1 has diverged: the next step's
# floating point exception (exit code 136) would hide where it started.
DIVERGED_RESIDUAL = 1e10


@dataclass
class LogState:
    """What a solver log has said so far; feed() it lines as they arrive."""

    time: float | None = None
    dt: float | None = None  # the last step's size, from consecutive times
    steps: int = 0
    co_mean: float | None = None
    co_max: float | None = None
    co_max_seen: float = 0.0
    execution_s: float | None = None
    clock_s: float | None = None
    fatal: str | None = None
    fatal_line: int | None = None
    nan_line: int | None = None
    nan_text: str | None = None
    ended: bool = False
    fpe_frame: str | None = None  # the function a trapped floating point exception hit
    fpe_line: int | None = None
    lines: int = 0
    _fatal_buf: list[str] = field(default_factory=list)

    def feed(self, line: str) -> None:
        self.lines += 1
        s = line.strip()
        if self.fatal is not None and len(self._fatal_buf) < 12:
            if s:
                self._fatal_buf.append(s)
                self.fatal = " | ".join(self._fatal_buf)
            return
        if "FOAM FATAL" in s:
            self.fatal = s
            self._fatal_buf = [s]
            self.fatal_line = self.lines
            return
        if "sigFpe::sigHandler" in s:
            self.fpe_line = self.lines
            return
        if self.fpe_line is not None and self.fpe_frame is None:
            m = _FRAME.match(s)
            if m and "error::" not in m.group(1):
                self.fpe_frame = m.group(1)
            return
        m = _TIME.match(s)
        if m:
            t = float(m.group(1))
            if self.time is not None:
                self.dt = t - self.time
            self.time = t
            self.steps += 1
            return
        m = _CO.match(s)
        if m:
            self.co_mean, self.co_max = _float(m.group(1)), _float(m.group(2))
            if math.isfinite(self.co_max):
                self.co_max_seen = max(self.co_max_seen, self.co_max)
            if not (math.isfinite(self.co_mean) and math.isfinite(self.co_max)):
                self._nan(s)
            return
        m = _EXEC.match(s)
        if m:
            self.execution_s, self.clock_s = float(m.group(1)), float(m.group(2))
            return
        if ("residual" in s or "continuity" in s or "bounding" in s) and _NAN.search(s):
            self._nan(s)
            return
        m = _FINAL.search(s)
        if m and _float(m.group(1)) > DIVERGED_RESIDUAL:
            self._nan(s)
            return
        if s == "End":
            self.ended = True

    def _nan(self, s: str) -> None:
        if self.nan_line is None:
            self.nan_line, self.nan_text = self.lines, s


def _float(s: str) -> float:
    try:
        return float(s)
    except ValueError:
        return math.nan


def parse_log(text: str) -> LogState:
    st = LogState()
    for line in text.splitlines():
        st.feed(line)
    return st

"""The OpenFOAM processes a runner starts: signals forwarded, nothing left running.

Each step runs in a session of its own (so a terminal's Ctrl-C reaches the runner alone, and
the runner decides), and dies with the runner (PR_SET_PDEATHSIG). Open MPI puts every rank in
a process group of its own, so stopping a step signals its whole session: mpirun and ranks.

SIGINT and SIGTERM follow outdirs.interrupts, with the runner deferring: they raise
Interrupted only while a step runs (armed()); a signal during bookkeeping (run.json) is kept
and raised once that is written. A second signal while shutting down neither raises nor is
lost (interrupts.repeated()): it makes the stop use SIGKILL at once.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from outdirs import interrupts
from outdirs.interrupts import Interrupted, raise_pending

__all__ = ["Interrupted", "install", "interruptions", "armed", "raise_pending", "start", "stop",
           "session_pids", "start_time", "pids_in"]

# How long a stopped step may take to exit before it is killed.
STOP_TIMEOUT_S = 20.0
_PR_SET_PDEATHSIG = 1


def install() -> None:
    """The runner's signal handling for the rest of the process (the command line's run)."""
    interrupts.install(deferred=True)


@contextlib.contextmanager
def interruptions() -> Iterator[None]:
    """The runner's signal handling while the body runs; the caller's handlers are restored
    after. Under a caller's own interrupts.handling() or install() (the study's, a
    benchmark's) the body defers as well, and a signal kept in it is raised at its end."""
    with interrupts.handling(deferred=True), interrupts.deferred():
        yield


# A step: a signal raises Interrupted in it (one that came before is raised at its entry).
armed = interrupts.interruptible


try:  # looked up here, so that the child between fork and exec only calls it
    _prctl = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):  # not Linux: a killed runner's step then runs on
    _prctl = None


def _die_with_parent() -> None:
    # Runs in the child between fork and exec: a SIGKILLed runner still takes its step along.
    if _prctl is not None:
        _prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def start(cmd: list[str], cwd: Path, log: IO, env: dict[str, str]) -> subprocess.Popen:
    """A step in a session of its own, writing to the open file log."""
    return subprocess.Popen(cmd, cwd=cwd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            start_new_session=True, preexec_fn=_die_with_parent)


def _stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    # The command name may hold spaces and parentheses: fields start after the last ')'.
    return text[text.rindex(")") + 2:].split()


def session_pids(sid: int) -> list[int]:
    """Live (not zombie) processes of session sid."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            st = _stat(int(entry))
            if st is not None and st[0] != "Z" and int(st[3]) == sid:
                out.append(int(entry))
    return out


def start_time(pid: int) -> int | None:
    """The kernel's start time of pid (clock ticks since boot): with the pid, it names one
    process even after the pid is reused."""
    st = _stat(pid)
    return int(st[19]) if st is not None else None


def pids_in(directory: Path) -> list[tuple[int, str]]:
    """(pid, command) of every live process whose working directory is directory or below."""
    d = Path(directory).resolve()
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            cwd = Path(os.readlink(f"/proc/{entry}/cwd"))
            comm = Path(f"/proc/{entry}/comm").read_text().strip()
        except OSError:
            continue
        st = _stat(int(entry))
        if st is not None and st[0] != "Z" and (cwd == d or d in cwd.parents):
            out.append((int(entry), comm))
    return out


def _signal_all(pids: list[int], sig: int) -> None:
    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, sig)


def stop(proc: subprocess.Popen, sig: int = signal.SIGTERM,
         timeout: float = STOP_TIMEOUT_S) -> None:
    """Send sig to the step's whole session and wait until every process of it is gone,
    killing what is left after timeout (or at once on a second signal to the runner)."""
    sid = proc.pid
    _signal_all([proc.pid, *session_pids(sid)], sig)
    deadline = time.monotonic() + timeout
    killed = False
    while True:
        proc.poll()
        left = session_pids(sid)
        if proc.returncode is not None and not left:
            return
        if not killed and (interrupts.repeated() or time.monotonic() > deadline):
            _signal_all([proc.pid, *left], signal.SIGKILL)
            killed, deadline = True, time.monotonic() + 10.0
        elif killed and time.monotonic() > deadline:
            # Only a process stuck in the kernel outlives SIGKILL; waiting longer won't help.
            raise OSError(f"processes {left} of a stopped step did not exit after SIGKILL")
        time.sleep(0.05)

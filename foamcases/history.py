"""run.json: one entry per run of a case and their total.

An entry is "finished" or "stopped" (the solver ended before endTime), "failed" (with the
reason and the log's place) or "interrupted" (a signal, or a runner killed from outside).
Each names the log file that holds its run: when a log is moved aside for the next run
(log.pisoFoam -> log.pisoFoam.1), the entries naming it are renamed with it, and run.json is
written at once, so that it is right even if the runner is killed next.
"""

from __future__ import annotations

from pathlib import Path

from .logs import parse_log
from .records import RecordError, read_record, write_record


class History:
    def __init__(self, case: Path):
        self.path = Path(case) / "run.json"
        self.entries: list[dict] = []
        self.loaded = False

    def load(self) -> None:
        """Read run.json's history (RecordError naming it when damaged)."""
        if self.path.exists():
            entries = read_record(self.path).get("history", [])
            if not (isinstance(entries, list) and all(isinstance(e, dict) for e in entries)):
                raise RecordError(f"{self.path} is damaged (its \"history\" is not a list of "
                                  "entries): restore it from a copy, or move it aside")
            self.entries = entries
        self.loaded = True

    def log_moved(self, old: str, new: str) -> None:
        renamed = False
        for e in self.entries:
            if e.get("log") == old:
                e["log"] = new
                renamed = True
        if renamed:
            self.write()

    def add(self, entry: dict) -> None:
        self.entries.append(entry)
        self.write()

    def total(self) -> dict:
        return {k: round(sum(float(e.get(k) or 0) for e in self.entries), 3)
                if k != "steps" else sum(int(e.get(k) or 0) for e in self.entries)
                for k in ("steps", "wall_s", "cpu_s")}

    def write(self) -> None:
        if self.entries:
            write_record(self.path, {**self.entries[-1], "total": self.total(),
                                     "history": self.entries})


def entry_from_log(status: str, log: Path, np_: int, wall_s: float | None) -> dict:
    """The cost of a solver run from its log (one that ended without a SolverResult).
    wall_s: the runner's measure, else the log's ClockTime."""
    st = parse_log(log.read_text(errors="replace")) if log.exists() else parse_log("")
    return {"status": status, "cells": None, "ranks": np_, "steps": st.steps,
            "end_time": st.time, "wall_s": round(wall_s if wall_s is not None
                                                 else (st.clock_s or 0.0), 3),
            "cpu_s": round((st.execution_s or 0.0) * np_, 3), "total_wall_s": None,
            "co_max_seen": st.co_max_seen, "dt": st.dt, "log": log.name}

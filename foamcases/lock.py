"""One runner per case: .foamcases.lock, held while the runner lives (outdirs.lock: flock(2),
exclusive and non-blocking, which the kernel drops when its process dies, however it dies; a
lock file naming a process that is gone is taken over, with a message).

A case's Allrun (and job.slurm, which runs it) takes the same file with flock(1) and writes
nothing into it. So the file stays, emptied, after a run (removing a flocked file would let
two runners hold locks on different files), and an empty lock names "another process".
Because a solver could outlive a runner killed with SIGKILL (the runner makes its steps die
with it, but an mpirun rank left on its own keeps running), an OpenFOAM process still working
in the case refuses the lock too.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path

from outdirs import lock
from outdirs.lock import LockError

from .process import pids_in, start_time

__all__ = ["LOCK_NAME", "LockError", "openfoam_processes", "holder", "case_lock"]

LOCK_NAME = ".foamcases.lock"
# The commands a case's steps run (a comm is at most 15 characters).
OPENFOAM_COMMANDS = frozenset({"blockMesh", "checkMesh", "mapFields", "decomposePar",
                               "reconstructPar", "mpirun", "orterun", "orted"})
# How the messages name the holder of an empty lock (Allrun's) and a lock that is no record.
NOBODY = "another process (the lock file names none)"
UNREADABLE = "unreadable lock"


def openfoam_processes(case: Path) -> list[tuple[int, str]]:
    """OpenFOAM's processes (and MPI's) whose working directory is in the case."""
    return [(pid, comm) for pid, comm in pids_in(case)
            if comm in OPENFOAM_COMMANDS or comm.endswith("Foam")]


def holder(case: Path) -> str | None:
    """Who runs the case now (a description), or None."""
    who = lock.holder(Path(case) / LOCK_NAME, UNREADABLE)
    if who is not None:
        return lock.describe(who, NOBODY)
    procs = openfoam_processes(case)
    if procs:
        return "OpenFOAM processes " + ", ".join(f"{p} ({c})" for p, c in procs)
    return None


def case_lock(case: Path, log_fn: Callable[[str], None] = print
              ) -> AbstractContextManager[Path]:
    """Hold the case's lock for the body; LockError when it is held or the case is busy."""
    path = Path(case) / LOCK_NAME

    def busy(who: dict) -> LockError:
        return LockError(f"{case} is being run by {lock.describe(who, NOBODY)} (lock {path}): "
                         "wait for it to end, or stop it first")

    def idle() -> None:
        procs = openfoam_processes(case)
        if procs:
            names = ", ".join(f"{p} ({c})" for p, c in procs)
            raise LockError(f"{case}: OpenFOAM processes still run in it ({names}), started "
                            "by an earlier run or by Allrun: wait for them, or stop them first")

    return lock.held(path, busy, lambda msg: log_fn("  " + msg), remove=False, check=idle,
                     record={"start_time": start_time(os.getpid())}, must_write=True,
                     unreadable=UNREADABLE)

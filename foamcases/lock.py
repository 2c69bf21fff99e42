"""One runner per case: .foamcases.lock, held with flock(2) while the runner lives.

The kernel drops a flock when its process dies, however it dies, so a lock is never stuck:
a lock file naming a process that is gone is taken over, with a message. Because a solver
could outlive a runner killed with SIGKILL (the runner makes its steps die with it, but an
mpirun rank left on its own keeps running), an OpenFOAM process still working in the case
refuses the lock too. The file stays (empty) after a run: removing a flocked file would let
two runners hold locks on different files.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import json
import os
import socket
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

from .process import pids_in, start_time

LOCK_NAME = ".foamcases.lock"
# The commands a case's steps run (a comm is at most 15 characters).
OPENFOAM_COMMANDS = frozenset({"blockMesh", "checkMesh", "mapFields", "decomposePar",
                               "reconstructPar", "mpirun", "orterun", "orted"})


class LockError(RuntimeError):
    """The case is being run: by another runner or by OpenFOAM processes in it."""


def _describe(holder: dict) -> str:
    if not holder:
        return "another process (the lock file names none)"
    return (f"process {holder.get('pid')} on {holder.get('host')} "
            f"({holder.get('command')}, since {holder.get('started')})")


def _read(fd: int) -> dict:
    os.lseek(fd, 0, os.SEEK_SET)
    raw = os.read(fd, 65536)
    if not raw.strip():
        return {}
    try:
        data = json.loads(raw)
    except ValueError:
        return {"pid": "?", "host": "?", "command": "unreadable lock", "started": "?"}
    return data if isinstance(data, dict) else {}


def openfoam_processes(case: Path) -> list[tuple[int, str]]:
    """OpenFOAM's processes (and MPI's) whose working directory is in the case."""
    return [(pid, comm) for pid, comm in pids_in(case)
            if comm in OPENFOAM_COMMANDS or comm.endswith("Foam")]


def holder(case: Path) -> str | None:
    """Who runs the case now (a description), or None."""
    path = Path(case) / LOCK_NAME
    if path.exists():
        fd = os.open(path, os.O_RDONLY)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except BlockingIOError:
                return _describe(_read(fd))
            fcntl.flock(fd, fcntl.LOCK_UN)
        finally:
            os.close(fd)
    procs = openfoam_processes(case)
    if procs:
        return "OpenFOAM processes " + ", ".join(f"{p} ({c})" for p, c in procs)
    return None


@contextlib.contextmanager
def case_lock(case: Path, log_fn: Callable[[str], None] = print) -> Iterator[Path]:
    """Hold the case's lock for the body; LockError when it is held or the case is busy."""
    path = Path(case) / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    locked = False
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise LockError(f"{case} is being run by {_describe(_read(fd))} (lock {path}): "
                            "wait for it to end, or stop it first") from None
        locked = True
        old = _read(fd)
        procs = openfoam_processes(case)
        if procs:
            names = ", ".join(f"{p} ({c})" for p, c in procs)
            raise LockError(f"{case}: OpenFOAM processes still run in it ({names}), started "
                            "by an earlier run or by Allrun: wait for them, or stop them first")
        if old:
            log_fn(f"  the lock {path} of {_describe(old)} is stale (that process is gone): "
                   "taken over")
        me = {"pid": os.getpid(), "start_time": start_time(os.getpid()),
              "host": socket.gethostname(), "command": " ".join(sys.argv) or "python",
              "started": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(me) + "\n").encode(), 0)
        yield path
    finally:
        if locked:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)  # released: an empty lock names nobody
        os.close(fd)

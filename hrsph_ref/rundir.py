"""The run directory's life: which --out a run may write, its lock, its first summary.

A new run writes only into a directory that is empty, absent, or (with --force) an earlier
hrsph_ref run, which outdirs swaps out whole: never beside an earlier run's files. A resumed
run continues the directory's checkpoint in place. At its start the run writes summary.json
with "tool": "hrsph_ref" and "status": "running", so that a run killed by SIGKILL is still
recognised as one (to --force or --resume it).

The lock is the file .NAME.lock beside the directory, held with flock(2) for the whole run:
the kernel drops it when its process dies, however it dies, so a second run into the same
--out is refused while the first lives, and a lock file left by a killed run is taken over
with a message. Beside, not inside: a --force run swaps the directory out, and the lock must
cover that too.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import json
import os
import socket
import sys
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import outdirs

from . import output

TOOL = "hrsph_ref"


class LockError(RuntimeError):
    """Another live process writes the run directory."""


def lock_path(out: Path) -> Path:
    return out.with_name(f".{out.name}.lock")


def _read(fd: int) -> dict[str, Any]:
    os.lseek(fd, 0, os.SEEK_SET)
    raw = os.read(fd, 65536)
    try:
        data = json.loads(raw) if raw.strip() else {}
    except ValueError:
        return {"pid": "?", "command": "an unreadable lock file"}
    return data if isinstance(data, dict) else {}


def _describe(holder: Mapping[str, Any]) -> str:
    if not holder:
        return "another process"
    return (f"process {holder.get('pid')} on {holder.get('host', '?')} "
            f"({holder.get('command', '?')}, since {holder.get('started', '?')})")


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _busy(out: Path, path: Path, holder: Mapping[str, Any]) -> LockError:
    return LockError(f"--out {out} is being written by {_describe(holder)} (lock {path}): "
                     "wait for that run to end, or stop it first")


def holder(out: Path) -> dict[str, Any] | None:
    """Who holds out's lock now (the lock file's content), or None."""
    path = lock_path(out)
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _read(fd)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


@contextlib.contextmanager
def locked(out: Path, log: Callable[[str], None] = _log) -> Iterator[Path]:
    """Hold out's lock for the body; LockError if a live process holds it."""
    path = lock_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            who = _read(fd)
            os.close(fd)
            raise _busy(out, path, who) from None
        # The holder before us may have removed the file between our open and our flock:
        # then we hold a lock on a file nobody else sees; open the path again.
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        old = _read(fd)
        if old:
            log(f"the lock {path} of {_describe(old)} is stale (that process is gone): "
                "taken over")
        me = {"pid": os.getpid(), "host": socket.gethostname(),
              "command": " ".join(sys.argv) or "python",
              "started": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")}
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(me) + "\n").encode(), 0)
        except OSError:  # a full disk: the flock still holds, only the holder's name is lost
            pass
        yield path
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)  # while still held: a waiting opener sees another inode
        os.close(fd)


def check(out: Path | str, resume: bool, force: bool) -> Path:
    """The resolved --out if a run may write it (nothing is written); ValueError naming what
    is wrong otherwise."""
    if resume and force:
        raise ValueError("--resume and --force exclude each other: --resume continues the "
                         "run in --out, --force replaces it")
    p = outdirs.check_target(out, "--out")
    who = holder(p)
    if who is not None:  # first: what is in --out is another run's, still going
        raise _busy(p, lock_path(p), who)
    if resume:
        if not (p / output.CHECKPOINT).is_file():
            raise ValueError(f"resume: there is no checkpoint {p / output.CHECKPOINT}")
    else:
        outdirs.check_replaceable(p, "--out", TOOL, force)
    return p


def fresh(out: Path, force: bool) -> Path:
    """An empty directory at out, an earlier run swapped out first (see check)."""
    return outdirs.fresh_dir(out, "--out", TOOL, force)


def write_running(out: Path, case: str, parameters: Mapping[str, Any], t: float,
                  t_end: float) -> None:
    """summary.json of a run that has started: the marker of the directory until the run's
    own summary replaces it."""
    output.write_json(out / output.SUMMARY, {
        "tool": TOOL, "case": case, "status": "running",
        "reason": f"running since {_dt.datetime.now(_dt.UTC).isoformat(timespec='seconds')} "
                  f"(process {os.getpid()}); if that process is gone, it was killed: "
                  "--resume continues from the checkpoint",
        "parameters": parameters, "t": t, "t_end": t_end})

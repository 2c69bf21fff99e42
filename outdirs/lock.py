"""One writer at a time: a lock file held with flock(2), exclusive and non-blocking, for as
long as its holder lives.

The kernel drops a flock when its process dies, however it dies, so a lock is never stuck: a
lock file that names a process that is gone is stale and is taken over, with a message. The
holder writes its record into the file (JSON: pid, host, command, when it started), which
names it when the lock is refused. After its flock a holder checks that the path still leads
to the file it locked (a holder before it may have removed the file between the open and the
flock) and opens the path again if not.

Where the users differ, a parameter of held() says how:

- ``remove``: on release the file is removed, while still held, so that an opener waiting for
  it sees another inode; or it is emptied and kept (an empty lock names nobody). Kept when
  other programs take the same file by name with flock(1) (a case's Allrun): they do not
  look again, and a removed file would let two holders lock two files.
- ``check``: a refusal that needs the lock held first (OpenFOAM processes still working in a
  case), made before anything is written or reported.
- ``record``: more fields of the holder's record (the kernel's start time of its process).
- ``must_write``: a record that cannot be written (a full disk) raises the OSError, or (False)
  leaves the lock held and its holder unnamed.
- ``unreadable``, and describe()'s ``nobody``: what a lock file that is not a record, and an
  empty one, are called in the messages.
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

__all__ = ["LockError", "held", "holder", "describe"]

UNREADABLE = "an unreadable lock file"
NOBODY = "another process"


class LockError(RuntimeError):
    """Another live process holds the lock, or what it guards is in use."""


def _read(fd: int, unreadable: str) -> dict[str, Any]:
    os.lseek(fd, 0, os.SEEK_SET)
    raw = os.read(fd, 65536)
    if not raw.strip():
        return {}
    try:
        data = json.loads(raw)
    except ValueError:
        return {"pid": "?", "host": "?", "command": unreadable, "started": "?"}
    return data if isinstance(data, dict) else {}


def describe(record: Mapping[str, Any], nobody: str = NOBODY) -> str:
    """A holder's record as a message names it."""
    if not record:
        return nobody
    return (f"process {record.get('pid')} on {record.get('host', '?')} "
            f"({record.get('command', '?')}, since {record.get('started', '?')})")


def holder(path: Path, unreadable: str = UNREADABLE) -> dict[str, Any] | None:
    """The record in the lock file path if a live process holds its lock ({} if it wrote
    none), else None (no file, or nobody holds it)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _read(fd, unreadable)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def _open_locked(path: Path, busy: Callable[[dict[str, Any]], BaseException],
                 unreadable: str) -> int:
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                who = _read(fd, unreadable)
            finally:
                os.close(fd)
            raise busy(who) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)  # a lock on a file nobody else sees: open the path again


@contextlib.contextmanager
def held(path: Path, busy: Callable[[dict[str, Any]], BaseException],
         log: Callable[[str], None], *, remove: bool = True,
         check: Callable[[], None] | None = None, record: Mapping[str, Any] | None = None,
         must_write: bool = False, unreadable: str = UNREADABLE) -> Iterator[Path]:
    """Hold the lock file path for the body. If a live process holds it, busy(its record) is
    raised; a stale record is reported through log. The keyword parameters are the ones the
    module's docstring lists."""
    fd = _open_locked(Path(path), busy, unreadable)
    try:
        old = _read(fd, unreadable)
        if check is not None:
            check()
        if old:
            log(f"the lock {path} of {describe(old)} is stale (that process is gone): "
                "taken over")
        me = {"pid": os.getpid(), **(record or {}), "host": socket.gethostname(),
              "command": " ".join(sys.argv) or "python",
              "started": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")}
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(me) + "\n").encode(), 0)
        except OSError:
            if must_write:
                raise
        yield Path(path)
    finally:
        with contextlib.suppress(OSError):
            if remove:
                os.unlink(path)  # while still held: a waiting opener sees another inode
            else:
                os.ftruncate(fd, 0)  # released: an empty lock names nobody
        os.close(fd)

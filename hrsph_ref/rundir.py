"""The run directory's life: which --out a run may write, its lock, its first summary.

A new run writes only into a directory that is empty, absent, or (with --force) an earlier
hrsph_ref run, which outdirs swaps out whole: never beside an earlier run's files. A resumed
run continues the directory's checkpoint in place. At its start the run writes summary.json
with "tool": "hrsph_ref" and "status": "running", so that a run killed by SIGKILL is still
recognised as one (to --force or --resume it).

The lock is the file .NAME.lock beside the directory, held for the whole run (outdirs.lock:
flock(2), which the kernel drops when its process dies, however it dies), so a second run into
the same --out is refused while the first lives, and a lock file left by a killed run is taken
over with a message. The file is removed when the run ends. Beside, not inside: a --force run
swaps the directory out, and the lock must cover that too.
"""

from __future__ import annotations

import datetime as _dt
import os
import sys
from collections.abc import Callable, Mapping
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

import outdirs
from outdirs import lock
from outdirs.lock import LockError

from . import output

TOOL = "hrsph_ref"


def lock_path(out: Path) -> Path:
    return out.with_name(f".{out.name}.lock")


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _busy(out: Path, path: Path, holder: Mapping[str, Any]) -> LockError:
    return LockError(f"--out {out} is being written by {lock.describe(holder)} (lock {path}): "
                     "wait for that run to end, or stop it first")


def holder(out: Path) -> dict[str, Any] | None:
    """Who holds out's lock now (the lock file's content), or None."""
    return lock.holder(lock_path(out))


def locked(out: Path, log: Callable[[str], None] = _log) -> AbstractContextManager[Path]:
    """Hold out's lock for the body; LockError if a live process holds it."""
    path = lock_path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    return lock.held(path, lambda who: _busy(out, path, who), log)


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

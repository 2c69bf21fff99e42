"""Process-wide settings of a long run: freed memory kept for reuse, SIGINT and SIGTERM as a
stop that leaves a checkpoint.

Memory. Every step allocates temporaries of the mesh's size (16 MB each at 128^3). glibc
serves blocks this large with a fresh mmap, or trims them off its heap, and gives them back
on free, so each step faults in new pages that the kernel must map and zero. With mmap off
and a high trim threshold the heap keeps what it once held and reuses it: on 64^3
Taylor-Green 17 times fewer page faults, 8-16 % less wall time, 2 % more peak memory
(benchmarks/results/hrsph_memory.md). Not glibc (macOS, musl): nothing is done.

Signals follow outdirs.interrupts. Under long_run() SIGINT (Ctrl-C) and SIGTERM (`kill`, a
batch system's time limit) raise Interrupted, a KeyboardInterrupt that keeps the signal: the
run loops catch it, write their checkpoint and an "interrupted" summary, and the command exits
128 + signum (130, 143), so that a batch system or an `&&` chain sees that the run did not
finish. Inside deferred() (a run's set-up and its final writes) a signal is kept instead, and
raised by raise_pending() or at the entry of interruptible() (the step loop); at the end of
deferred() it stays kept, so that a run stopped during its final writes still returns its
summary (and exit_code() gives 128 + signum). A second signal never raises: it would cut the
writing of the checkpoint and summary short; it is noted on stderr.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager

from outdirs import interrupts
from outdirs.interrupts import (
    Interrupted,
    exit_code,
    interruptible,
    raise_pending,
    signal_of,
    stop_signal,
)
from outdirs.lock import LockError

__all__ = ["keep_freed_memory", "Interrupted", "stop_signal", "signal_of", "reason",
           "exit_code", "raise_pending", "deferred", "interruptible", "long_run",
           "stop_if_interrupted", "main_exit"]

# mallopt parameters (malloc.h)
M_TRIM_THRESHOLD, M_TOP_PAD, M_MMAP_MAX = -1, -2, -4
_KEEP = 1 << 30  # 1 GiB of free memory at the heap's top before it is returned
_done = False


def keep_freed_memory() -> bool:
    """Set glibc's malloc so that freed blocks are reused; True if it was applied."""
    global _done
    if _done:
        return True
    if not sys.platform.startswith("linux"):
        return False
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name) if name else ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    _done = all(mallopt(p, v) == 1 for p, v in
                ((M_MMAP_MAX, 0), (M_TRIM_THRESHOLD, _KEEP), (M_TOP_PAD, 64 << 20)))
    return _done


def _already_stopping(signum: int) -> None:
    # os.write, not print: stderr's buffer may be in the middle of a write (the progress bar)
    os.write(2, f"\n{signal.Signals(signum).name}: already stopping; the checkpoint and the "
                "summary are being written\n".encode())


def reason(exc: BaseException) -> str:
    """The summary's reason for an interrupted run."""
    return f"interrupted by {signal.Signals(signal_of(exc)).name}"


def deferred() -> AbstractContextManager[None]:
    """A signal in the body is kept, not raised (set-up, the final writes); it stays kept
    after the body (interrupts.deferred(raise_at_end=False))."""
    return interrupts.deferred(raise_at_end=False)


@contextlib.contextmanager
def long_run() -> Iterator[None]:
    """Memory kept for reuse (for the rest of the process), and for the body SIGINT and
    SIGTERM handled as above (interrupts.handling); the previous handlers are restored after,
    so that a caller (a test run, say) keeps its own. Outside the main thread signals cannot
    be set: memory only."""
    keep_freed_memory()
    with interrupts.handling(on_repeat=_already_stopping):
        yield


def stop_if_interrupted(summary: dict) -> dict:
    """A run's summary, passed on; Interrupted if a signal stopped that run, so that a
    script of several runs stops too (its checkpoint and summary are written)."""
    if summary.get("status") == "interrupted":
        raise Interrupted(stop_signal() or signal.SIGINT)
    return summary


def main_exit(body: Callable[[], int | None]) -> int:
    """The exit code of a long script's body, run under long_run(): its own (0 for None), 128
    + the signal if one stopped it, 2 with a message for bad input (ValueError, a held
    lock: refused before anything is written)."""
    try:
        with long_run():
            code = body() or 0
    except KeyboardInterrupt as err:
        print(f"{reason(err)}: stopped; what was written is kept (the same command resumes "
              "an interrupted run)", file=sys.stderr)
        return 128 + signal_of(err)
    except (ValueError, LockError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return exit_code(code)

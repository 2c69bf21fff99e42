"""Process-wide settings of a long run: freed memory kept for reuse, SIGTERM as an interrupt.

Memory. Every step allocates temporaries of the mesh's size (16 MB each at 128^3). glibc
serves blocks this large with a fresh mmap, or trims them off its heap, and gives them back
on free, so each step faults in new pages that the kernel must map and zero. With mmap off
and a high trim threshold the heap keeps what it once held and reuses it: on 64^3
Taylor-Green 17 times fewer page faults, 8-16 % less wall time, 2 % more peak memory
(benchmarks/results/hrsph_memory.md). Not glibc (macOS, musl): nothing is done.

SIGTERM (`kill`, a batch system's time limit) stops a run the way Ctrl-C does: the run loops
catch KeyboardInterrupt, write their checkpoint and an "interrupted" summary, and the same
command resumes. Without it a killed run loses everything since its last checkpoint.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import signal
import sys
import threading
from collections.abc import Iterator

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


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


@contextlib.contextmanager
def long_run() -> Iterator[None]:
    """Memory kept for reuse (for the rest of the process), and for the body SIGTERM raises
    KeyboardInterrupt; the previous handler is restored after, so that a caller (a test run,
    say) keeps its own. Outside the main thread signals cannot be set: memory only."""
    keep_freed_memory()
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)

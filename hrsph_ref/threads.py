"""How many threads the particle-mesh kernels (numba) and the spectral reference's FFTs
(scipy.fft) use. Threads change only the order of sums (results agree to round-off), so they
are a property of the machine, not of the run: they are not in the run's parameters."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

# numba and scipy.fft are imported where used: the command line's help and `list` stay quick


def available() -> int:
    """The most threads numba may use here (its NUMBA_NUM_THREADS: the cores by default)."""
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


def check_threads(n: object) -> int:
    top = available()
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= top:
        raise ValueError(f"threads = {n!r} is out of range: an integer in [1, {top}] (the "
                         "cores numba sees; NUMBA_NUM_THREADS sets it)")
    return n


@contextlib.contextmanager
def use_threads(n: int | None) -> Iterator[int]:
    """Run the body with n threads (None: all available), then restore the previous count."""
    import numba
    import scipy.fft

    n = available() if n is None else check_threads(n)
    old = numba.get_num_threads()
    numba.set_num_threads(n)
    try:
        with scipy.fft.set_workers(n):
            yield n
    finally:
        numba.set_num_threads(old)

"""The memory a run needs against the machine's: the upper end of n's range.

Measured peaks (one step, numba's compilation excluded): hrSPH 3-D 430 bytes a particle
(64^3 -> 96^3), the spectral reference 370 (periodic, 3-D), 250 (2-D) and 150 (octant). One
bound of 500 bytes a particle covers them all with a margin for the case's own arrays.
"""

from __future__ import annotations

import os
from pathlib import Path

BYTES_PER_PARTICLE = 500
GB = 1e9


def machine_memory() -> int:
    """Physical memory in bytes, or the cgroup's limit if that is lower."""
    total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit.isdigit():
            total = min(total, int(limit))
    except OSError:
        pass
    return total


def max_n(dim: int, memory: int | None = None) -> int:
    """The largest n whose n^dim particles fit in memory."""
    mem = machine_memory() if memory is None else memory
    n = int((mem / BYTES_PER_PARTICLE) ** (1.0 / dim))
    while (n + 1) ** dim * BYTES_PER_PARTICLE <= mem:  # the float root may fall short
        n += 1
    while n > 1 and n**dim * BYTES_PER_PARTICLE > mem:
        n -= 1
    return n


def check_memory(n: int, dim: int, min_n: int, memory: int | None = None) -> None:
    """Refuse an n whose run would not fit in memory, before anything is allocated."""
    mem = machine_memory() if memory is None else memory
    need = n**dim * BYTES_PER_PARTICLE
    if need > mem:
        raise ValueError(
            f"n = {n} is out of range: a {dim}-D run of n^{dim} = {float(n**dim):.3g} "
            f"particles needs about {need / GB:.3g} GB ({BYTES_PER_PARTICLE} bytes a "
            f"particle), this machine has {mem / GB:.3g} GB: allowed {min_n} <= n <= "
            f"{max_n(dim, mem)} in {dim}-D")

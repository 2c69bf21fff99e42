"""Conservative high-order filters of mesh fields (an option, not part of SPEC B.3).

Why: with the wide central pressure gradient, modes near the grid scale feel almost no
restoring force, and within a step the particle-to-mesh derivative of the density and the
mesh-to-particle interpolation of the pressure gradient are not each other's adjoint once the
particles have left the nodes. At low viscosity (2-D Taylor-Green at Re = 1000 on 64^2) these
modes grow until the density goes negative (see benchmarks/results/hrsph_report.md). Applied
to the remeshed mass and impulse, the filter f <- f - sigma (-1)^(q/2) delta^q f / 2^q, per
axis, removes a fraction sigma of the odd-even mode per step, leaves a mode of wavenumber k
nearly alone (factor 1 - sigma (k h)^q / 2^q), and conserves mass and momentum exactly (its
stencil sums to zero on the periodic mesh).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
ORDERS = (4, 6)
# Binomial stencils of delta^q, centred.
_STENCILS = {4: (1.0, -4.0, 6.0, -4.0, 1.0), 6: (1.0, -6.0, 15.0, -20.0, 15.0, -6.0, 1.0)}


def check_order(order: int) -> int:
    if order not in ORDERS:
        raise ValueError(f"filter_order = {order!r} is not allowed; allowed: 4, 6")
    return order


def high_order_filter(f: Array, sigma: float, order: int = 6, axes: tuple[int, ...] = ()) -> Array:
    """Filtered copy of f along ``axes`` (default: every axis)."""
    check_order(order)
    axes = axes or tuple(range(f.ndim))
    coef = _STENCILS[order]
    half = order // 2
    # (-1)^(q/2) delta^q is positive semi-definite; its odd-even eigenvalue is 2^q.
    scale = sigma / 2**order * (-1) ** half
    out = f.copy()
    for ax in axes:
        acc = np.zeros_like(f)
        for j, c in enumerate(coef):
            acc += c * np.roll(f, half - j, ax)
        out -= scale * acc
    return out

"""Second-order central differences on a periodic uniform mesh (SPEC B.3 step 3).

Fields have the spatial axes last-but-none: a scalar is (n0, n1[, n2]); a vector is
(d, n0, n1[, n2]); a tensor is (d, d, ...). ``np.roll`` does the periodic wrap.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def ddx(f: Array, axis: int, h: float) -> Array:
    """First derivative along ``axis`` (a spatial axis of f): (f[i+1] - f[i-1]) / 2h."""
    return (np.roll(f, -1, axis) - np.roll(f, 1, axis)) / (2.0 * h)


def d2dx2(f: Array, axis: int, h: float) -> Array:
    """Compact second derivative (f[i+1] - 2 f[i] + f[i-1]) / h^2.

    The compact form damps the odd-even mode that the wide first-derivative stencil cannot
    see, which is what keeps the pressure-velocity coupling free of checkerboard noise.
    """
    return (np.roll(f, -1, axis) - 2.0 * f + np.roll(f, 1, axis)) / (h * h)


def gradient(f: Array, h: float) -> Array:
    """Gradient of a scalar: shape (d, *f.shape)."""
    return np.stack([ddx(f, a, h) for a in range(f.ndim)])


def divergence(v: Array, h: float) -> Array:
    """Divergence of a vector field v of shape (d, ...)."""
    return sum(ddx(v[a], a, h) for a in range(v.shape[0]))


def laplacian(f: Array, h: float) -> Array:
    """Compact Laplacian of a scalar field."""
    return sum(d2dx2(f, a, h) for a in range(f.ndim))


def velocity_gradient(u: Array, h: float) -> Array:
    """G[i, j] = du_i / dx_j, shape (d, d, ...)."""
    d = u.shape[0]
    return np.stack([np.stack([ddx(u[i], j, h) for j in range(d)]) for i in range(d)])


def tensor_divergence(t: Array, h: float) -> Array:
    """(div T)_i = d T_ij / dx_j for a tensor field t of shape (d, d, ...)."""
    d = t.shape[0]
    return np.stack([sum(ddx(t[i, j], j, h) for j in range(d)) for i in range(d)])


def vorticity(u: Array, h: float) -> Array:
    """Vorticity: a scalar field in 2-D, a vector field (3, ...) in 3-D."""
    if u.shape[0] == 2:
        return ddx(u[1], 0, h) - ddx(u[0], 1, h)
    return np.stack(
        [
            ddx(u[2], 1, h) - ddx(u[1], 2, h),
            ddx(u[0], 2, h) - ddx(u[2], 0, h),
            ddx(u[1], 0, h) - ddx(u[0], 1, h),
        ]
    )

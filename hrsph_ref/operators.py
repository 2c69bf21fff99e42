"""Explicit central differences of order 2, 4 and 6 on a periodic uniform mesh.

Fields have the spatial axes last-but-none: a scalar is (n0, n1[, n2]); a vector is
(d, n0, n1[, n2]); a tensor is (d, d, ...). ``np.roll`` does the periodic wrap.

First derivatives are the wide central stencils of the given order (Fornberg 1988), second
derivatives along one axis the narrow (compact-support) stencils of the same order. Their
modified wavenumbers (Lele 1992, section 2) are ``modified_wavenumber`` and
``modified_wavenumber_2``; the largest of each sets the explicit time-step limits
(timestep.py). Every stencil's weights sum to zero, so the discrete divergence of a periodic
flux sums to zero over the mesh and the derivative of a constant vanishes.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
FD_ORDERS = (2, 4, 6)
# Weights of f[i + s] - f[i - s], s = 1..r, in d/dx = sum_s D1[s-1] (f[i+s] - f[i-s]) / h.
D1: dict[int, tuple[float, ...]] = {
    2: (1.0 / 2.0,),
    4: (2.0 / 3.0, -1.0 / 12.0),
    6: (3.0 / 4.0, -3.0 / 20.0, 1.0 / 60.0),
}
# Weights of f[i], then f[i + s] + f[i - s], s = 1..r, in d2/dx2 = (...) / h^2.
D2: dict[int, tuple[float, ...]] = {
    2: (-2.0, 1.0),
    4: (-5.0 / 2.0, 4.0 / 3.0, -1.0 / 12.0),
    6: (-49.0 / 18.0, 3.0 / 2.0, -3.0 / 20.0, 1.0 / 90.0),
}


def check_fd_order(order: int) -> int:
    if isinstance(order, bool) or order not in FD_ORDERS:
        raise ValueError(f"fd_order = {order!r} is not allowed; allowed: 2, 4, 6")
    return order


def modified_wavenumber(kh: Array | float, order: int = 2) -> Array:
    """k* h of the first-derivative stencil: it differentiates exp(ikx) to i k* exp(ikx)."""
    kh = np.asarray(kh, dtype=float)
    return sum(2.0 * c * np.sin((s + 1) * kh) for s, c in enumerate(D1[order]))


def modified_wavenumber_2(kh: Array | float, order: int = 2) -> Array:
    """(k* h)^2 of the second-derivative stencil: it maps exp(ikx) to -k*^2 exp(ikx)."""
    kh = np.asarray(kh, dtype=float)
    c = D2[order]
    return -(c[0] + sum(2.0 * w * np.cos(s * kh) for s, w in enumerate(c[1:], start=1)))


def max_modified_wavenumber(order: int = 2) -> float:
    """max over kh of k* h (1 for order 2): the acoustic eigenvalues reach i c sqrt(d) k*/h."""
    kh = np.linspace(0.0, math.pi, 20001)
    return float(modified_wavenumber(kh, check_fd_order(order)).max())


def ddx(f: Array, axis: int, h: float, order: int = 2) -> Array:
    """First derivative along ``axis`` (a spatial axis of f), central, of the given order."""
    out = np.zeros_like(f)
    for s, c in enumerate(D1[check_fd_order(order)], start=1):
        out += c * (np.roll(f, -s, axis) - np.roll(f, s, axis))
    return out / h


def d2dx2(f: Array, axis: int, h: float, order: int = 2) -> Array:
    """Second derivative along ``axis`` with the narrow stencil of the given order
    (order 2: (f[i+1] - 2 f[i] + f[i-1]) / h^2).

    The narrow stencil damps the odd-even mode that the wide first-derivative stencil cannot
    see, which is what keeps the pressure-velocity coupling free of checkerboard noise.
    """
    c = D2[check_fd_order(order)]
    out = c[0] * f
    for s, w in enumerate(c[1:], start=1):
        out = out + w * (np.roll(f, -s, axis) + np.roll(f, s, axis))
    return out / (h * h)


def gradient(f: Array, h: float, order: int = 2) -> Array:
    """Gradient of a scalar: shape (d, *f.shape)."""
    return np.stack([ddx(f, a, h, order) for a in range(f.ndim)])


def divergence(v: Array, h: float, order: int = 2) -> Array:
    """Divergence of a vector field v of shape (d, ...)."""
    return sum(ddx(v[a], a, h, order) for a in range(v.shape[0]))


def laplacian(f: Array, h: float, order: int = 2) -> Array:
    """Laplacian of a scalar field with the narrow second-derivative stencils."""
    return sum(d2dx2(f, a, h, order) for a in range(f.ndim))


def velocity_gradient(u: Array, h: float, order: int = 2) -> Array:
    """G[i, j] = du_i / dx_j, shape (d, d, ...)."""
    d = u.shape[0]
    return np.stack([np.stack([ddx(u[i], j, h, order) for j in range(d)]) for i in range(d)])


def tensor_divergence(t: Array, h: float, order: int = 2) -> Array:
    """(div T)_i = d T_ij / dx_j for a tensor field t of shape (d, d, ...)."""
    d = t.shape[0]
    return np.stack([sum(ddx(t[i, j], j, h, order) for j in range(d)) for i in range(d)])


def vorticity(u: Array, h: float, order: int = 2) -> Array:
    """Vorticity: a scalar field in 2-D, a vector field (3, ...) in 3-D."""
    def dx(f: Array, a: int) -> Array:
        return ddx(f, a, h, order)

    if u.shape[0] == 2:
        return dx(u[1], 0) - dx(u[0], 1)
    return np.stack([dx(u[2], 1) - dx(u[1], 2), dx(u[0], 2) - dx(u[2], 0),
                     dx(u[1], 0) - dx(u[0], 1)])

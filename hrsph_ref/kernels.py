"""Interpolation kernels of hrSPH: M'4, Lambda_2, M'6 and the one-sided wall kernels.

All kernels are written in units of the mesh spacing: s = |x| / h. Multi-dimensional kernels
are tensor products of these one-dimensional ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


def m4(s: ArrayLike) -> NDArray[np.float64]:
    """Monaghan's M'4 kernel, third order, support |s| < 2 (4 nodes per axis)."""
    s = np.abs(np.asarray(s, dtype=float))
    inner = 1.0 - 2.5 * s**2 + 1.5 * s**3
    outer = 0.5 * (1.0 - s) * (2.0 - s) ** 2
    return np.where(s < 1.0, inner, np.where(s < 2.0, outer, 0.0))


def lambda2(s: ArrayLike) -> NDArray[np.float64]:
    """Lambda_2 kernel, second order, support |s| < 3/2 (3 nodes per axis).

    It is quadratic Lagrange interpolation on the three nearest nodes, so it is discontinuous
    where the nearest node changes (|s| = 1/2 and 3/2).
    """
    s = np.abs(np.asarray(s, dtype=float))
    inner = 1.0 - s**2
    outer = 0.5 * (1.0 - s) * (2.0 - s)
    return np.where(s < 0.5, inner, np.where(s < 1.5, outer, 0.0))


def m6(s: ArrayLike) -> NDArray[np.float64]:
    """M'6, the six-node member of the remeshing kernels that M'4 belongs to (as used in
    remeshed vortex methods): support |s| < 3, interpolating (1 at 0, 0 at the other nodes),
    C^1, and it conserves the moments up to the fourth (tests/hrsph_ref/test_kernels.py
    checks all three). An option for the remeshing beside the method's
    M'4, whose transport error is of higher order than M'4's."""
    s = np.abs(np.asarray(s, dtype=float))
    inner = -(s - 1.0) * (25.0 * s**4 - 38.0 * s**3 - 3.0 * s**2 + 12.0 * s + 12.0) / 12.0
    middle = (s - 1.0) * (s - 2.0) * (25.0 * s**3 - 114.0 * s**2 + 153.0 * s - 48.0) / 24.0
    outer = -(s - 2.0) * (s - 3.0) ** 3 * (5.0 * s - 8.0) / 24.0
    return np.where(s < 1.0, inner, np.where(s < 2.0, middle, np.where(s < 3.0, outer, 0.0)))


def wall_weights(s: ArrayLike) -> NDArray[np.float64]:
    """One-sided second-order weights on the 1st, 2nd and 3rd node from a wall.

    ``s`` is the particle's distance from the wall node in units of h (0 <= s < 1 in use).
    The weights are the quadratic Lagrange polynomials on nodes 0, 1, 2, so they conserve the
    zeroth, first and second moments. The source prints the third weight as s(s - 2)/2, whose
    sum with the other two is 1 - s/2, not 1: the moment conditions give s(s - 1)/2, used here.
    Returns an array of shape (3, *s.shape).
    """
    s = np.asarray(s, dtype=float)
    return np.stack([1.0 - 1.5 * s + 0.5 * s**2, s * (2.0 - s), 0.5 * s * (s - 1.0)])


@dataclass(frozen=True)
class Kernel:
    """A tensor-product interpolation kernel, the one definition of it that the stencils
    (stencil below, the numba loops of interpolation.py), the options' checks and the MPI
    ghost width (parallel/decomposition.py, through reach) read."""

    name: str  # the option's value (--kernel, --remesh-kernel) and the stored parameter
    index: int  # its branch in interpolation._weights, the numba form of stencil
    support: int  # nodes per axis
    order: int  # polynomial degree reproduced exactly, plus one
    # allowed for remeshing: continuous (Lambda_2 jumps where the nearest node changes, so
    # it interpolates the stages only)
    remesh: bool


KERNELS: dict[str, Kernel] = {
    "m4": Kernel("m4", index=0, support=4, order=3, remesh=True),
    "lambda2": Kernel("lambda2", index=1, support=3, order=3, remesh=False),
    "m6": Kernel("m6", index=2, support=6, order=5, remesh=True),
}


def get_kernel(name: str) -> Kernel:
    if name not in KERNELS:
        raise ValueError(f"kernel = {name!r} is not known; allowed: {', '.join(KERNELS)}")
    return KERNELS[name]


def reach(name: str, offset: float) -> int:
    """Nodes beyond the last (or before the first) of a row that the stencil of a position up
    to ``offset`` cells past that node, inclusive, touches: from the stencil itself."""
    base, w = stencil(np.array([-offset, offset]), name)
    return int(max(-base[0], base[1] + w.shape[0] - 1))


def stencil(xi: NDArray[np.float64], kernel: str) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """First node index and weights of the stencil of positions ``xi`` (in units of h).

    Returns ``base`` (int, shape of xi) and ``w`` of shape (support, *xi.shape): node
    ``base + j`` gets weight ``w[j]``. Written from the closed-form polynomials so that it is
    exact where the generic kernel functions need np.where.
    """
    xi = np.asarray(xi, dtype=float)
    if kernel == "m4":
        fl = np.floor(xi)
        f = xi - fl
        g = 1.0 - f
        w = np.stack(
            [
                -0.5 * f * g * g,
                1.0 - 2.5 * f * f + 1.5 * f * f * f,
                1.0 - 2.5 * g * g + 1.5 * g * g * g,
                -0.5 * f * f * g,
            ]
        )
        return fl.astype(np.int64) - 1, w
    if kernel == "lambda2":
        near = np.floor(xi + 0.5)
        e = xi - near
        w = np.stack([0.5 * e * (e - 1.0), 1.0 - e * e, 0.5 * e * (e + 1.0)])
        return near.astype(np.int64) - 1, w
    if kernel == "m6":
        fl = np.floor(xi)
        f = xi - fl
        # distances to the six nodes fl - 2 .. fl + 3: two in each branch of m6
        w = np.stack([m6(f + 2.0), m6(f + 1.0), m6(f), m6(1.0 - f), m6(2.0 - f), m6(3.0 - f)])
        return fl.astype(np.int64) - 2, w
    raise ValueError(f"kernel = {kernel!r} is not known; allowed: {', '.join(KERNELS)}")

"""Conservative high-order filters of mesh fields (an option beside the plain scheme).

Why: with the wide central pressure gradient, modes near the grid scale feel almost no
restoring force, and within a step the particle-to-mesh derivative of the density and the
mesh-to-particle interpolation of the pressure gradient are not each other's adjoint once the
particles have left the nodes. At low viscosity (2-D Taylor-Green at Re = 1000 on 64^2) these
modes grow until the density goes negative (see benchmarks/results/hrsph_report.md). Applied
to the remeshed mass and impulse, the filter f <- f - sigma (-1)^(q/2) delta^q f / 2^q, per
axis, removes a fraction sigma of the odd-even mode, leaves a mode of wavenumber k nearly
alone (factor 1 - sigma (k h)^q / 2^q), and conserves mass and momentum exactly (its stencil
sums to zero on the periodic mesh).

The strength of one application (remesh_strength) is by default proportional to the time
since the last remesh, sigma = filter * interval c / (0.8 h): the damping per unit of
simulated time is then that of one full-strength application per acoustic time 0.8 h / c,
whatever dt and the remeshing interval. Applied at full strength per remesh instead
(``filter_scaling = "step"``), a run at a fiftieth of the step gets fifty times the damping.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
ORDERS = (4, 6, 8)
# Binomial stencils of delta^q, centred.
_STENCILS = {4: (1.0, -4.0, 6.0, -4.0, 1.0), 6: (1.0, -6.0, 15.0, -20.0, 15.0, -6.0, 1.0),
             8: (1.0, -8.0, 28.0, -56.0, 70.0, -56.0, 28.0, -8.0, 1.0)}
# How the strength of one application follows from --filter:
#   time: filter * (time since the last remesh) / (REFERENCE_NUMBER h / c), at most 1, so the
#         damping per unit of simulated time does not depend on dt or on how often the
#         particles are remeshed (a mode of kh is damped at the rate
#         filter sin^q(kh/2) c / (REFERENCE_NUMBER h) to first order in dt);
#   step: filter per remesh, whatever the interval (the damping per unit time grows as 1/dt).
SCALINGS = ("time", "step")
# c t_ref / h: the default acoustic number, so at the default step of the second-order
# operators both scalings give the same filter.
REFERENCE_NUMBER = 0.8


def check_order(order: int) -> int:
    if order not in ORDERS:
        raise ValueError(f"filter_order = {order!r} is not allowed; allowed: 4, 6, 8")
    return order


def check_scaling(scaling: str) -> str:
    if scaling not in SCALINGS:
        raise ValueError(f"filter_scaling = {scaling!r} is not known; allowed: "
                         f"{', '.join(SCALINGS)}")
    return scaling


def remesh_strength(sigma: float, interval: float, h: float, c: float, scaling: str,
                    step_scale: float = 1.0) -> float:
    """Strength of the filter applied at a remesh ``interval`` (simulated time) after the last.

    ``step_scale``: the fraction of a full step (a step shortened to land on the end time);
    the step scaling multiplies by it, the time scaling has it in ``interval`` already.
    """
    if check_scaling(scaling) == "step":
        return sigma * step_scale
    if not (math.isfinite(c) and c > 0.0):
        return sigma * step_scale
    return min(1.0, sigma * interval * c / (REFERENCE_NUMBER * h))


def high_order_filter(f: Array, sigma: float, order: int = 6, axes: tuple[int, ...] = (),
                      backend: str = "numba") -> Array:
    """Filtered copy of f along ``axes`` (default: every axis). Stacks of 2-D or 3-D fields
    filtered along their mesh axes (the remeshing's case) take one fused numba pass on every
    thread (in float64); anything else, or ``backend = "numpy"``, the NumPy rolls (the
    reference, in f's dtype)."""
    check_order(order)
    if backend not in ("numba", "numpy"):
        raise ValueError(f"backend = {backend!r} is not known; allowed: numba, numpy")
    axes = axes or tuple(range(f.ndim))
    coef = _STENCILS[order]
    half = order // 2
    # (-1)^(q/2) delta^q is positive semi-definite; its odd-even eigenvalue is 2^q.
    scale = sigma / 2**order * (-1) ** half
    if backend == "numba" and f.ndim in (3, 4) and axes == tuple(range(1, f.ndim)):
        f = np.ascontiguousarray(f, dtype=np.float64)
        out = np.empty_like(f)
        (_fused_2d if f.ndim == 3 else _fused_3d)(f, out, scale, np.array(coef))
        return out
    out = f.copy()
    for ax in axes:
        acc = np.zeros_like(f)
        for j, c in enumerate(coef):
            acc += c * np.roll(f, half - j, ax)
        out -= scale * acc
    return out


# The axes' filters act on the unfiltered f and add up (out = f - scale sum_axes delta^q f),
# so one pass over the mesh reads each point's 3 q + 1 neighbours once, instead of q + 1
# rolled copies of the whole mesh per axis. Rows along the last (contiguous) axis: the other
# axes' terms are whole shifted rows, which vectorise; the last axis wraps at its ends only.
@numba.njit(cache=True, inline="always")
def _row(f_rows, out_row, centre, scale, coef, half):
    """out_row = centre - scale (sum_s coef_s sum_r f_rows[r][s] + the last axis' term)."""
    n = centre.size
    q = coef.size
    acc = np.zeros(n)
    for r in range(len(f_rows)):
        rows = f_rows[r]
        for s in range(q):
            c = coef[s]
            row = rows[s]
            for m in range(n):
                acc[m] += c * row[m]
    for m in range(n):
        if half <= m < n - half:
            for s in range(q):
                acc[m] += coef[s] * centre[m + s - half]
        else:
            for s in range(q):
                acc[m] += coef[s] * centre[(m + s - half) % n]
        out_row[m] = centre[m] - scale * acc[m]


@numba.njit(cache=True, parallel=True)
def _fused_2d(f, out, scale, coef):
    nf, nx, ny = f.shape
    q = coef.size
    half = (q - 1) // 2
    for i in numba.prange(nx):
        for k in range(nf):
            xs = [f[k, (i + s - half) % nx] for s in range(q)]
            _row([xs], out[k, i], f[k, i], scale, coef, half)


@numba.njit(cache=True, parallel=True)
def _fused_3d(f, out, scale, coef):
    nf, nx, ny, nz = f.shape
    q = coef.size
    half = (q - 1) // 2
    for i in numba.prange(nx):
        for k in range(nf):
            for j in range(ny):
                xs = [f[k, (i + s - half) % nx, j] for s in range(q)]
                ys = [f[k, i, (j + s - half) % ny] for s in range(q)]
                _row([xs, ys], out[k, i, j], f[k, i, j], scale, coef, half)

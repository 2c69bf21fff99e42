"""Time-step limits: Lagrangian CFL, acoustic and viscous.

Each limit is dt <= C * (a scale). The safety factors C used by default are below the
largest values for which the scheme is stable; those maxima are derived here and used to
refuse a forced time step that cannot be stable.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .integrators import RK3_IMAGINARY_LIMIT, RK3_REAL_LIMIT
from .operators import D1, D2, check_fd_order, max_modified_wavenumber

Array = NDArray[np.float64]

# Particle paths cross when dt ||grad u|| reaches 1 (the map x -> x + dt u stops being one to
# one); remeshing cannot repair that.
MAX_LAGRANGIAN_CFL = 1.0


def max_acoustic_number(dim: int) -> float:
    """Largest stable c dt / h: the wide central difference gives acoustic eigenvalues up to
    i c sqrt(d) / h, and RK3 is stable on the imaginary axis up to sqrt(3)."""
    return RK3_IMAGINARY_LIMIT / math.sqrt(dim)


def max_viscous_number(dim: int) -> float:
    """Largest stable nu dt / h^2: Gershgorin bounds the eigenvalues of
    lap u + (1/3) grad div u (compact stencils along an axis, central products across) by
    about (4 d + 3/2) nu / h^2; (4 d + 2) keeps a margin. RK3 is stable on the negative real
    axis down to -2.51."""
    return RK3_REAL_LIMIT / (4.0 * dim + 2.0)


def _viscous_bound(dim: int, order: int) -> float:
    """Gershgorin bound, times h^2 / nu, of lap u + (1/3) grad div u with the stencils of the
    order: (4/3 + d - 1) sum|D2| from the axis terms, (d - 1) (sum|D1|)^2 / 3 from the mixed
    ones (9.7 in 2-D and 14 in 3-D at order 2)."""
    l2 = abs(D2[order][0]) + 2.0 * sum(abs(c) for c in D2[order][1:])
    l1 = 2.0 * sum(abs(c) for c in D1[order])
    return (4.0 / 3.0 + dim - 1.0) * l2 + (dim - 1.0) * l1 * l1 / 3.0


def order_scales(dim: int, order: int = 2) -> tuple[float, float]:
    """Factors (acoustic, viscous) on the second-order limits for the stencils of ``order``.

    The acoustic and viscous numbers are margins against the stability maxima of the stencils
    in use: a higher-order stencil reaches further along the imaginary axis (k* h up to 1.37
    and 1.59 at orders 4 and 6) and the real axis, so the same number gives a shorter step.
    (1, 1) at order 2.
    """
    check_fd_order(order)
    return 1.0 / max_modified_wavenumber(order), _viscous_bound(dim, 2) / _viscous_bound(
        dim, order)


def velocity_gradient_norm(grad_u: Array) -> float:
    """max over nodes of the infinity norm (largest row sum) of du_i/dx_j."""
    return float(np.abs(grad_u).sum(axis=1).max(initial=0.0))


def lagrangian_limit(grad_norm: float, cfl: float) -> float:
    return cfl / grad_norm if grad_norm > 0.0 else math.inf


def acoustic_limit(h: float, c: float, number: float) -> float:
    return number * h / c if c > 0.0 else math.inf


def viscous_limit(h: float, nu: float, number: float) -> float:
    return number * h * h / nu if nu > 0.0 else math.inf


def limits(
    grad_norm: float, h: float, c: float, nu: float, cfl: float, acoustic: float, viscous: float,
    dim: int = 2, fd_order: int = 2,
) -> dict[str, float]:
    """All three limits, by name (the acoustic and viscous ones for the stencils of
    ``fd_order``: order_scales)."""
    sa, sv = order_scales(dim, fd_order)
    return {
        "lagrangian": lagrangian_limit(grad_norm, cfl),
        "acoustic": acoustic_limit(h, c, acoustic * sa),
        "viscous": viscous_limit(h, nu, viscous * sv),
    }


def stable_limits(grad_norm: float, h: float, c: float, nu: float, dim: int,
                  fd_order: int = 2) -> dict[str, float]:
    """The same limits at their stability maxima (not the safety factors)."""
    return limits(
        grad_norm, h, c, nu, MAX_LAGRANGIAN_CFL, max_acoustic_number(dim), max_viscous_number(dim),
        dim, fd_order,
    )


def binding(lims: dict[str, float]) -> tuple[float, str]:
    """The smallest limit and its name."""
    name = min(lims, key=lims.__getitem__)
    return lims[name], name

"""Time-step limits (SPEC B.3): Lagrangian CFL, acoustic and viscous.

Each limit is dt <= C * (a scale). The safety factors C used by default are below the
largest values for which the scheme is stable; those maxima are derived here and used to
refuse a forced time step that cannot be stable.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .integrators import RK3_IMAGINARY_LIMIT, RK3_REAL_LIMIT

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
    grad_norm: float, h: float, c: float, nu: float, cfl: float, acoustic: float, viscous: float
) -> dict[str, float]:
    """All three limits, by name."""
    return {
        "lagrangian": lagrangian_limit(grad_norm, cfl),
        "acoustic": acoustic_limit(h, c, acoustic),
        "viscous": viscous_limit(h, nu, viscous),
    }


def stable_limits(grad_norm: float, h: float, c: float, nu: float, dim: int) -> dict[str, float]:
    """The same limits at their stability maxima (not the safety factors)."""
    return limits(
        grad_norm, h, c, nu, MAX_LAGRANGIAN_CFL, max_acoustic_number(dim), max_viscous_number(dim)
    )


def binding(lims: dict[str, float]) -> tuple[float, str]:
    """The smallest limit and its name."""
    name = min(lims, key=lims.__getitem__)
    return lims[name], name

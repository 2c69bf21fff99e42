"""Weakly compressible Navier-Stokes on the mesh (SPEC B.1, B.3 steps 2-3).

a = (-grad p + div tau + div tau_sgs) / rho, everything with second-order central differences.
Penalisation (SPEC C) will add its own term here as another plain function.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import operators as op

Array = NDArray[np.float64]
MODELS = ("dns", "smagorinsky")
# Lilly (1967) derived C_s ~ 0.17 for isotropic turbulence with a cut-off in the inertial
# range; the literature range is 0.1-0.24 (SPEC B.1).
SMAGORINSKY_CS = 0.17


def check_model(model: str) -> str:
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is not known; allowed: {', '.join(MODELS)}")
    return model


def pressure(rho: Array, c: float, rho0: float = 1.0, p0: float | None = None) -> Array:
    """Equation of state p = p0 + c^2 (rho - rho0); p0 = rho0 c^2 gives the SPEC's p = rho c^2.

    Written as an offset so the background pressure cancels exactly in the gradient.
    """
    if p0 is None:
        p0 = rho0 * c * c
    return p0 + c * c * (rho - rho0)


def viscous_force(u: Array, mu: float, h: float) -> Array:
    """div tau for constant mu: mu (lap u_i + (1/3) d_i div u).

    Second derivatives along one axis use the compact 3-point stencil, mixed ones the product
    of two central differences: both second order.
    """
    d = u.shape[0]
    div_parts = [op.ddx(u[j], j, h) for j in range(d)]
    out = np.empty_like(u)
    for i in range(d):
        acc = (4.0 / 3.0) * op.d2dx2(u[i], i, h)
        for j in range(d):
            if j != i:
                acc += op.d2dx2(u[i], j, h) + op.ddx(div_parts[j], i, h) / 3.0
        out[i] = mu * acc
    return out


def strain_rate(grad_u: Array) -> Array:
    """S_ij = (G_ij + G_ji) / 2."""
    return 0.5 * (grad_u + np.swapaxes(grad_u, 0, 1))


def smagorinsky_viscosity(strain: Array, cs: float, delta: float) -> Array:
    """nu_t = (C_s Delta)^2 sqrt(2 S_ij S_ij)."""
    return (cs * delta) ** 2 * np.sqrt(2.0 * np.einsum("ij...,ij...->...", strain, strain))


def sgs_force(rho: Array, u: Array, h: float, cs: float) -> tuple[Array, Array]:
    """div tau_sgs with tau_sgs = 2 rho nu_t (S - tr(S)/3 I), Delta = h. Returns (force, nu_t)."""
    d = u.shape[0]
    s = strain_rate(op.velocity_gradient(u, h))
    nu_t = smagorinsky_viscosity(s, cs, h)
    trace = sum(s[k, k] for k in range(d)) / 3.0
    tau = s.copy()
    for k in range(d):
        tau[k, k] -= trace
    tau *= 2.0 * rho * nu_t
    return op.tensor_divergence(tau, h), nu_t


def acceleration(
    rho: Array,
    u: Array,
    p: Array,
    h: float,
    mu: float,
    model: str = "dns",
    cs: float = SMAGORINSKY_CS,
) -> tuple[Array, float]:
    """Rate of change of momentum per unit mass on the mesh, and the largest nu_t (0 for DNS)."""
    force = -op.gradient(p, h)
    if mu != 0.0:
        force += viscous_force(u, mu, h)
    nu_t_max = 0.0
    if check_model(model) == "smagorinsky":
        f_sgs, nu_t = sgs_force(rho, u, h, cs)
        force += f_sgs
        nu_t_max = float(nu_t.max())
    return force / rho, nu_t_max

"""Weakly compressible Navier-Stokes on the mesh (SPEC B.1, B.3 steps 2-3).

a = (-grad p + div tau + div tau_sgs) / rho, everything with second-order central differences.
Penalisation (SPEC C) will add its own term here as another plain function.
"""

from __future__ import annotations

import numba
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

    Every second derivative along one axis (the Laplacian's and the d_i d_i u_i of grad div)
    uses the compact 3-point stencil, mixed ones the product of two central differences;
    both second order. The compact stencil damps the short compressive and odd-even modes
    that the wide pressure gradient cannot see: with the wide grad(div) instead, acoustic
    noise grew at 16^2 (L_inf 15 % against 5.5 % in 2-D Taylor-Green at Re = 100).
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
    backend: str = "numpy",
) -> tuple[Array, float]:
    """Rate of change of momentum per unit mass on the mesh, and the largest nu_t (0 for DNS).

    ``backend="numba"`` computes the pressure and viscous terms in one compiled pass over the
    nodes (the same stencils as the NumPy functions above, which stay the reference; tests
    compare the two). The sub-grid term is NumPy in both.
    """
    if backend == "numba" and u.shape[0] in (2, 3):
        force = np.empty_like(u)
        (_forces_2d if u.shape[0] == 2 else _forces_3d)(
            np.ascontiguousarray(u), np.ascontiguousarray(p), h, mu, force
        )
    else:
        force = -op.gradient(p, h)
        if mu != 0.0:
            force += viscous_force(u, mu, h)
    nu_t_max = 0.0
    if check_model(model) == "smagorinsky":
        f_sgs, nu_t = sgs_force(rho, u, h, cs)
        force += f_sgs
        nu_t_max = float(nu_t.max())
    return force / rho, nu_t_max


@numba.njit(cache=True)
def _forces_2d(u, p, h, mu, out):
    """-grad p + mu (lap u + (1/3) grad div u) with the stencils of viscous_force."""
    nx, ny = p.shape
    g = 1.0 / (2.0 * h)
    c = mu / (h * h)
    d0 = np.empty((nx, ny))  # du/dx and dv/dy, for the mixed derivatives of grad div
    d1 = np.empty((nx, ny))
    for i in range(nx):
        ip, im = (i + 1) % nx, (i - 1) % nx
        for j in range(ny):
            jp, jm = (j + 1) % ny, (j - 1) % ny
            d0[i, j] = (u[0, ip, j] - u[0, im, j]) * g
            d1[i, j] = (u[1, i, jp] - u[1, i, jm]) * g
    for i in range(nx):
        ip, im = (i + 1) % nx, (i - 1) % nx
        for j in range(ny):
            jp, jm = (j + 1) % ny, (j - 1) % ny
            u0, u1 = u[0, i, j], u[1, i, j]
            xx0 = u[0, ip, j] - 2.0 * u0 + u[0, im, j]
            yy0 = u[0, i, jp] - 2.0 * u0 + u[0, i, jm]
            xx1 = u[1, ip, j] - 2.0 * u1 + u[1, im, j]
            yy1 = u[1, i, jp] - 2.0 * u1 + u[1, i, jm]
            out[0, i, j] = -(p[ip, j] - p[im, j]) * g + c * (
                (4.0 / 3.0) * xx0 + yy0) + mu * (d1[ip, j] - d1[im, j]) * g / 3.0
            out[1, i, j] = -(p[i, jp] - p[i, jm]) * g + c * (
                (4.0 / 3.0) * yy1 + xx1) + mu * (d0[i, jp] - d0[i, jm]) * g / 3.0


@numba.njit(cache=True)
def _forces_3d(u, p, h, mu, out):
    nx, ny, nz = p.shape
    g = 1.0 / (2.0 * h)
    c = mu / (h * h)
    d = np.empty((3, nx, ny, nz))  # d[k] = du_k/dx_k
    for i in range(nx):
        ip, im = (i + 1) % nx, (i - 1) % nx
        for j in range(ny):
            jp, jm = (j + 1) % ny, (j - 1) % ny
            for k in range(nz):
                kp, km = (k + 1) % nz, (k - 1) % nz
                d[0, i, j, k] = (u[0, ip, j, k] - u[0, im, j, k]) * g
                d[1, i, j, k] = (u[1, i, jp, k] - u[1, i, jm, k]) * g
                d[2, i, j, k] = (u[2, i, j, kp] - u[2, i, j, km]) * g
    for i in range(nx):
        ip, im = (i + 1) % nx, (i - 1) % nx
        for j in range(ny):
            jp, jm = (j + 1) % ny, (j - 1) % ny
            for k in range(nz):
                kp, km = (k + 1) % nz, (k - 1) % nz
                for a in range(3):
                    ua = u[a, i, j, k]
                    xx = u[a, ip, j, k] - 2.0 * ua + u[a, im, j, k]
                    yy = u[a, i, jp, k] - 2.0 * ua + u[a, i, jm, k]
                    zz = u[a, i, j, kp] - 2.0 * ua + u[a, i, j, km]
                    if a == 0:
                        lap = (4.0 / 3.0) * xx + yy + zz
                        gp = p[ip, j, k] - p[im, j, k]
                        mixed = (d[1, ip, j, k] - d[1, im, j, k]
                                 + d[2, ip, j, k] - d[2, im, j, k])
                    elif a == 1:
                        lap = xx + (4.0 / 3.0) * yy + zz
                        gp = p[i, jp, k] - p[i, jm, k]
                        mixed = (d[0, i, jp, k] - d[0, i, jm, k]
                                 + d[2, i, jp, k] - d[2, i, jm, k])
                    else:
                        lap = xx + yy + (4.0 / 3.0) * zz
                        gp = p[i, j, kp] - p[i, j, km]
                        mixed = (d[0, i, j, kp] - d[0, i, j, km]
                                 + d[1, i, j, kp] - d[1, i, j, km])
                    out[a, i, j, k] = -gp * g + c * lap + mu * mixed * g / 3.0

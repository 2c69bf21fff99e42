"""Weakly compressible Navier-Stokes on the mesh.

a = (-grad p + div tau + div tau_sgs) / rho, everything with central differences of order
``fd_order`` (2, 4 or 6: operators.py). Penalisation adds its own term in penalisation.py.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from . import operators as op

Array = NDArray[np.float64]
MODELS = ("dns", "smagorinsky")
# Lilly (1967) derived C_s ~ 0.17 for isotropic turbulence with a cut-off in the inertial
# range; the literature range is 0.1-0.24.
SMAGORINSKY_CS = 0.17


def check_model(model: str) -> str:
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is not known; allowed: {', '.join(MODELS)}")
    return model


def pressure(rho: Array, c: float, rho0: float = 1.0, p0: float | None = None) -> Array:
    """Equation of state p = p0 + c^2 (rho - rho0); p0 = rho0 c^2 gives p = rho c^2.

    Written as an offset so the background pressure cancels exactly in the gradient.
    """
    if p0 is None:
        p0 = rho0 * c * c
    return p0 + c * c * (rho - rho0)


def viscous_force(u: Array, mu: float, h: float, order: int = 2) -> Array:
    """div tau for constant mu: mu (lap u_i + (1/3) d_i div u).

    Every second derivative along one axis (the Laplacian's and the d_i d_i u_i of grad div)
    uses the narrow stencil of the given order, mixed ones the product of two central first
    differences of that order. The narrow stencil damps the short compressive and odd-even modes
    that the wide pressure gradient cannot see: with the wide grad(div) instead, acoustic
    noise grew at 16^2 (L_inf 15 % against 5.5 % in 2-D Taylor-Green at Re = 100).
    """
    d = u.shape[0]
    div_parts = [op.ddx(u[j], j, h, order) for j in range(d)]
    out = np.empty_like(u)
    for i in range(d):
        acc = (4.0 / 3.0) * op.d2dx2(u[i], i, h, order)
        for j in range(d):
            if j != i:
                acc += op.d2dx2(u[i], j, h, order) + op.ddx(div_parts[j], i, h, order) / 3.0
        out[i] = mu * acc
    return out


def strain_rate(grad_u: Array) -> Array:
    """S_ij = (G_ij + G_ji) / 2."""
    return 0.5 * (grad_u + np.swapaxes(grad_u, 0, 1))


def smagorinsky_viscosity(strain: Array, cs: float, delta: float) -> Array:
    """nu_t = (C_s Delta)^2 sqrt(2 S_ij S_ij)."""
    return (cs * delta) ** 2 * np.sqrt(2.0 * np.einsum("ij...,ij...->...", strain, strain))


def sgs_force(rho: Array, u: Array, h: float, cs: float,
              order: int = 2) -> tuple[Array, Array]:
    """div tau_sgs with tau_sgs = 2 rho nu_t (S - tr(S)/3 I), Delta = h. Returns (force, nu_t)."""
    d = u.shape[0]
    s = strain_rate(op.velocity_gradient(u, h, order))
    nu_t = smagorinsky_viscosity(s, cs, h)
    trace = sum(s[k, k] for k in range(d)) / 3.0
    tau = s.copy()
    for k in range(d):
        tau[k, k] -= trace
    tau *= 2.0 * rho * nu_t
    return op.tensor_divergence(tau, h, order), nu_t


def acceleration(
    rho: Array,
    u: Array,
    p: Array,
    h: float,
    mu: float,
    model: str = "dns",
    cs: float = SMAGORINSKY_CS,
    backend: str = "numpy",
    fd_order: int = 2,
) -> tuple[Array, float]:
    """Rate of change of momentum per unit mass on the mesh, and the largest nu_t (0 for DNS).

    ``backend="numba"`` computes the pressure and viscous terms in one compiled pass over the
    nodes (the same stencils as the NumPy functions above, which stay the reference; tests
    compare the two). The sub-grid term is NumPy in both.
    """
    op.check_fd_order(fd_order)
    if backend == "numba" and u.shape[0] in (2, 3):
        force = np.empty_like(u)
        uc, pc = np.ascontiguousarray(u), np.ascontiguousarray(p)
        if fd_order == 2:
            (_forces_2d if u.shape[0] == 2 else _forces_3d)(uc, pc, h, mu, force)
        else:
            _wide(uc, pc, h, mu, fd_order, force)
    else:
        force = -op.gradient(p, h, fd_order)
        if mu != 0.0:
            force += viscous_force(u, mu, h, fd_order)
    nu_t_max = 0.0
    if check_model(model) == "smagorinsky":
        f_sgs, nu_t = sgs_force(rho, u, h, cs, fd_order)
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


# Orders 4 and 6: the same terms with the stencil weights as arguments (c1 = operators.D1,
# c2 = operators.D2 of the order); the second-order kernels above stay as written. The
# inputs come padded periodically (u by 2r ghost layers, p by r), so no index wraps, and the
# stencil's offset loop sits outside the contiguous last axis, which vectorises.
def _wide(u: Array, p: Array, h: float, mu: float, order: int, out: Array) -> None:
    r = len(op.D1[order])
    pu = np.pad(u, [(0, 0)] + [(2 * r, 2 * r)] * p.ndim, mode="wrap")
    pp = np.pad(p, r, mode="wrap")
    c1, c2 = np.array(op.D1[order]), np.array(op.D2[order])
    (_forces_wide_2d if p.ndim == 2 else _forces_wide_3d)(pu, pp, h, mu, c1, c2, out)


@numba.njit(cache=True)
def _forces_wide_2d(U, P, h, mu, c1, c2, out):
    r = c1.size
    R = 2 * r
    nx, ny = out.shape[1], out.shape[2]
    mx, my = nx + 2 * r, ny + 2 * r
    d0 = np.zeros((mx, my))  # du/dx and dv/dy on the mesh padded by r
    d1 = np.zeros((mx, my))
    for i in range(mx):
        for s in range(1, r + 1):
            w = c1[s - 1] / h
            for j in range(my):
                d0[i, j] += w * (U[0, i + r + s, j + r] - U[0, i + r - s, j + r])
                d1[i, j] += w * (U[1, i + r, j + r + s] - U[1, i + r, j + r - s])
    c = mu / (h * h)
    g = 1.0 / h
    m = mu / (3.0 * h)
    k = 4.0 / 3.0
    centre = c * c2[0] * (k + 1.0)
    for i in range(nx):
        ii, ip = i + R, i + r
        for j in range(ny):
            out[0, i, j] = centre * U[0, ii, j + R]
            out[1, i, j] = centre * U[1, ii, j + R]
        for s in range(1, r + 1):
            w1 = c1[s - 1]
            w2 = c * c2[s]
            for j in range(ny):
                jj, jp = j + R, j + r
                out[0, i, j] += (-g * w1 * (P[ip + s, jp] - P[ip - s, jp])
                                 + w2 * (k * (U[0, ii + s, jj] + U[0, ii - s, jj])
                                         + U[0, ii, jj + s] + U[0, ii, jj - s])
                                 + m * w1 * (d1[ip + s, jp] - d1[ip - s, jp]))
                out[1, i, j] += (-g * w1 * (P[ip, jp + s] - P[ip, jp - s])
                                 + w2 * (k * (U[1, ii, jj + s] + U[1, ii, jj - s])
                                         + U[1, ii + s, jj] + U[1, ii - s, jj])
                                 + m * w1 * (d0[ip, jp + s] - d0[ip, jp - s]))


@numba.njit(cache=True)
def _forces_wide_3d(U, P, h, mu, c1, c2, out):
    r = c1.size
    R = 2 * r
    nx, ny, nz = out.shape[1], out.shape[2], out.shape[3]
    mx, my, mz = nx + 2 * r, ny + 2 * r, nz + 2 * r
    d = np.zeros((3, mx, my, mz))  # d[a] = du_a/dx_a on the mesh padded by r
    for i in range(mx):
        for j in range(my):
            for s in range(1, r + 1):
                w = c1[s - 1] / h
                for q in range(mz):
                    d[0, i, j, q] += w * (U[0, i + r + s, j + r, q + r]
                                          - U[0, i + r - s, j + r, q + r])
                    d[1, i, j, q] += w * (U[1, i + r, j + r + s, q + r]
                                          - U[1, i + r, j + r - s, q + r])
                    d[2, i, j, q] += w * (U[2, i + r, j + r, q + r + s]
                                          - U[2, i + r, j + r, q + r - s])
    c = mu / (h * h)
    g = 1.0 / h
    m = mu / (3.0 * h)
    k = 4.0 / 3.0
    centre = c * c2[0] * (k + 2.0)
    for i in range(nx):
        ii, ip = i + R, i + r
        for j in range(ny):
            jj, jp = j + R, j + r
            for q in range(nz):
                for a in range(3):
                    out[a, i, j, q] = centre * U[a, ii, jj, q + R]
            for s in range(1, r + 1):
                w1 = c1[s - 1]
                w2 = c * c2[s]
                for q in range(nz):
                    qq, qp = q + R, q + r
                    out[0, i, j, q] += (
                        -g * w1 * (P[ip + s, jp, qp] - P[ip - s, jp, qp])
                        + w2 * (k * (U[0, ii + s, jj, qq] + U[0, ii - s, jj, qq])
                                + U[0, ii, jj + s, qq] + U[0, ii, jj - s, qq]
                                + U[0, ii, jj, qq + s] + U[0, ii, jj, qq - s])
                        + m * w1 * (d[1, ip + s, jp, qp] - d[1, ip - s, jp, qp]
                                    + d[2, ip + s, jp, qp] - d[2, ip - s, jp, qp]))
                    out[1, i, j, q] += (
                        -g * w1 * (P[ip, jp + s, qp] - P[ip, jp - s, qp])
                        + w2 * (k * (U[1, ii, jj + s, qq] + U[1, ii, jj - s, qq])
                                + U[1, ii + s, jj, qq] + U[1, ii - s, jj, qq]
                                + U[1, ii, jj, qq + s] + U[1, ii, jj, qq - s])
                        + m * w1 * (d[0, ip, jp + s, qp] - d[0, ip, jp - s, qp]
                                    + d[2, ip, jp + s, qp] - d[2, ip, jp - s, qp]))
                    out[2, i, j, q] += (
                        -g * w1 * (P[ip, jp, qp + s] - P[ip, jp, qp - s])
                        + w2 * (k * (U[2, ii, jj, qq + s] + U[2, ii, jj, qq - s])
                                + U[2, ii + s, jj, qq] + U[2, ii - s, jj, qq]
                                + U[2, ii, jj + s, qq] + U[2, ii, jj - s, qq])
                        + m * w1 * (d[0, ip, jp, qp + s] - d[0, ip, jp, qp - s]
                                    + d[1, ip, jp, qp + s] - d[1, ip, jp, qp - s]))

"""Fourier-Galerkin numerics for incompressible flow in a periodic box [0, L]^d.

The state is the half-spectrum ``uh = rfftn(u)`` of the velocity, shape (d, n, ..., n//2+1).
The momentum equation in rotational form, du/dt = P[u x omega] + nu lap u (the pressure and
|u|^2/2 are gradients, which the Leray projector P removes), with the product dealiased by
the 2/3 rule. Time: integrating-factor (Lawson) RK4, so the viscous term is integrated
exactly: a flow whose nonlinear term is a gradient (Taylor-Green, Beltrami) decays exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft
from numpy.typing import NDArray

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True)
class Grid:
    """Wavenumbers of an n^d periodic grid of side ``length`` (real-to-complex layout)."""

    dim: int
    n: int
    length: float

    def __post_init__(self) -> None:
        if self.dim not in (2, 3):
            raise ValueError(f"dim = {self.dim!r} is out of range: allowed 2 or 3")
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 4 or self.n % 2:
            raise ValueError(f"n = {self.n!r} is out of range: an even integer >= 4")
        if not self.length > 0:
            raise ValueError(f"length = {self.length!r} is out of range: it must be > 0")

    @property
    def shape(self) -> tuple[int, ...]:
        return (self.n,) * self.dim

    @property
    def h(self) -> float:
        return self.length / self.n

    def k(self) -> list[Array]:
        """Broadcastable wavenumber components k_i (rad per unit length)."""
        k0 = 2.0 * math.pi / self.length
        full = np.fft.fftfreq(self.n, 1.0 / self.n) * k0
        half = np.fft.rfftfreq(self.n, 1.0 / self.n) * k0
        axes = [full] * (self.dim - 1) + [half]
        return np.meshgrid(*axes, indexing="ij", sparse=True)

    def k2(self) -> Array:
        return sum(ki * ki for ki in self.k())

    def dealias_mask(self) -> Array:
        """2/3 rule: keep modes with every |k_i| < n/3 (in units of 2 pi / L)."""
        k0 = 2.0 * math.pi / self.length
        keep = np.ones(self.k2().shape, dtype=bool)
        for ki in self.k():
            keep &= np.abs(ki) / k0 < self.n / 3.0
        return keep


def forward(u: Array, dim: int) -> CArray:
    axes = tuple(range(1, dim + 1))
    return scipy.fft.rfftn(u, axes=axes)  # scipy's: threads (hrsph_ref.threads.use_threads)


def inverse(uh: CArray, grid: Grid) -> Array:
    axes = tuple(range(1, grid.dim + 1))
    return scipy.fft.irfftn(uh, s=grid.shape, axes=axes)


def project(vh: CArray, k: list[Array], k2: Array) -> CArray:
    """Leray projection onto divergence-free fields: v - k (k.v) / |k|^2 (mean mode kept)."""
    kv = sum(ki * vi for ki, vi in zip(k, vh, strict=True))
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(k2 > 0, kv / np.where(k2 > 0, k2, 1.0), 0.0)
    return vh - np.stack([ki * f for ki in k])


def vorticity_hat(uh: CArray, k: list[Array]) -> CArray:
    """i k x u_hat: the scalar (1, ...) in 2-D, the vector (3, ...) in 3-D."""
    if len(k) == 2:
        return (1j * (k[0] * uh[1] - k[1] * uh[0]))[None]
    return 1j * np.stack([k[1] * uh[2] - k[2] * uh[1],
                          k[2] * uh[0] - k[0] * uh[2],
                          k[0] * uh[1] - k[1] * uh[0]])


def nonlinear(uh: CArray, grid: Grid, k: list[Array], k2: Array, mask: Array) -> CArray:
    """P[u x omega], products in physical space, dealiased by ``mask``."""
    u = inverse(uh, grid)
    w = inverse(vorticity_hat(uh, k), grid)
    if grid.dim == 2:
        c = np.stack([u[1] * w[0], -u[0] * w[0]])
    else:
        c = np.stack([u[1] * w[2] - u[2] * w[1],
                      u[2] * w[0] - u[0] * w[2],
                      u[0] * w[1] - u[1] * w[0]])
    return project(forward(c, grid.dim) * mask, k, k2)


def ifrk4_step(uh: CArray, dt: float, nu: float, grid: Grid, k: list[Array], k2: Array,
               mask: Array) -> CArray:
    """One Lawson RK4 step of du/dt = N(u) - nu k^2 u; viscous factors exact."""
    e1 = np.exp(-nu * k2 * dt)
    e2 = np.exp(-nu * k2 * dt / 2.0)

    def n(v: CArray) -> CArray:
        return nonlinear(v, grid, k, k2, mask)

    a = n(uh)
    b = n(e2 * (uh + 0.5 * dt * a))
    c = n(e2 * uh + 0.5 * dt * b)
    d = n(e1 * uh + dt * e2 * c)
    return e1 * uh + dt / 6.0 * (e1 * a + 2.0 * e2 * (b + c) + d)


def stable_dt(u: Array, grid: Grid, cfl: float) -> float:
    """Advective limit dt = cfl h / sum_i max|u_i|; RK4 is stable to about cfl 0.9 here
    (its imaginary-axis limit 2.83 over the largest kept wavenumber 2 pi / (3 h))."""
    s = float(sum(np.abs(ui).max() for ui in u))
    return math.inf if s == 0.0 else cfl * grid.h / s


def _parseval_weights(grid: Grid) -> Array:
    """Weights of the half-spectrum modes in a sum over the full spectrum (1 or 2)."""
    w = np.full(grid.k2().shape, 2.0)
    w[..., 0] = 1.0
    if grid.n % 2 == 0:
        w[..., -1] = 1.0
    return w


def mean_square(vh: CArray, grid: Grid) -> float:
    """Volume mean of sum_i v_i^2 from the half-spectrum (Parseval)."""
    npts = grid.n**grid.dim
    return float(np.sum(_parseval_weights(grid) * np.abs(vh) ** 2) / npts**2)


def kinetic_energy_mean(uh: CArray, grid: Grid) -> float:
    """<|u|^2 / 2> (rho = 1)."""
    return 0.5 * mean_square(uh, grid)


def enstrophy_mean(uh: CArray, grid: Grid) -> float:
    """<|omega|^2 / 2>, omega spectral."""
    return 0.5 * mean_square(vorticity_hat(uh, grid.k()), grid)


def divergence_max(uh: CArray, grid: Grid) -> float:
    """max |div u| in physical space (spectral derivative)."""
    dh = sum(1j * ki * ui for ki, ui in zip(grid.k(), uh, strict=True))
    return float(np.abs(inverse(dh[None], grid)).max())

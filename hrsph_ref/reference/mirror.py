"""The Fourier-Galerkin reference in one octant, for flows with the Taylor-Green mirror symmetry.

A 3-D velocity whose component u_i is odd in x_i and even in the other two coordinates about
0 (and so, being 2 pi periodic, about pi) keeps that symmetry under Navier-Stokes. It is then a
sum of products of sines and cosines, u_x = sum a_k sin(kx x) cos(ky y) cos(kz z) and so on,
and the box [0, 2 pi]^3 is known from the octant [0, pi]^3: the periodic n^3 solver's work is
done with real sine and cosine transforms (DST/DCT) of (n/2)^3 points, an eighth of it. The
arithmetic is the same Galerkin method (rotational form, 2/3 rule, Lawson RK4): the result is
the periodic solver's on n^3, to round-off (tested), so a 256^3 reference costs a 128^3 one.

The octant's points are x_j = (j + 1/2) h, j = 0 .. n/2 - 1, h = L / n (the DCT-II grid: a half
cell off the periodic solver's nodes, which changes nothing for a dealiased Galerkin method).
The state is the amplitudes a[i, kx, ky, kz] of component i on its own basis, every axis's
wavenumber 0 .. K-1 (K = ceil(n / 3), the kept modes; a sine's wavenumber 0 is 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
import scipy.fft
from numpy.typing import NDArray

Array = NDArray[np.float64]

# Parity of each field along (x, y, z): True = odd (sine), False = even (cosine).
VELOCITY = ((True, False, False), (False, True, False), (False, False, True))
VORTICITY = ((False, True, True), (True, False, True), (True, True, False))
SCALAR = (False, False, False)  # divergence, pressure


@dataclass(frozen=True)
class MirrorGrid:
    """The octant of an n^3 periodic box of side ``length`` (n even, >= 8)."""

    n: int
    length: float

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 8 or self.n % 2:
            raise ValueError(f"n = {self.n!r} is out of range: an even integer >= 8")
        if not self.length > 0:
            raise ValueError(f"length = {self.length!r} is out of range: it must be > 0")

    @property
    def m(self) -> int:
        """Points per side of the octant."""
        return self.n // 2

    @property
    def kept(self) -> int:
        """Wavenumbers 0 .. kept-1 per axis: the 2/3 rule's |k| < n/3 (in 2 pi / L)."""
        return math.ceil(self.n / 3.0)

    @property
    def h(self) -> float:
        return self.length / self.n

    @cached_property
    def k(self) -> list[Array]:
        k0 = 2.0 * math.pi / self.length
        j = np.arange(self.kept) * k0
        return np.meshgrid(j, j, j, indexing="ij", sparse=True)

    @cached_property
    def k2(self) -> Array:
        return sum(ki * ki for ki in self.k)

    @cached_property
    def mean_weights(self) -> Array:
        """<f^2> = sum w a^2: the mean of cos^2 or sin^2 is 1/2, of cos(0)^2 is 1."""
        w1 = np.where(np.arange(self.kept) == 0, 1.0, 0.5)
        return w1[:, None, None] * w1[None, :, None] * w1[None, None, :]

    def points(self) -> Array:
        """Octant point coordinates (3, m, m, m)."""
        x = (np.arange(self.m) + 0.5) * self.h
        return np.stack(np.meshgrid(x, x, x, indexing="ij"))


def _axis_weights(kept: int, odd: bool, m: int, forward: bool) -> Array:
    """Per-axis factor between amplitudes and scipy's unnormalised DCT/DST coefficients."""
    w = np.full(kept, 1.0 / m if forward else 0.5)
    if not odd:
        w[0] = 1.0 / (2 * m) if forward else 1.0
    return w


@lru_cache(maxsize=64)
def _weights(kept: int, m: int, parity: tuple[bool, bool, bool], forward: bool) -> Array:
    """The three axes' factors as one (kept, kept, kept) array."""
    w = [_axis_weights(kept, odd, m, forward) for odd in parity]
    return w[0][:, None, None] * w[1][None, :, None] * w[2][None, None, :]


def _along(ax: int, sl: slice) -> tuple[slice, ...]:
    return tuple(sl if i == ax else slice(None) for i in range(3))


def to_physical(a: Array, parity: tuple[bool, bool, bool], g: MirrorGrid) -> Array:
    """Values on the octant's points of sum_k a_k phi_k (phi the parity's sine/cosine basis).

    Per axis a DCT-III or DST-III of the amplitudes zero-padded to m, the small axes first."""
    f = a * _weights(g.kept, g.m, parity, False)
    for ax in (2, 1, 0):
        if parity[ax]:  # coefficient j of the DST is the wavenumber j + 1
            f = scipy.fft.dst(f[_along(ax, slice(1, None))], type=3, n=g.m, axis=ax)
        else:
            f = scipy.fft.dct(f, type=3, n=g.m, axis=ax)
    return f


def to_amplitudes(f: Array, parity: tuple[bool, bool, bool], g: MirrorGrid) -> Array:
    """The kept amplitudes of octant values f (the inverse of to_physical on kept modes)."""
    a = f
    for ax in (0, 1, 2):
        if parity[ax]:
            y = scipy.fft.dst(a, type=2, axis=ax)[_along(ax, slice(0, g.kept - 1))]
            zero = np.zeros([1 if i == ax else y.shape[i] for i in range(3)])
            a = np.concatenate([zero, y], axis=ax)
        else:
            a = scipy.fft.dct(a, type=2, axis=ax)[_along(ax, slice(0, g.kept))]
    return a * _weights(g.kept, g.m, parity, True)


def project(c: Array, g: MirrorGrid) -> Array:
    """Remove the gradient part: c - k (k.c) / |k|^2 (div of the sine/cosine fields is k.c)."""
    k, k2 = g.k, g.k2
    kc = k[0] * c[0] + k[1] * c[1] + k[2] * c[2]
    f = np.divide(kc, k2, out=np.zeros_like(kc), where=k2 > 0)
    return np.stack([c[i] - k[i] * f for i in range(3)])


def vorticity(c: Array, g: MirrorGrid) -> Array:
    """Amplitudes of curl u on the VORTICITY bases: -(k x c)."""
    kx, ky, kz = g.k
    return np.stack([kz * c[1] - ky * c[2], kx * c[2] - kz * c[0], ky * c[0] - kx * c[1]])


def velocity(c: Array, g: MirrorGrid) -> Array:
    return np.stack([to_physical(c[i], VELOCITY[i], g) for i in range(3)])


def nonlinear(c: Array, g: MirrorGrid) -> Array:
    """P[u x omega] on the kept modes (the truncation to them is the 2/3 rule)."""
    u = velocity(c, g)
    wa = vorticity(c, g)
    w = np.stack([to_physical(wa[i], VORTICITY[i], g) for i in range(3)])
    prod = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    return project(np.stack([to_amplitudes(prod[i], VELOCITY[i], g) for i in range(3)]), g)


def ifrk4_step(c: Array, dt: float, nu: float, g: MirrorGrid) -> Array:
    """One Lawson RK4 step, as spectral.ifrk4_step."""
    e1 = np.exp(-nu * g.k2 * dt)
    e2 = np.exp(-nu * g.k2 * dt / 2.0)
    a = nonlinear(c, g)
    b = nonlinear(e2 * (c + 0.5 * dt * a), g)
    cc = nonlinear(e2 * c + 0.5 * dt * b, g)
    d = nonlinear(e1 * c + dt * e2 * cc, g)
    return e1 * c + dt / 6.0 * (e1 * a + 2.0 * e2 * (b + cc) + d)


def mean_square(c: Array, g: MirrorGrid) -> float:
    """Box mean of sum_i f_i^2 (the octant's mean: the squares are even)."""
    return float(np.sum(g.mean_weights * c * c))


def kinetic_energy_mean(c: Array, g: MirrorGrid) -> float:
    return 0.5 * mean_square(c, g)


def enstrophy_mean(c: Array, g: MirrorGrid) -> float:
    return 0.5 * mean_square(vorticity(c, g), g)


def divergence_max(c: Array, g: MirrorGrid) -> float:
    kc = g.k[0] * c[0] + g.k[1] * c[1] + g.k[2] * c[2]
    return float(np.abs(to_physical(kc, SCALAR, g)).max())


def from_periodic(u: Array, g: MirrorGrid) -> tuple[Array, float]:
    """Amplitudes of a periodic field u (3, n, n, n) on the nodes j h, and how far it is from
    the mirror symmetry: the largest difference over the whole box between its kept modes and
    the symmetric field unfolded from the octant, over max |u| (round-off for a symmetric
    field; the octant's points alone would miss an asymmetric part that vanishes on them).

    The field is moved half a cell by its Fourier series (exact for the kept modes) so that
    its octant values sit on the DCT grid."""
    n = g.n
    kf = np.fft.fftfreq(n, 1.0 / n)
    kh = np.fft.rfftfreq(n, 1.0 / n)
    keep = (np.abs(kf) < n / 3.0)[:, None, None] & (np.abs(kf) < n / 3.0)[None, :, None] \
        & (np.abs(kh) < n / 3.0)[None, None, :]
    shift = [np.exp(1j * math.pi * kk / n) for kk in (kf, kf, kh)]  # e^{i k h / 2}
    phase = shift[0][:, None, None] * shift[1][None, :, None] * shift[2][None, None, :]
    m = g.m
    c = np.empty((3, g.kept, g.kept, g.kept))
    box = np.empty((3, n, n, n))
    for i in range(3):
        box[i] = scipy.fft.irfftn(scipy.fft.rfftn(u[i]) * keep * phase, s=(n, n, n))
        c[i] = to_amplitudes(box[i, :m, :m, :m], VELOCITY[i], g)
    off = float(np.abs(to_periodic(c, g) - box).max())
    scale = max(float(np.abs(u).max()), 1e-300)
    return project(c, g), off / scale


def to_periodic(c: Array, g: MirrorGrid) -> Array:
    """The full box's velocity (3, n, n, n) on the octant grid's extension, points (j+1/2) h:
    each component mirrored across 0 (x -> -x) and pi with its parity."""
    u = velocity(c, g)
    out = []
    for i in range(3):
        f = u[i]
        for ax in range(3):
            sign = -1.0 if VELOCITY[i][ax] else 1.0
            # the points (j + 1/2) h for j = m .. n-1 are 2 pi - the octant's, reversed
            f = np.concatenate([f, sign * np.flip(f, axis=ax)], axis=ax)
        out.append(f)
    return np.stack(out)

"""Spectral diagnostics of periodic mesh fields: vorticity, enstrophy, energy spectra, the
effective viscosity, the spurious-braid-vortex criterion, a random solenoidal field of
prescribed spectrum, and the detection of energy piling up at the highest wavenumbers.

Fields are (d, n, ..., n) arrays on an n^d periodic mesh of side ``length`` (axis i is x_i),
as the solver's ``u_mesh``. Derivatives are spectral, so these measures do not share the
central-difference error of the solver they judge.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from .diagnostics import dissipation_rate
from .reference import spectral as sp

Array = NDArray[np.float64]


def _grid(u: Array, length: float) -> sp.Grid:
    return sp.Grid(u.shape[0], u.shape[1], length)


def vorticity(u: Array, length: float) -> Array:
    """Spectral vorticity: shape (n, n) in 2-D, (3, n, n, n) in 3-D."""
    g = _grid(u, length)
    w = sp.inverse(sp.vorticity_hat(sp.forward(u, g.dim), g.k()), g)
    return w[0] if g.dim == 2 else w


def enstrophy_mean(u: Array, length: float) -> float:
    """<|omega|^2 / 2>, omega spectral."""
    g = _grid(u, length)
    return sp.enstrophy_mean(sp.forward(u, g.dim), g)


def energy_spectrum(u: Array, length: float) -> tuple[Array, Array]:
    """Shell spectrum E(k), k = 0, 1, ... in units of 2 pi / L, so that sum_k E(k) = <|u|^2/2>.

    Shell k holds the modes with k - 1/2 <= |k| < k + 1/2; the 4 pi k^2 <|u_hat|^2/2>
    is this sum in the continuum limit.
    """
    g = _grid(u, length)
    uh = sp.forward(u, g.dim)
    k0 = 2.0 * math.pi / length
    shell = np.rint(np.sqrt(g.k2()) / k0).astype(int)
    w = sp._parseval_weights(g) * np.sum(np.abs(uh) ** 2, axis=0) / (2.0 * g.n ** (2 * g.dim))
    e = np.bincount(shell.ravel(), weights=w.ravel())
    return np.arange(e.size, dtype=float), e


def effective_viscosity_ratio(t: ArrayLike, e: ArrayLike, z: ArrayLike, mu: float) -> Array:
    """mu_eff / mu = epsilon / (2 mu enstrophy), epsilon = -dE/dt, pointwise.

    For incompressible periodic flow epsilon = 2 mu enstrophy exactly: the ratio is 1 for an
    exact solver, above 1 where the scheme dissipates more than the resolved viscous term.
    """
    return dissipation_rate(t, e) / (2.0 * mu * np.asarray(z, dtype=float))


def effective_viscosity_at(t: ArrayLike, e: ArrayLike, z: ArrayLike, mu: float, t1: float,
                           half_width: float = 0.05) -> float:
    """mu_eff / mu at t1, epsilon from the least-squares slope of E over [t1 - w, t1 + w].

    A weakly compressible run's energy carries acoustic oscillations (periods of order L / c =
    0.1 here) whose time derivative can be a large part of -dE/dt; pass the kinetic plus the
    acoustic energy (which the inviscid dynamics exchange, not dissipate), and a window over a
    few acoustic periods. The same estimate is applied to every solver.
    """
    t, e, z = (np.asarray(a, dtype=float) for a in (t, e, z))
    sel = (t >= t1 - half_width) & (t <= t1 + half_width) & np.isfinite(e)
    if sel.sum() < 3:
        return math.nan
    eps = -np.polyfit(t[sel] - t1, e[sel], 2)[1]  # quadratic fit: slope at t1 unbiased to O(w^2)
    return float(eps / (2.0 * mu * np.interp(t1, t, z)))


# ------------------------------------------------------------------ spurious braid vortex


@dataclass(frozen=True)
class BraidCriterion:
    """Vortex cores of the double shear layer, and when one of them is spurious.

    A core is a point where |omega| is the largest in a periodic window of half-width
    ``window`` (fraction of L), at least ``min_fraction`` of max |omega|, and rotation-dominated:
    the normalised Okubo-Weiss number q = (omega^2 - s^2) / (omega^2 + s^2) above ``min_rotation``
    (s^2 the strain rate squared; 1 in a vortex core, 0 in a parallel shear layer, below 0 in a
    braid, which strain dominates). Each layer rolls up into one vortex per period, of the
    layer's sign; a second core of the same sign is the spurious braid vortex.
    Why 0.5: the arms of the rolled-up spiral are curved shear layers with q between 0 and
    about 0.3 and are local maxima of |omega| in a window that misses the core; a vortex core,
    spurious or not, has q near 1 (checked on the spectral reference at t = 1: 256^2 and 128^2
    give one core per sign with q > 0.5 and six arm points with q in (0.1, 0.5); 64^2 gives two
    extra cores per sign in the braids, with |omega| = 44 of 59 and q > 0.7).
    Why 0.5 of max |omega|: on hrSPH's diffused 100^2 field at t = 1.25 the spiral arms, where
    they wind round the core, are local maxima with q = 0.67 but |omega| = 0.38 of the core's;
    the spurious braid vortices of the 64^2 spectral run have 0.75 of it.
    """

    window: float = 0.1
    min_fraction: float = 0.5
    min_rotation: float = 0.5

    def __post_init__(self) -> None:
        for name, lo, hi in (("window", 0.0, 0.5), ("min_fraction", 0.0, 1.0),
                             ("min_rotation", 0.0, 1.0)):
            v = getattr(self, name)
            if not lo < v <= hi:
                raise ValueError(f"{name} = {v!r} is out of range: allowed ({lo:g}, {hi:g}]")


def vortex_cores(u: Array, length: float, crit: BraidCriterion = BraidCriterion()
                 ) -> list[tuple[float, float, float]]:
    """(x, y, omega) of every vortex core of a 2-D field, by the criterion above."""
    g = _grid(u, length)
    if g.dim != 2:
        raise ValueError(f"dim = {g.dim} is out of range: the braid criterion is 2-D")
    k = g.k()
    uh = sp.forward(u, 2)
    d = [[sp.inverse((1j * k[j] * uh[i])[None], g)[0] for j in range(2)] for i in range(2)]
    w = d[1][0] - d[0][1]
    s2 = (d[0][0] - d[1][1]) ** 2 + (d[1][0] + d[0][1]) ** 2
    aw = np.abs(w)
    size = 2 * max(1, round(crit.window * g.n)) + 1
    peak = (aw == ndimage.maximum_filter(aw, size=size, mode="wrap"))
    q = (w * w - s2) / np.maximum(w * w + s2, 1e-300)
    sel = peak & (aw >= crit.min_fraction * aw.max()) & (q > crit.min_rotation)
    i, j = np.nonzero(sel)
    return [(float(a * g.h), float(b * g.h), float(w[a, b])) for a, b in zip(i, j, strict=True)]


def spurious_braid_vortex(u: Array, length: float, crit: BraidCriterion = BraidCriterion()
                          ) -> tuple[bool, int, int]:
    """(spurious?, cores of negative, of positive vorticity): spurious if either sign has
    more than the one core per period of a clean roll-up."""
    cores = vortex_cores(u, length, crit)
    neg = sum(1 for c in cores if c[2] < 0)
    pos = len(cores) - neg
    return (neg > 1 or pos > 1), neg, pos


def second_core_fraction(u: Array, length: float, crit: BraidCriterion = BraidCriterion()
                         ) -> float:
    """|omega| of the strongest second core of either sign over max |omega| (0 if none), for
    cores found with any strength: recorded, it lets the threshold be judged after a run."""
    weak = dataclasses.replace(crit, min_fraction=1e-3)
    cores = vortex_cores(u, length, weak)
    wmax = max((abs(c[2]) for c in cores), default=0.0)
    second = 0.0
    for sign in (-1.0, 1.0):
        mags = sorted((abs(c[2]) for c in cores if c[2] * sign > 0), reverse=True)
        if len(mags) > 1:
            second = max(second, mags[1])
    return second / wmax if wmax > 0 else 0.0


# ------------------------------------------------------------------ isotropic turbulence


def model_spectrum(k: Array, k0: float) -> Array:
    """E(k) proportional to k^4 exp(-2 (k / k0)^2) (peak at k0), unnormalised."""
    return (k / k0) ** 4 * np.exp(-2.0 * (k / k0) ** 2)


def random_solenoidal_field(n: int, dim: int, length: float, spectrum: Callable[[Array], Array],
                            seed: int, kmax: int | None = None) -> Array:
    """A random divergence-free field whose shell spectrum is ``spectrum(k)`` exactly on the
    shells 1..kmax (default n/2 - 1, the largest complete shell) and zero above.

    White noise (seeded), projected onto divergence-free fields, then scaled shell by shell:
    the phases are random, the shell energies are those prescribed. The Nyquist planes are
    zeroed (no complete shell reaches them), so the field is solenoidal for spectral and
    real-valued derivatives alike.
    """
    g = sp.Grid(dim, n, length)
    kmax = n // 2 - 1 if kmax is None else kmax
    if not 1 <= kmax <= n // 2 - 1:
        raise ValueError(f"kmax = {kmax!r} is out of range: allowed [1, {n // 2 - 1}]")
    rng = np.random.default_rng(seed)
    k, k2 = g.k(), g.k2()
    uh = sp.project(sp.forward(rng.standard_normal((dim, *g.shape)), dim), k, k2)
    k0 = 2.0 * math.pi / length
    shell = np.rint(np.sqrt(k2) / k0).astype(int)
    keep = (shell >= 1) & (shell <= kmax)
    for ki in k:
        keep &= np.abs(np.rint(ki / k0)) < n // 2
    uh = uh * keep
    w = sp._parseval_weights(g) * np.sum(np.abs(uh) ** 2, axis=0) / (2.0 * n ** (2 * dim))
    have = np.bincount(shell.ravel(), weights=w.ravel(), minlength=kmax + 1)
    want = np.zeros_like(have)
    ks = np.arange(1, kmax + 1, dtype=float)
    want[1:kmax + 1] = spectrum(ks)
    scale = np.sqrt(np.divide(want, have, out=np.zeros_like(have), where=have > 0))
    return sp.inverse(uh * scale[np.minimum(shell, kmax)] * keep, g)


def tail_slope(k: Array, e: Array, kmax: float, band: tuple[float, float] = (0.5, 1.0)) -> float:
    """Least-squares slope of log E against log k over the shells in band * kmax."""
    sel = (k >= band[0] * kmax) & (k <= band[1] * kmax) & (e > 0)
    if sel.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(k[sel]), np.log(e[sel]), 1)[0])


# Energy "piles up" when E(k) rises with k over the upper half of the resolved shells: a
# resolved flow (DNS or LES) has a spectrum falling there (-5/3 or steeper); a flow whose
# cascade finds no dissipation fills the last shells towards equipartition (E ~ k^2).
PILE_UP_SLOPE = 0.0

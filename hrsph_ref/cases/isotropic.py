"""Decaying isotropic turbulence on the periodic cube [0, 2 pi]^3.

The thesis started from a filtered, down-sampled snapshot of the JHU forced isotropic
turbulence database, which is not reachable here; this case starts instead from a random
solenoidal field (hrsph_ref.spectra.random_solenoidal_field) with the shell spectrum
E(k) ~ k^4 exp(-2 (k / k0)^2), seeded, scaled so that the largest initial speed is U = 1 (as in
the other cases: Ma = U / c is then the largest initial Mach number; at 64^3, seed 1,
E_k(0) = 0.0704 = 3 u'^2 / 2, so u' = 0.217).
Re = U L / nu with L = 1. Uniform initial density: the initial pressure is not in balance, so
a weak acoustic transient of relative size Ma^2 follows.

A run has failed when it blows up (the solver stops it: NaN, negative density, energy growth)
or when energy piles up at the highest wavenumbers: the spectrum's log-slope over the upper
half of the resolved shells, k in [n/6, n/3] (n/3: the 2/3-rule cut-off of the reference,
and about where M'4 remeshing and central differences stop resolving), is positive while
those shells hold more than TAIL_MIN_FRACTION of the energy (a round-off floor at t = 0 is
flat, but holds nothing). hrSPH's mesh also carries the cube's corner modes, shells up to
n sqrt(3) / 2, which that band does not see: energy also "piles up at the grid scale" when
some shell beyond GRID_BAND n/3 holds more than the shell at n/3 (a spectrum falling through
the cut-off cannot rise again), again above TAIL_MIN_FRACTION. The unfiltered remeshing's
failure at 64^3 showed as that: E(k) peaking at k = 49 with 4 % of the energy, 6.7 to 11.9
times E(n/3), while the stable runs' shells beyond n/3 stayed below half of E(n/3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import figures, output, spectra
from .. import operators as op
from ..diagnostics import kinetic_energy
from ..interpolation import node_positions
from ..params import Physics, check_ma, check_n, check_positive, check_range, check_re
from ..timestep import velocity_gradient_norm
from .base import Case, Snapshot

Array = np.ndarray
TAIL_BAND = (0.5, 1.0)  # fraction of n/3, the 2/3-rule cutoff
TAIL_MIN_FRACTION = 1e-6
GRID_BAND = 1.25  # shells beyond 1.25 n/3: past the falling tail's neighbouring shells


@dataclass
class Params:
    n: int = field(default=64, metadata={"help": "particles (and mesh nodes) per side, >= 8"})
    re: float = field(default=2000.0, metadata={"help": "Reynolds number U L / nu, > 0"})
    ma: float = field(default=0.1, metadata={"help": "Mach number U / c, in (0, 0.3]"})
    t_end: float | None = field(default=5.0, metadata={"help": "end time (> 0)"})
    k0: float = field(default=4.0, metadata={
        "help": "peak wavenumber of the initial spectrum k^4 exp(-2 (k/k0)^2), in (0, n/4]"})
    seed: int = field(default=1, metadata={"help": "seed of the random initial field, >= 0"})

    def __post_init__(self) -> None:
        check_n(self.n)
        check_re(self.re)
        check_ma(self.ma)
        check_positive("t_end", self.t_end)
        check_range("k0", self.k0, 0.0, self.n / 4)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed = {self.seed!r} is out of range: an integer >= 0")


def physics(p: Params) -> Physics:
    return Physics(dim=3, n=p.n, length=2.0 * math.pi, re=p.re, ma=p.ma)


def t_end(p: Params) -> float:
    return 5.0 if p.t_end is None else p.t_end


def initial_velocity(p: Params) -> Array:
    """The seeded random field, (3, n, n, n), scaled to max |u| = 1."""
    u = spectra.random_solenoidal_field(p.n, 3, 2.0 * math.pi,
                                        lambda k: spectra.model_spectrum(k, p.k0), p.seed)
    return u / math.sqrt(float(np.einsum("i...,i...->...", u, u).max()))


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    return x, initial_velocity(p).reshape(3, -1), np.full(phys.particles,
                                                          phys.rho0 * phys.h**3)


def tail(p: Params, u_mesh: Array) -> tuple[float, float, float, float]:
    """(log-slope, energy fraction) of the spectrum over the tail band, and (ratio, energy
    fraction) of grid_pile_up beyond it."""
    k, e = spectra.energy_spectrum(u_mesh, 2.0 * math.pi)
    kmax = p.n / 3
    band = (k >= TAIL_BAND[0] * kmax) & (k <= TAIL_BAND[1] * kmax)
    return (spectra.tail_slope(k, e, kmax, TAIL_BAND), float(e[band].sum() / e.sum()),
            *grid_pile_up(k, e, kmax))


def grid_pile_up(k: Array, e: Array, kmax: float) -> tuple[float, float]:
    """(largest E(k) over the shells k > GRID_BAND kmax divided by E at the shell nearest
    kmax, the energy fraction of those shells); a ratio above 1 with a fraction above
    TAIL_MIN_FRACTION is a pile-up at the grid scale."""
    beyond = k > GRID_BAND * kmax
    total = float(e.sum())
    if not beyond.any() or total <= 0.0:
        return 0.0, 0.0
    at = float(e[int(np.argmin(np.abs(k - kmax)))])
    top = float(e[beyond].max())
    ratio = top / at if at > 0 else (math.inf if top > 0 else 0.0)
    return ratio, float(e[beyond].sum()) / total


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    slope, frac, grid_ratio, grid_frac = tail(p, s.u_mesh)
    return {
        "E_k": kinetic_energy(s.m, s.u) / (phys.rho0 * phys.volume),
        "tail_slope": slope,
        "tail_fraction": frac,
        "grid_ratio": grid_ratio,
        "grid_fraction": grid_frac,
        "grad_norm": velocity_gradient_norm(op.velocity_gradient(s.u_mesh, phys.h)),
    }


def _lagrangian_cfl(cols: dict[str, Array]) -> Array:
    """dt of each step times ||grad u|| at its start (the solver's Lagrangian number)."""
    c = np.full(cols["t"].shape, math.nan)
    if "dt" in cols and cols["t"].size > 1:
        c[1:] = cols["dt"][1:] * cols["grad_norm"][:-1]
    return c


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, Any]:
    piled = (cols["tail_slope"] > spectra.PILE_UP_SLOPE) & (
        cols["tail_fraction"] > TAIL_MIN_FRACTION)
    i = np.nonzero(piled)[0]
    g_ratio = cols["grid_ratio"]
    j = np.nonzero((g_ratio > 1.0) & (cols["grid_fraction"] > TAIL_MIN_FRACTION))[0]
    cfl = _lagrangian_cfl(cols)
    return {
        "grid_pile_up": bool(j.size),
        "grid_pile_up_t": float(cols["t"][j[0]]) if j.size else None,
        "grid_ratio_max": float(np.nanmax(g_ratio)),
        "E_k_start": float(cols["E_k"][0]),
        "E_k_end": float(cols["E_k"][-1]),
        "tail_slope_end": float(cols["tail_slope"][-1]),
        "tail_fraction_end": float(cols["tail_fraction"][-1]),
        "pile_up": bool(i.size),
        "pile_up_t": float(cols["t"][i[0]]) if i.size else None,
        "lagrangian_cfl_max": float(np.nanmax(cfl)) if np.isfinite(cfl).any() else None,
        "spectrum_verdict": (f"failed: energy piles up at the highest wavenumbers from t = "
                    f"{cols['t'][i[0]]:.3g} (tail slope {cols['tail_slope'][i[0]]:+.2f})"
                    if i.size else "no energy pile-up at the highest wavenumbers (tail slope "
                    f"at the end {cols['tail_slope'][-1]:+.2f})"),
    }


def verdict(summary: dict[str, Any]) -> str:
    """The run's verdict: failed (blow-up or pile-up, and why) or stable."""
    # summaries written before the full verdict existed held the spectrum's as "verdict"
    spectrum = summary.get("spectrum_verdict", summary.get("verdict", ""))
    grid = (f"energy piles up at the grid scale (shells beyond {GRID_BAND:g} n/3) from t = "
            f"{summary['grid_pile_up_t']:.3g}" if summary.get("grid_pile_up") else "")
    if summary["status"] == "interrupted":
        return f"interrupted at t = {summary['t']:.3g}; up to then " + spectrum
    if summary["status"] == "unstable":
        return (f"failed: blow-up at t = {summary['t']:.3g} ({summary['reason']})"
                + (f"; {grid}" if grid else ""))
    if summary["pile_up"]:
        return spectrum
    if grid:
        return f"failed: {grid}"
    return f"stable to t = {summary['t']:.3g}; " + spectrum


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    output.write_csv(out / "energy.csv", {
        "t": cols["t"], "E_k": cols["E_k"], "tail_slope": cols["tail_slope"],
        "tail_fraction": cols["tail_fraction"], "grid_ratio": cols["grid_ratio"],
        "grid_fraction": cols["grid_fraction"], "lagrangian_cfl": _lagrangian_cfl(cols)})
    k, e0 = spectra.energy_spectrum(initial_velocity(p), phys.length)
    _, e1 = spectra.energy_spectrum(s.u_mesh, phys.length)
    output.write_csv(out / "spectra.csv", {"k": k, "E_initial": e0, "E_end": e1})
    plt = figures.plt
    fig, ax = plt.subplots(figsize=(5, 4))
    sel = k >= 1
    ax.loglog(k[sel], e0[sel], "k:", label="t = 0")
    ax.loglog(k[sel], e1[sel], "b-", label=f"t = {s.t:.3g}")
    kk = np.array([2.0, p.n / 2])
    j = int(np.argmin(np.abs(k - 4)))
    ax.loglog(kk, e1[j] * (kk / k[j]) ** (-5 / 3), "r--", label="$k^{-5/3}$")
    ax.axvline(p.n / 3, color="0.6", lw=0.8)
    ax.set_ylim(max(e1[sel].min(), 1e-12 * e1.max()), 2 * max(e0.max(), e1.max()))
    ax.set_xlabel("k")
    ax.set_ylabel("E(k)")
    ax.legend()
    ax.set_title(f"isotropic {p.n}^3, Re={p.re:g}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "spectra.png", dpi=100)
    plt.close(fig)
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
    a.plot(cols["t"], cols["E_k"], "b-")
    a.set_xlabel("t")
    a.set_ylabel("$E_k$")
    b.plot(cols["t"], _lagrangian_cfl(cols), "g-")
    b.set_xlabel("t")
    b.set_ylabel(r"Lagrangian CFL $dt\,\|\nabla u\|$")
    fig.tight_layout()
    fig.savefig(out / "energy.png", dpi=100)
    plt.close(fig)
    return ["energy.csv", "spectra.csv", "spectra.png", "energy.png"]


CASE = Case(
    name="isotropic",
    summary="decaying isotropic turbulence from a seeded random solenoidal field, periodic "
    "[0, 2 pi]^3; spectra, Lagrangian CFL, failure detection",
    params=Params,
    physics=physics,
    t_end=t_end,
    initial=initial,
    record=record,
    measures=measures,
    verdict=verdict,
    write=write,
    energy_rise_limit=0.02,
)

"""Thin double shear layer (Brown & Minion 1995) on the periodic unit square.

u = tanh(a min(y - 1/4, 3/4 - y)), v = delta sin(2 pi (x + 1/4)), a = 80 (the thesis; Brown &
Minion's thin layer is a = 100), delta = 0.05; uniform initial density and pressure.
Measures: E_k = integral rho |u|^2 / 2, enstrophy = integral omega^2 / 2 (omega spectral),
mu_eff / mu = epsilon / (2 mu enstrophy) with epsilon = -d(E_k + E_acoustic)/dt (least-squares
slope over t1 +- 0.05, see hrsph_ref.spectra.effective_viscosity_at), and the spurious braid
vortex (hrsph_ref.spectra.BraidCriterion: a second vortex core of either layer's sign).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import figures, output, spectra
from ..diagnostics import kinetic_energy
from ..interpolation import node_positions
from ..params import Physics, check_ma, check_n, check_positive, check_range, check_re
from .base import Case, Snapshot

Array = np.ndarray
CORE_EVERY = 0.02  # the braid criterion is evaluated every this much simulated time
T_MU = 1.0  # the effective viscosity is compared at t = 1
_LAST_BUCKET: dict[int, int] = {}


@dataclass
class Params:
    n: int = field(default=128, metadata={"help": "particles (and mesh nodes) per side, >= 8"})
    re: float = field(default=1e4, metadata={"help": "Reynolds number U L / nu, > 0"})
    ma: float = field(default=0.1, metadata={"help": "Mach number U / c, in (0, 0.3]"})
    t_end: float | None = field(default=1.0, metadata={"help": "end time (> 0)"})
    sharpness: float = field(default=80.0, metadata={
        "help": "a in tanh(a (y - 1/4)): 80 (thesis), 100 (Brown & Minion's thin layer), (0, 1e3]"})
    delta: float = field(default=0.05, metadata={
        "help": "amplitude of the perturbation v = delta sin(2 pi (x + 1/4)), (0, 1]"})

    def __post_init__(self) -> None:
        check_n(self.n)
        check_re(self.re)
        check_ma(self.ma)
        check_positive("t_end", self.t_end)
        check_range("sharpness", self.sharpness, 0.0, 1e3)
        check_range("delta", self.delta, 0.0, 1.0)


def physics(p: Params) -> Physics:
    return Physics(dim=2, n=p.n, length=1.0, re=p.re, ma=p.ma)


def t_end(p: Params) -> float:
    return 1.0 if p.t_end is None else p.t_end


def initial_velocity(x: Array, y: Array, sharpness: float, delta: float) -> Array:
    return np.stack([np.tanh(sharpness * np.minimum(y - 0.25, 0.75 - y)),
                     delta * np.sin(2.0 * math.pi * (x + 0.25))])


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    return x, initial_velocity(x[0], x[1], p.sharpness, p.delta), np.full(
        phys.particles, phys.rho0 * phys.h**2)


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    row = {
        "E_k": kinetic_energy(s.m, s.u),  # area 1: the integral is the sum
        # acoustic potential energy int c^2 (rho - rho0)^2 / (2 rho0): exchanged with E_k by
        # the sound waves of the weakly compressible flow, not dissipated
        "E_acoustic": float(np.mean(phys.c**2 * (s.rho_mesh - phys.rho0) ** 2)
                            / (2.0 * phys.rho0)),
        "enstrophy": spectra.enstrophy_mean(s.u_mesh, phys.length),
        "cores_neg": math.nan,
        "cores_pos": math.nan,
        "second_core_fraction": math.nan,
    }
    # The criterion once per CORE_EVERY of simulated time (the first step into each interval):
    # a vortex takes far longer than a step to form, and evaluating it every step would cost a
    # third of the step itself. The last evaluated interval is kept per parameter object.
    bucket = math.floor(s.t / CORE_EVERY + 1e-9)
    if s.t == 0.0 or _LAST_BUCKET.get(id(p)) != bucket:
        _LAST_BUCKET[id(p)] = bucket
        _, neg, pos = spectra.spurious_braid_vortex(s.u_mesh, phys.length)
        row["cores_neg"], row["cores_pos"] = float(neg), float(pos)
        row["second_core_fraction"] = spectra.second_core_fraction(s.u_mesh, phys.length)
    return row


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, object]:
    t = cols["t"]
    cores = np.fmax(cols["cores_neg"], cols["cores_pos"])
    bad = np.nonzero(cores > 1)[0]
    checked = np.isfinite(cores)
    t1 = min(T_MU, float(t[-1]))
    e_tot = cols["E_k"] + cols["E_acoustic"]
    ratio = spectra.effective_viscosity_at(t, e_tot, cols["enstrophy"], phys.mu, t1)
    ratio_k = spectra.effective_viscosity_at(t, cols["E_k"], cols["enstrophy"], phys.mu, t1)
    spurious = bool(bad.size)
    return {
        "spurious_vortex": spurious,
        "spurious_vortex_t": float(t[bad[0]]) if spurious else None,
        "braid_checks": int(checked.sum()),
        "second_core_fraction_max": float(np.nanmax(cols["second_core_fraction"])),
        "mu_eff_t": t1,
        "mu_eff_ratio_t1": ratio,
        "mu_eff_ratio_t1_kinetic_only": ratio_k,
        "E_k_t1": float(np.interp(t1, t, cols["E_k"])),
        "enstrophy_t1": float(np.interp(t1, t, cols["enstrophy"])),
        "E_k_end": float(cols["E_k"][-1]),
        "enstrophy_end": float(cols["enstrophy"][-1]),
        "verdict": ("spurious braid vortex at t = "
                    f"{float(t[bad[0]]):.3g}" if spurious else "no spurious braid vortex")
                   + f"; mu_eff/mu = {ratio:.4f} at t = {t1:.3g}",
    }


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    t = cols["t"]
    output.write_csv(out / "energy.csv", {
        "t": t, "E_k": cols["E_k"], "E_acoustic": cols["E_acoustic"],
        "enstrophy": cols["enstrophy"],
        "mu_eff_ratio": spectra.effective_viscosity_ratio(t, cols["E_k"] + cols["E_acoustic"],
                                                          cols["enstrophy"],
                                                          phys.mu),
        "cores_neg": cols["cores_neg"], "cores_pos": cols["cores_pos"],
        "second_core_fraction": cols["second_core_fraction"]})
    w = spectra.vorticity(s.u_mesh, phys.length)
    np.savez_compressed(out / "vorticity.npz", t=s.t, omega=w, h=phys.h)
    cores = spectra.vortex_cores(s.u_mesh, phys.length)
    vorticity_figure(out / "vorticity.png", w, phys.h, cores,
                     f"double shear layer {p.n}^2, Re={p.re:g}, t={s.t:.3g}")
    return ["energy.csv", "vorticity.npz", "vorticity.png"]


def vorticity_figure(path: Path, w: Array, h: float, cores: list, title: str) -> None:
    """Vorticity with the detected vortex cores (x: negative, +: positive)."""
    plt = figures.plt
    fig, ax = plt.subplots(figsize=(5, 4.3))
    n = w.shape[0]
    lim = float(np.abs(w).max()) or 1.0
    im = ax.imshow(w.T, origin="lower", extent=(0, n * h, 0, n * h), cmap="RdBu_r",
                   vmin=-lim, vmax=lim)
    for x, y, om in cores:
        ax.plot(x, y, "kx" if om < 0 else "k+", ms=9, mew=2)
    fig.colorbar(im, ax=ax, label=r"$\omega$")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


CASE = Case(
    name="double-shear-layer",
    summary="thin double shear layer (Brown & Minion), periodic unit square; vorticity, "
    "effective viscosity, spurious braid vortex",
    params=Params,
    physics=physics,
    t_end=t_end,
    initial=initial,
    record=record,
    measures=measures,
    write=write,
    energy_rise_limit=0.02,
)

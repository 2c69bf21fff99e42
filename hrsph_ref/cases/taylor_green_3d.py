"""3-D Taylor-Green vortex on the periodic cube [0, 2 pi]^3.

u = U sin x cos y cos z, v = -U cos x sin y cos z, w = 0,
p = p0 + (rho0 U^2 / 16)(cos 2x + cos 2y)(cos 2z + 2); Re = U L / nu with L = 1.
Measures: volume averages of the kinetic energy E_k = <rho |u|^2 / 2> / rho0, the dissipation
-dE_k/dt and the enstrophy <|omega|^2 / 2>.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import figures, output
from ..diagnostics import dissipation_rate, enstrophy_mean, kinetic_energy
from ..interpolation import node_positions
from ..params import Physics, check_ma, check_n, check_positive, check_re
from .base import Case, Snapshot

Array = np.ndarray


@dataclass
class Params:
    n: int = field(default=32, metadata={"help": "particles (and mesh nodes) per side, >= 8"})
    re: float = field(default=1600.0, metadata={"help": "Reynolds number U L / nu, > 0"})
    ma: float = field(default=0.1, metadata={"help": "Mach number U / c, in (0, 0.3]"})
    t_end: float | None = field(default=20.0, metadata={"help": "end time (> 0)"})

    def __post_init__(self) -> None:
        check_n(self.n)
        check_re(self.re)
        check_ma(self.ma)
        check_positive("t_end", self.t_end)


def physics(p: Params) -> Physics:
    return Physics(dim=3, n=p.n, length=2.0 * math.pi, re=p.re, ma=p.ma)


def t_end(p: Params) -> float:
    return 20.0 if p.t_end is None else p.t_end


def initial_velocity(x: Array) -> Array:
    return np.stack(
        [
            np.sin(x[0]) * np.cos(x[1]) * np.cos(x[2]),
            -np.cos(x[0]) * np.sin(x[1]) * np.cos(x[2]),
            np.zeros_like(x[0]),
        ]
    )


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    dp = phys.rho0 / 16.0 * (np.cos(2 * x[0]) + np.cos(2 * x[1])) * (np.cos(2 * x[2]) + 2.0)
    rho = phys.rho0 + dp / phys.c**2  # density from the equation of state: no initial wave
    return x, initial_velocity(x), rho * phys.h**3


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    return {
        "E_k": kinetic_energy(s.m, s.u) / (phys.rho0 * phys.volume),
        "enstrophy": enstrophy_mean(s.u_mesh, phys.h),
    }


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, float]:
    eps = dissipation_rate(cols["t"], cols["E_k"])
    i = int(np.nanargmax(eps)) if np.isfinite(eps).any() else 0
    return {
        "E_k_start": float(cols["E_k"][0]),
        "E_k_end": float(cols["E_k"][-1]),
        "dissipation_peak": float(eps[i]),
        "dissipation_peak_t": float(cols["t"][i]),
        "enstrophy_max": float(np.nanmax(cols["enstrophy"])),
        # epsilon = 2 nu <|omega|^2/2> holds for incompressible periodic flow: their ratio is
        # the effective viscosity relative to nu (1 for an exact solver), at the dissipation peak.
        "effective_viscosity_ratio": float(eps[i] / (2 * phys.nu * cols["enstrophy"][i])),
    }


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    energy = {
        "t": cols["t"],
        "E_k": cols["E_k"],
        "dissipation": dissipation_rate(cols["t"], cols["E_k"]),
        "enstrophy": cols["enstrophy"],
    }
    output.write_csv(out / "energy.csv", energy)
    figures.energy_3d(out / "energy.png", energy, phys.nu,
                      f"3-D Taylor-Green, {p.n}^3, Re={p.re:g}")
    return ["energy.csv", "energy.png"]


CASE = Case(
    name="taylor-green-3d",
    summary="3-D Taylor-Green vortex, periodic [0, 2 pi]^3; kinetic energy, dissipation, "
    "enstrophy",
    params=Params,
    physics=physics,
    t_end=t_end,
    initial=initial,
    record=record,
    measures=measures,
    write=write,
    mirror_symmetric=True,
    # Kinetic energy only decays here; its exchange with acoustic waves is well below 1 %.
    energy_rise_limit=0.02,
)

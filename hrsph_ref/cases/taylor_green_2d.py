"""2-D Taylor-Green vortex on the periodic unit square.

u = -U e^{bt} cos(2 pi x) sin(2 pi y), v = U e^{bt} sin(2 pi x) cos(2 pi y), b = -8 pi^2 / Re,
p = p0 - (U^2 / 4) e^{2bt} [cos(4 pi x) + cos(4 pi y)] (the exact
incompressible pressure; the source wrote e^{bt}).
Error L_inf(t) = |u_max(t) - U e^{bt}| / (U e^{bt}).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import figures, output
from ..diagnostics import max_speed
from ..interpolation import node_positions
from ..params import Physics, check_ma, check_n, check_positive, check_re
from .base import Case, Snapshot

Array = np.ndarray


@dataclass
class Params:
    n: int = field(default=64, metadata={"help": "particles (and mesh nodes) per side, >= 8"})
    re: float = field(default=100.0, metadata={"help": "Reynolds number U L / nu, > 0"})
    ma: float = field(default=0.1, metadata={"help": "Mach number U / c, in (0, 0.3]"})
    t_end: float | None = field(
        default=None,
        metadata={"help": "end time (default 2 Re / (8 pi^2): exact velocity decayed to e^-2)"},
    )

    def __post_init__(self) -> None:
        check_n(self.n)
        check_re(self.re)
        check_ma(self.ma)
        check_positive("t_end", self.t_end)


def decay_rate(re: float) -> float:
    return -8.0 * math.pi**2 / re


def exact_velocity(x: Array, y: Array, t: float, re: float, u0: float = 1.0) -> Array:
    """Exact (incompressible) velocity, shape (2, *x.shape)."""
    a = u0 * math.exp(decay_rate(re) * t)
    k = 2.0 * math.pi
    return np.stack([-a * np.cos(k * x) * np.sin(k * y), a * np.sin(k * x) * np.cos(k * y)])


def exact_pressure(x: Array, y: Array, t: float, re: float, p0: float, u0: float = 1.0):
    a2 = (u0 * math.exp(decay_rate(re) * t)) ** 2
    return p0 - 0.25 * a2 * (np.cos(4.0 * math.pi * x) + np.cos(4.0 * math.pi * y))


def physics(p: Params) -> Physics:
    return Physics(dim=2, n=p.n, length=1.0, re=p.re, ma=p.ma)


def t_end(p: Params) -> float:
    return p.t_end if p.t_end is not None else 2.0 * p.re / (8.0 * math.pi**2)


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    u = exact_velocity(x[0], x[1], 0.0, p.re)
    # Density from the equation of state of the exact pressure, so no acoustic wave is
    # launched by a pressure-density mismatch at t = 0.
    rho = phys.rho0 + (exact_pressure(x[0], x[1], 0.0, p.re, phys.p0) - phys.p0) / phys.c**2
    return x, u, rho * phys.h**2


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    u_exact = math.exp(decay_rate(p.re) * s.t)
    u_max = max_speed(s.u)
    err = s.u - exact_velocity(s.x[0], s.x[1], s.t, p.re)
    return {
        "u_max": u_max,
        "u_exact": u_exact,
        "linf": abs(u_max - u_exact) / u_exact,
        # Field error, relative to the amplitude: smoother in resolution than u_max alone.
        "l2": float(np.sqrt(np.mean(np.einsum("ip,ip->p", err, err)) * 2.0)) / u_exact,
    }


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, float]:
    return {
        "linf_max": float(np.nanmax(cols["linf"])),
        "linf_end": float(cols["linf"][-1]),
        "l2_max": float(np.nanmax(cols["l2"])),
        "l2_end": float(cols["l2"][-1]),
        "u_max_end": float(cols["u_max"][-1]),
        "u_exact_end": float(cols["u_exact"][-1]),
    }


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    output.write_csv(out / "max_velocity.csv", cols, ["t", "u_max", "u_exact"])
    figures.max_velocity(out / "max_velocity.png", cols, f"2-D Taylor-Green, {p.n}^2, Re={p.re:g}")
    figures.vorticity_2d(out / "vorticity.png", s.u_mesh, phys.h, f"vorticity at t = {s.t:.3g}")
    return ["max_velocity.csv", "max_velocity.png", "vorticity.png"]


CASE = Case(
    name="taylor-green-2d",
    summary="2-D Taylor-Green vortex, periodic unit square; error of the decaying max velocity",
    params=Params,
    physics=physics,
    t_end=t_end,
    initial=initial,
    record=record,
    measures=measures,
    write=write,
    # Kinetic energy only decays here; its exchange with acoustic waves is well below 1 %.
    energy_rise_limit=0.02,
)

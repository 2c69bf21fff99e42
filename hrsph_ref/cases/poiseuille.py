"""Poiseuille flow through a penalised wall.

Periodic unit square (the core's square mesh; the flow is homogeneous in x, so the x length
does not matter: the literature's L x L/2 becomes L x L), a penalised wall of thickness L/5 across
the middle (y in [0.4, 0.6]), so one channel of height H = 0.8 between y = 0.6 and 1.4 that
crosses the periodic edge ("seen twice"). A body force G along x acts on the fluid (1 - chi);
G = 8 nu U / H^2 gives the centreline speed U = 1, Re = U L / nu, Ma = U / c.
Exact: u = (G / 2 nu)(y - 0.6)(1.4 - y) in the fluid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import output
from ..geometry import rectangle_triangles, write_stl
from ..interpolation import node_positions
from ..params import Physics, check_ma, check_n, check_positive, check_re
from ..penalisation import Penalty, PenaltyParams, cached_solids, fluid_force_x
from .base import Case, Snapshot

Array = np.ndarray
WALL = (0.4, 0.6)
HEIGHT = 1.0 - (WALL[1] - WALL[0])
STARTS = ("rest", "parabola")


@dataclass
class Params(PenaltyParams):
    n: int = field(default=64, metadata={"help": "particles (and mesh nodes) per side, >= 8"})
    re: float = field(default=10.0, metadata={"help": "Reynolds number U L / nu, > 0"})
    ma: float = field(default=0.1, metadata={"help": "Mach number U / c, in (0, 0.3]"})
    start: str = field(default="rest", metadata={
        "help": "initial velocity: rest, parabola (the exact profile in the fluid)"})
    t_end: float | None = field(default=None, metadata={
        "help": "end time (default 6 H^2 / (pi^2 nu): the slowest transient decayed to e^-6)"})

    def __post_init__(self) -> None:
        super().__post_init__()
        check_n(self.n)
        check_re(self.re)
        check_ma(self.ma)
        if self.start not in STARTS:
            raise ValueError(f"start = {self.start!r} is not known; allowed: {', '.join(STARTS)}")
        check_positive("t_end", self.t_end)


def body_force(nu: float) -> float:
    return 8.0 * nu / HEIGHT**2


def exact_u(y: Array, nu: float) -> Array:
    """The parabola in the fluid (periodic y), 0 in the wall."""
    yy = np.where(y < WALL[0], y + 1.0, y)  # the channel runs from 0.6 to 1.4
    return np.where(yy > WALL[1], body_force(nu) / (2 * nu) * (yy - WALL[1]) * (WALL[1] + HEIGHT
                                                                                 - yy), 0.0)


def physics(p: Params) -> Physics:
    return Physics(dim=2, n=p.n, length=1.0, re=p.re, ma=p.ma)


def t_end(p: Params) -> float:
    nu = 1.0 / p.re
    return p.t_end if p.t_end is not None else 6.0 * HEIGHT**2 / (math.pi**2 * nu)


def wall_triangles() -> Array:
    # x extends beyond the periodic box: the wall is seen whole through the images
    return rectangle_triangles((-0.5, WALL[0]), (1.5, WALL[1]))


def _solids(p: Params, phys: Physics):
    return cached_solids(("poiseuille",), p, phys, lambda: [(wall_triangles(), (0.0, 0.0), "wall")])


def penalty(p: Params, phys: Physics) -> Penalty:
    chi, u_o, _ = _solids(p, phys)
    return Penalty.from_params(p, chi, u_o, fluid_force_x(body_force(phys.nu), chi))


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    u = np.zeros_like(x)
    if p.start == "parabola":
        u[0] = exact_u(x[1], phys.nu)
    return x, u, np.full(x.shape[1], phys.rho0 * phys.h**2)


def profile(p: Params, phys: Physics, s: Snapshot) -> tuple[Array, Array, Array]:
    """(y, x-averaged u, chi) along y."""
    chi = _solids(p, phys)[0]
    y = np.arange(p.n) * phys.h
    return y, s.u_mesh[0].mean(axis=0), chi.mean(axis=0)


def errors(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    y, u, chi = profile(p, phys, s)
    fluid = _solids(p, phys)[2].mean(axis=0) > 0.0
    ex = exact_u(y, phys.nu)
    err = (u - ex)[fluid]
    return {"linf": float(np.abs(err).max()), "l2": float(np.sqrt(np.mean(err**2)))}


def effective_wall(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    """Fit u = c0 + c2 (y - 1)^2 to the fluid profile away from the walls (the inner 80 %):
    its zeros are the effective walls; the shift of the half-width, in cells (+: wider)."""
    y, u, _ = profile(p, phys, s)
    yy = np.where(y < WALL[0], y + 1.0, y)
    inner = np.abs(yy - 1.0) < 0.8 * HEIGHT / 2
    c2, c0 = np.polyfit((yy[inner] - 1.0) ** 2, u[inner], 1)
    half = math.sqrt(-c0 / c2) if c0 > 0 > c2 else math.nan
    return {"effective_half_width": half,
            "wall_shift_cells": (half - HEIGHT / 2) / phys.h}


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    e = errors(p, phys, s)
    return {"u_centre": float(s.u_mesh[0].mean(axis=0)[0]), "linf": e["linf"], "l2": e["l2"],
            **effective_wall(p, phys, s)}


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, float]:
    return {"linf_end": float(cols["linf"][-1]), "l2_end": float(cols["l2"][-1]),
            "u_centre_end": float(cols["u_centre"][-1]),
            "wall_shift_cells_end": float(cols["wall_shift_cells"][-1]),
            "body_force": body_force(phys.nu),
            # steady state: the drag balances the body force on the fluid; the split scheme's
            # drag is averaged (dt-weighted) over the last tenth of the run
            "drag_x_end": late_mean(cols, "drag_x")}


def late_mean(cols: dict[str, Array], key: str) -> float:
    t, dt = cols["t"], np.nan_to_num(cols["dt"])
    late = t >= 0.9 * t[-1]
    return float((cols[key][late] * dt[late]).sum() / dt[late].sum())


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    from .. import figures

    y, u, chi = profile(p, phys, s)
    ex = exact_u(y, phys.nu)
    output.write_csv(out / "profile.csv", {"y": y, "u": u, "u_exact": ex, "chi": chi})
    write_stl(out / "wall.stl", wall_triangles())
    fig, ax = figures.plt.subplots(figsize=(5, 4))
    ax.plot(ex, y, "k-", label="exact")
    ax.plot(u, y, "r.", label=f"hrSPH {p.n}$^2$, {p.mask}")
    ax.axhspan(*WALL, color="0.85", label="wall")
    ax.set_xlabel("u")
    ax.set_ylabel("y")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "profile.png", dpi=100)
    figures.plt.close(fig)
    return ["profile.csv", "profile.png", "wall.stl"]


CASE = Case(
    name="poiseuille",
    summary="Poiseuille flow, periodic square with a penalised wall across the middle; error "
            "against the parabola",
    params=Params,
    physics=physics,
    t_end=t_end,
    initial=initial,
    record=record,
    measures=measures,
    write=write,
    energy_rise_limit=None,  # driven by a body force: energy rises
    penalty=penalty,
)

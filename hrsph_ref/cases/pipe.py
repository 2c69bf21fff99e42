"""Hagen-Poiseuille flow in a penalised pipe: the 3-D penalised case.

Periodic unit cube, a pipe of radius R = 0.35 along z through its centre (axis x = y = 0.5):
the solid is everything outside the pipe, from the STL of a closed circular cylinder (generated
here, 64 sides, caps at z = -1 and 2, outside the box) by the 3-D signed distance and the
winding number, with the sign turned (the fluid is the STL's inside). A body force G along z
acts on the fluid (1 - chi); G = 4 nu U / R^2 gives the centreline speed U = 1. Re = U L / nu
(L = 1, the box), Ma = U / c. Exact: u_z = (G / 4 nu)(R^2 - r^2) for r < R.

Measured against it, on the z-averaged mesh velocity (the flow is homogeneous in z): the max
and RMS errors over the nodes inside the pipe, the effective wall (the zero of a fit
u = c0 + c2 r^2 over r < 0.8 R), the fitted curvature c2 over the exact -G / (4 nu) (the
fluid's own momentum balance, whatever the wall does) and the drag over the body force on
the fluid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import output
from ..geometry import cylinder_triangles, write_stl
from ..interpolation import node_positions
from ..params import Physics, check_ma, check_n, check_positive, check_re
from ..penalisation import Penalty, PenaltyParams, cached_solids
from .base import Case, Snapshot
from .poiseuille import STARTS, late_mean

Array = np.ndarray
RADIUS = 0.35
AXIS = (0.5, 0.5)
SIDES = 64  # the polygon's mean radius is R to second order; its vertices 8e-4 R out
J01 = 2.404825557695773  # first zero of J0: the slowest transient decays as exp(-nu j^2 t / R^2)


@dataclass
class Params(PenaltyParams):
    n: int = field(default=32, metadata={
        "help": "particles (and mesh nodes) per side, even (a node on the axis), >= 16"})
    re: float = field(default=10.0, metadata={"help": "Reynolds number U L / nu, > 0"})
    ma: float = field(default=0.1, metadata={"help": "Mach number U / c, in (0, 0.3]"})
    start: str = field(default="rest", metadata={
        "help": "initial velocity: rest, parabola (the exact profile in the pipe)"})
    t_end: float | None = field(default=None, metadata={
        "help": "end time (default 6 R^2 / (j01^2 nu): the slowest transient decayed to e^-6)"})

    def __post_init__(self) -> None:
        super().__post_init__()
        check_n(self.n)
        if self.n < 16 or self.n % 2:
            raise ValueError(f"n = {self.n!r} is out of range: an even integer >= 16 (the wall "
                             "outside the pipe is 0.15 of the box thick)")
        check_re(self.re)
        check_ma(self.ma)
        if self.start not in STARTS:
            raise ValueError(f"start = {self.start!r} is not known; allowed: {', '.join(STARTS)}")
        check_positive("t_end", self.t_end)


def body_force(nu: float) -> float:
    return 4.0 * nu / RADIUS**2


def exact_u(r: Array, nu: float) -> Array:
    return np.where(r < RADIUS, body_force(nu) / (4.0 * nu) * (RADIUS**2 - r**2), 0.0)


def physics(p: Params) -> Physics:
    return Physics(dim=3, n=p.n, length=1.0, re=p.re, ma=p.ma)


def t_end(p: Params) -> float:
    nu = 1.0 / p.re
    return p.t_end if p.t_end is not None else 6.0 * RADIUS**2 / (J01**2 * nu)


def pipe_triangles() -> Array:
    return cylinder_triangles(AXIS, RADIUS, SIDES, z0=-1.0, z1=2.0)


def _mask(p: Params, phys: Physics) -> tuple[Array, Array]:
    """(chi, signed distance, + in the fluid) on the nodes, once per mesh and mask."""
    chi, _, sd = cached_solids(("pipe",), p, phys,
                               lambda: [(pipe_triangles(), (0.0, 0.0, 0.0), "pipe", "outside")])
    return chi, sd


def radius_of_nodes(phys: Physics) -> Array:
    """r of the nodes of an (x, y) plane, shape (n, n)."""
    c = np.arange(phys.n) * phys.h
    return np.hypot(c[:, None] - AXIS[0], c[None, :] - AXIS[1])


def penalty(p: Params, phys: Physics) -> Penalty:
    chi = _mask(p, phys)[0]
    force = np.zeros((3, *phys.shape))
    force[2] = body_force(phys.nu) * (1.0 - chi)
    return Penalty.from_params(p, chi, np.zeros((3, *phys.shape)), force)


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    u = np.zeros_like(x)
    if p.start == "parabola":
        u[2] = exact_u(np.hypot(x[0] - AXIS[0], x[1] - AXIS[1]), phys.nu)
    return x, u, np.full(x.shape[1], phys.rho0 * phys.h**3)


def errors(phys: Physics, s: Snapshot) -> dict[str, float]:
    uz = s.u_mesh[2].mean(axis=2)  # homogeneous in z
    r = radius_of_nodes(phys)
    inside = r < RADIUS
    err = (uz - exact_u(r, phys.nu))[inside]
    inner = r < 0.8 * RADIUS
    c2, c0 = np.polyfit(r[inner] ** 2, uz[inner], 1)
    reff = math.sqrt(-c0 / c2) if c0 > 0 > c2 else math.nan
    return {"linf": float(np.abs(err).max()), "l2": float(np.sqrt(np.mean(err**2))),
            "u_centre": float(uz[phys.n // 2, phys.n // 2]), "effective_radius": reff,
            "wall_shift_cells": (reff - RADIUS) / phys.h,
            # the fluid's momentum balance: its curvature is -G / (4 nu) whatever the wall does
            "curvature_ratio": float(c2 / (-body_force(phys.nu) / (4.0 * phys.nu)))}


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    return errors(phys, s)


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, float]:
    chi = _mask(p, phys)[0]
    fluid_mass = phys.rho0 * float((1.0 - chi).sum()) * phys.h**3
    drag = late_mean(cols, "drag_z")
    return {"linf_end": float(cols["linf"][-1]), "l2_end": float(cols["l2"][-1]),
            "u_centre_end": float(cols["u_centre"][-1]),
            "wall_shift_cells_end": float(cols["wall_shift_cells"][-1]),
            "effective_radius_end": float(cols["effective_radius"][-1]),
            "curvature_ratio_end": float(cols["curvature_ratio"][-1]),
            "body_force": body_force(phys.nu), "drag_z_end": drag,
            "drag_over_body_force": drag / (body_force(phys.nu) * fluid_mass)}


def radial_profile(phys: Physics, s: Snapshot) -> tuple[Array, Array]:
    """Nodes of the z-averaged plane by radius (r, u_z), within 1.3 R, sorted."""
    r = radius_of_nodes(phys).ravel()
    uz = s.u_mesh[2].mean(axis=2).ravel()
    keep = r < 1.3 * RADIUS
    order = np.argsort(r[keep])
    return r[keep][order], uz[keep][order]


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    from .. import figures

    r, u = radial_profile(phys, s)
    output.write_csv(out / "profile.csv", {"r": r, "u": u, "u_exact": exact_u(r, phys.nu)})
    write_stl(out / "pipe.stl", pipe_triangles())
    fig, ax = figures.plt.subplots(figsize=(5, 4))
    rr = np.linspace(0.0, 1.3 * RADIUS, 200)
    ax.plot(rr, exact_u(rr, phys.nu), "k-", label="exact")
    ax.plot(r, u, "r.", ms=3, label=f"hrSPH {p.n}$^3$, {p.mask} (every node)")
    ax.axvspan(RADIUS, 1.3 * RADIUS, color="0.85", label="wall")
    ax.set_xlabel("r")
    ax.set_ylabel("$u_z$ (z-averaged)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "profile.png", dpi=100)
    figures.plt.close(fig)
    return ["profile.csv", "profile.png", "pipe.stl"]


CASE = Case(
    name="pipe",
    summary="Hagen-Poiseuille flow in a penalised pipe (3-D, STL cylinder); error against the "
            "parabola",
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

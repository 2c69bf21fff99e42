"""Flow past a cylinder in a periodic square (Morris et al. 1997).

Periodic unit square (L = 1), a penalised cylinder of radius L/5 at the centre (an extruded
256-gon STL generated here), a body force G along x on the fluid (1 - chi). G is set so that
the mean velocity over the cell is U = 1 by the drag law of a square array of cylinders
(Sangani & Acrivos 1982, K = F / (mu U) = 4 pi / (-ln(c)/2 - 0.738 + c - 0.887 c^2
+ 2.038 c^3), c the solid fraction, U the superficial velocity): Re = U L / nu.

Sangani & Acrivos drive the flow by a mean pressure gradient G, and their F is the whole
force on one cylinder, G L^2: the fluid's outer faces carry the pressure drop over the whole
cell. A body force G on the fluid alone gives the same velocity field, but the cylinder then
feels only the fluid's share, G (1 - c) L^2 (the penalty drag, which balances G times the
fluid's mass in steady state); the linear pressure's push on the cylinder's own area, G c L^2,
is missing. So the array's K is the penalty drag / (1 - c) / (mu U_mean). (Taking the penalty
drag alone as F, as the first version of this case did, puts K c / (1 - c) = 14 % low.)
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
from ..penalisation import Penalty, PenaltyParams, cached_solids, fluid_force_x
from .base import Case, Snapshot

Array = np.ndarray
RADIUS = 0.2
CENTRE = (0.5, 0.5)


def sangani_acrivos(c: float) -> float:
    """Drag per unit length over mu U for a square array of cylinders, solid fraction c
    (Sangani & Acrivos 1982, their eq. for dilute-to-moderate c; U the superficial mean)."""
    return 4.0 * math.pi / (-0.5 * math.log(c) - 0.738 + c - 0.887 * c**2 + 2.038 * c**3)


SOLID_FRACTION = math.pi * RADIUS**2
K_SA = sangani_acrivos(SOLID_FRACTION)


@dataclass
class Params(PenaltyParams):
    n: int = field(default=100, metadata={"help": "particles (and mesh nodes) per side, >= 8"})
    re: float = field(default=1.0, metadata={"help": "Reynolds number U L / nu, > 0"})
    ma: float = field(default=0.1, metadata={"help": "Mach number U / c, in (0, 0.3]"})
    t_end: float | None = field(default=None, metadata={
        "help": "end time (default 12 / (nu (2 pi)^2): the slowest cell mode decayed to e^-12)"})

    def __post_init__(self) -> None:
        super().__post_init__()
        check_n(self.n)
        check_re(self.re)
        check_ma(self.ma)
        check_positive("t_end", self.t_end)


def physics(p: Params) -> Physics:
    return Physics(dim=2, n=p.n, length=1.0, re=p.re, ma=p.ma)


def t_end(p: Params) -> float:
    nu = 1.0 / p.re
    # the cell's slowest viscous mode decays at nu (2 pi / L)^2; with the cylinder faster
    return p.t_end if p.t_end is not None else 12.0 / (nu * (2 * math.pi) ** 2)


def body_force(nu: float) -> float:
    """G with G L^2 = K_SA mu U at U = 1 (rho = 1, L = 1)."""
    return K_SA * nu


def effective_radius(K: float) -> float:
    """The radius whose Sangani-Acrivos drag is K (the hydrodynamic size of the penalised
    cylinder); nan outside the series' monotone range, radius 0.05 to 0.35 L."""
    from scipy.optimize import brentq

    f = lambda a: sangani_acrivos(math.pi * a * a) - K  # noqa: E731
    lo, hi = 0.05, 0.35
    if not math.isfinite(K) or f(lo) * f(hi) > 0:
        return float("nan")
    return float(brentq(f, lo, hi, xtol=1e-10))


def triangles() -> Array:
    return cylinder_triangles(CENTRE, RADIUS, 256)


def _solids(p: Params, phys: Physics):
    return cached_solids(("cylinder",), p, phys, lambda: [(triangles(), (0.0, 0.0), "cylinder")])


def penalty(p: Params, phys: Physics) -> Penalty:
    chi, u_o, _ = _solids(p, phys)
    return Penalty.from_params(p, chi, u_o, fluid_force_x(body_force(phys.nu), chi))


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    return x, np.zeros_like(x), np.full(x.shape[1], phys.rho0 * phys.h**2)


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    return {"u_mean": float(s.u_mesh[0].mean()),
            "u_max_centre": float(s.u_mesh[0][p.n // 2].max())}


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, float]:
    t, dt = cols["t"], np.nan_to_num(cols["dt"])
    late = t >= 0.9 * t[-1]  # the split drag is averaged over the last tenth of the run
    drag = float((cols["drag_x"][late] * dt[late]).sum() / dt[late].sum())
    fluid_mass = (1.0 - SOLID_FRACTION) * phys.rho0
    u_mean = float(cols["u_mean"][-1])
    K = drag / (1.0 - SOLID_FRACTION) / (phys.mu * u_mean)  # the array's, see the docstring
    a_eff = effective_radius(K)
    return {
        "body_force": body_force(phys.nu),
        "drag_x": drag,
        # steady state: drag = G x fluid mass (a conservation check of the run)
        "drag_over_body_force": drag / (body_force(phys.nu) * fluid_mass),
        "u_mean_end": u_mean,
        "drag_coefficient": K,
        "drag_coefficient_sangani_acrivos": K_SA,
        "effective_radius": a_eff,
        "effective_radius_shift_cells": (a_eff - RADIUS) / phys.h,
    }


def profiles(p: Params, phys: Physics, s: Snapshot) -> dict[str, Array]:
    y = np.arange(p.n) * phys.h
    return {"y": y, "u_x_half": s.u_mesh[0][p.n // 2], "v_x_half": s.u_mesh[1][p.n // 2],
            "u_x_L": s.u_mesh[0][0], "v_x_L": s.u_mesh[1][0]}


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    from .. import figures

    prof = profiles(p, phys, s)
    output.write_csv(out / "profiles.csv", prof)
    write_stl(out / "cylinder.stl", triangles())
    fig, ax = figures.plt.subplots(figsize=(5, 4))
    ax.plot(prof["u_x_half"], prof["y"], "r-", label="x = L/2")
    ax.plot(prof["u_x_L"], prof["y"], "b-", label="x = L (= 0)")
    ax.set_xlabel("u")
    ax.set_ylabel("y")
    ax.legend()
    ax.set_title(f"cylinder Re = {p.re:g}, {p.n}$^2$")
    fig.tight_layout()
    fig.savefig(out / "profiles.png", dpi=100)
    figures.plt.close(fig)
    figures.vorticity_2d(out / "vorticity.png", s.u_mesh, phys.h, f"vorticity at t = {s.t:.3g}")
    return ["profiles.csv", "profiles.png", "vorticity.png", "cylinder.stl"]


CASE = Case(
    name="cylinder",
    summary="flow past a penalised cylinder in a periodic square (Re = 1); drag from the "
            "penalty term",
    params=Params,
    physics=physics,
    t_end=t_end,
    initial=initial,
    record=record,
    measures=measures,
    write=write,
    energy_rise_limit=None,
    penalty=penalty,
)

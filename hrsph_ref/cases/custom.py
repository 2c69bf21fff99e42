"""A user's body from an STL file, in a periodic square (2-D: the STL's section with z = 0).

The STL is in the domain's coordinates, [0, length]^2 at z = 0 (an extruded body crossing
z = 0). The fluid starts at ``velocity`` everywhere outside the body; the body is at rest
(``body_velocity``), optionally a body force ``force`` acts on the fluid. Without a force the
periodic flow slows down as the body's drag removes momentum (reported every step);
Re = |velocity| L / nu with L = length (or 1 if the velocity is 0), Ma = |velocity| / c.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import output
from ..geometry import read_stl
from ..interpolation import node_positions
from ..params import Physics, check_ma, check_n, check_positive, check_re
from ..penalisation import Penalty, PenaltyParams, cached_solids
from .base import Case, Snapshot

Array = np.ndarray


def parse_vector(name: str, text: str) -> tuple[float, float]:
    try:
        vals = tuple(float(v) for v in str(text).split(","))
    except ValueError:
        vals = ()
    if len(vals) != 2 or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{name} = {text!r} is not a 2-D vector: give two numbers 'X,Y'")
    return vals  # type: ignore[return-value]


@dataclass
class Params(PenaltyParams):
    stl: str = field(default="", metadata={"help": "STL file of the body (required)"})
    velocity: str = field(default="1,0", metadata={"help": "initial fluid velocity 'ux,uy'"})
    body_velocity: str = field(default="0,0", metadata={"help": "the body's velocity U_o"})
    force: str = field(default="0,0", metadata={"help": "body force on the fluid 'fx,fy'"})
    length: float = field(default=1.0, metadata={"help": "side of the periodic square, > 0"})
    n: int = field(default=100, metadata={"help": "particles (and mesh nodes) per side, >= 8"})
    re: float = field(default=100.0, metadata={"help": "Reynolds number |velocity| L / nu"})
    ma: float = field(default=0.1, metadata={"help": "Mach number |velocity| / c, in (0, 0.3]"})
    t_end: float = field(default=1.0, metadata={"help": "end time, > 0"})

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.stl:
            raise ValueError("stl = '' : --stl FILE is required for the custom case")
        for name in ("velocity", "body_velocity", "force"):
            parse_vector(name, getattr(self, name))
        check_positive("length", self.length, allow_none=False)
        check_n(self.n)
        check_re(self.re)
        check_ma(self.ma)
        check_positive("t_end", self.t_end, allow_none=False)


def _speed(p: Params) -> float:
    return math.hypot(*parse_vector("velocity", p.velocity)) or 1.0


def physics(p: Params) -> Physics:
    return Physics(dim=2, n=p.n, length=p.length, re=p.re, ma=p.ma, u_ref=_speed(p),
                   l_ref=p.length)


def t_end(p: Params) -> float:
    return p.t_end


def _solids(p: Params, phys: Physics):
    return cached_solids(("custom", p.stl, p.body_velocity), p, phys, lambda: [
        (read_stl(p.stl), parse_vector("body_velocity", p.body_velocity), Path(p.stl).name)])


def penalty(p: Params, phys: Physics) -> Penalty:
    chi, u_o, _ = _solids(p, phys)
    f = parse_vector("force", p.force)
    force = None
    if any(f):
        force = np.stack([fi * (1.0 - chi) for fi in f])
    return Penalty.from_params(p, chi, u_o, force)


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    chi, u_o, _ = _solids(p, phys)
    v = np.array(parse_vector("velocity", p.velocity))
    u = (v[:, None, None] * (1.0 - chi)[None] + u_o * chi[None]).reshape(2, -1)
    return x, u, np.full(x.shape[1], phys.rho0 * phys.h**2)


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    return {"u_mean": float(s.u_mesh[0].mean()), "v_mean": float(s.u_mesh[1].mean())}


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, float]:
    return {"drag_x_end": float(cols["drag_x"][-1]), "drag_y_end": float(cols["drag_y"][-1]),
            "u_mean_end": float(cols["u_mean"][-1])}


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    from .. import figures

    output.write_csv(out / "drag.csv", cols, ["t", "drag_x", "drag_y", "u_mean", "v_mean"])
    figures.vorticity_2d(out / "vorticity.png", s.u_mesh, phys.h, f"vorticity at t = {s.t:.3g}")
    return ["drag.csv", "vorticity.png"]


CASE = Case(
    name="custom",
    summary="a body from an STL file (section z = 0) in a periodic square; drag history",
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

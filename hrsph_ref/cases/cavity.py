"""Lid-driven cavity with penalised walls.

The unit cavity [0, 1]^2 (lid at y = 1 moving in +x at U = 1) sits in a periodic square of
side 1 + 2 w, w = ``wall_cells`` h, h = 1 / n: three walls at rest and a lid, each a closed
extruded STL (box walls generated here, written to the run directory). The solids meet across
the periodic edges: the side walls form one block through x = 0, the lid and the bottom wall
meet at y = 0 (half-way through the solid strip). Re = U / nu, Ma = U / c.

Output coordinates are the cavity's (origin at its lower-left corner). ``centreline_u.csv``
(y, u along x = 0.5) and ``centreline_v.csv`` (x, v along y = 0.5), and the RMS and max
differences from Ghia, Ghia & Shin (1982) at their points (linear interpolation of ours).
Steady state: the relative change of the cavity's kinetic energy over the last unit of time,
``ke_change_last_unit``, is reported (and ``steady`` when it is below ``steady_tol``), with
``ke_range_last_span``, (max - min) / mean of that energy over the last 10 units (or the whole
run if shorter), which shows an oscillation that one unit's change can miss.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .. import output
from ..geometry import rectangle_triangles, write_stl
from ..interpolation import node_positions
from ..params import Physics, check_ma, check_positive, check_re
from ..penalisation import Penalty, PenaltyParams, cached_solids
from .base import Case, Snapshot

Array = np.ndarray
GHIA_RE = (100, 400, 1000, 3200, 5000, 7500, 10000)
KE_SPAN = 10.0  # time over which ke_range_last_span (max - min) / mean is taken


@dataclass
class Params(PenaltyParams):
    n: int = field(default=100, metadata={
        "help": "mesh cells across the cavity (h = 1/n), even, >= 8"})
    re: float = field(default=100.0, metadata={"help": "Reynolds number U L / nu, > 0"})
    ma: float = field(default=0.1, metadata={"help": "Mach number U / c, in (0, 0.3]"})
    wall_cells: int = field(default=6, metadata={"help": "wall thickness in cells, in [3, 50]"})
    t_end: float | None = field(default=None, metadata={
        "help": "end time (default max(30, Re / 20))"})
    steady_tol: float = field(default=1e-3, metadata={
        "help": "steady when the kinetic energy changed by less than this over the last unit "
                "of time, > 0"})

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 8 or self.n % 2:
            raise ValueError(f"n = {self.n!r} is out of range: an even integer >= 8 (a node on "
                             "each centreline)")
        check_re(self.re)
        check_ma(self.ma)
        if isinstance(self.wall_cells, bool) or not isinstance(self.wall_cells, int) or not (
                3 <= self.wall_cells <= 50):
            raise ValueError(f"wall_cells = {self.wall_cells!r} is out of range: an integer in "
                             "[3, 50]")
        check_positive("t_end", self.t_end)
        check_positive("steady_tol", self.steady_tol, allow_none=False)


def _w(p: Params) -> float:
    return p.wall_cells / p.n


def physics(p: Params) -> Physics:
    n = p.n + 2 * p.wall_cells
    return Physics(dim=2, n=n, length=n / p.n, re=p.re, ma=p.ma)


def t_end(p: Params) -> float:
    return p.t_end if p.t_end is not None else max(30.0, p.re / 20.0)


def solids(p: Params) -> list[tuple[Array, tuple[float, float], str]]:
    """(triangles, U_o, name) of the side walls, the bottom wall and the lid, in the periodic
    box's coordinates (the cavity is [w, 1 + w]^2)."""
    w = _w(p)
    big = 2.0  # beyond the box in x: each block is seen whole through the periodic images
    length = 1.0 + 2.0 * w
    return [
        (rectangle_triangles((1.0 + w, w), (1.0 + 3.0 * w, 1.0 + w)), (0.0, 0.0), "side walls"),
        (rectangle_triangles((-big, length), (big + length, length + w)), (0.0, 0.0), "bottom"),
        (rectangle_triangles((-big, 1.0 + w), (big + length, length)), (1.0, 0.0), "lid"),
    ]


def _mesh_solids(p: Params, phys: Physics):
    return cached_solids(("cavity", p.wall_cells), p, phys, lambda: solids(p))


def penalty(p: Params, phys: Physics) -> Penalty:
    chi, u_o, _ = _mesh_solids(p, phys)
    return Penalty.from_params(p, chi, u_o)


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    chi, u_o, _ = _mesh_solids(p, phys)
    # Impulsive start: the lid moves, the fluid is at rest.
    u = (u_o * chi[None]).reshape(2, -1)
    return x, u, np.full(x.shape[1], phys.rho0 * phys.h**2)


def load_ghia(which: str) -> tuple[list[str], np.ndarray]:
    """Ghia's table ('u': y and u(Re) along x = 0.5; 'v': x and v(Re) along y = 0.5)."""
    name = {"u": "ghia1982_u_vertical_centreline.csv",
            "v": "ghia1982_v_horizontal_centreline.csv"}[which]
    text = resources.files("hrsph_ref.data").joinpath(name).read_text()
    rows = [r for r in csv.reader(text.splitlines()) if r and not r[0].startswith("#")]
    return rows[0], np.array(rows[1:], dtype=float)


def ghia_column(which: str, re: float) -> tuple[np.ndarray, np.ndarray] | None:
    header, data = load_ghia(which)
    col = f"Re{re:g}"
    if col not in header:
        return None
    order = np.argsort(data[:, 0])
    return data[order, 0], data[order, header.index(col)]


def centrelines(p: Params, s: Snapshot) -> tuple[Array, Array, Array, Array]:
    """(y, u(0.5, y), x, v(x, 0.5)) on the nodes from wall to wall, cavity coordinates."""
    k, c = p.wall_cells, p.wall_cells + p.n // 2
    coords = np.arange(p.n + 1) / p.n
    u = s.u_mesh[0, c, k:k + p.n + 1]
    v = s.u_mesh[1, k:k + p.n + 1, c]
    return coords, u, coords, v


def differences(p: Params, s: Snapshot) -> dict[str, float]:
    y, u, x, v = centrelines(p, s)
    out: dict[str, float] = {}
    for which, (pos, val) in (("u", (y, u)), ("v", (x, v))):
        g = ghia_column(which, p.re)
        if g is None:
            continue
        d = np.interp(g[0], pos, val) - g[1]
        out[f"{which}_rms_diff"] = float(np.sqrt(np.mean(d**2)))
        out[f"{which}_max_diff"] = float(np.abs(d).max())
    return out


def _cavity_energy(p: Params, s: Snapshot) -> float:
    k = p.wall_cells
    um = s.u_mesh[:, k:k + p.n + 1, k:k + p.n + 1]
    return float(0.5 * (um**2).sum(axis=0).mean())


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    # cheap (17 points): recorded every step, so the summary has the final values
    return {"ke_cavity": _cavity_energy(p, s), **differences(p, s)}


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, object]:
    t, e = cols["t"], cols["ke_cavity"]
    e_before = float(np.interp(t[-1] - 1.0, t, e)) if t[-1] >= 1.0 else math.nan
    change = abs(e[-1] - e_before) / e[-1] if e[-1] > 0 else math.nan
    diffs = {k: float(cols[k][-1]) for k in ("u_rms_diff", "u_max_diff", "v_rms_diff",
                                              "v_max_diff") if k in cols}
    # the change over one unit misses a slow oscillation: also the range over the last span
    span = min(KE_SPAN, float(t[-1] - t[0]))
    last = e[t >= t[-1] - span]
    ke_range = float((last.max() - last.min()) / last.mean()) if last.mean() > 0 else math.nan
    return {"ke_cavity_end": float(e[-1]), "ke_change_last_unit": float(change),
            "ke_range_last_span": ke_range, "ke_span": span,
            "steady": bool(change < p.steady_tol), "steady_tol": p.steady_tol, **diffs}


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    from .. import figures

    y, u, x, v = centrelines(p, s)
    output.write_csv(out / "centreline_u.csv", {"y": y, "u": u})
    output.write_csv(out / "centreline_v.csv", {"x": x, "v": v})
    files = ["centreline_u.csv", "centreline_v.csv"]
    for tri, _, name in solids(p):
        fn = f"{name.replace(' ', '_')}.stl"
        write_stl(out / fn, tri)
        files.append(fn)
    fig, (a, b) = figures.plt.subplots(1, 2, figsize=(10, 4.2))
    a.plot(u, y, "r-", label=f"hrSPH {p.n}$^2$")
    b.plot(x, v, "r-", label=f"hrSPH {p.n}$^2$")
    for ax, which in ((a, "u"), (b, "v")):
        g = ghia_column(which, p.re)
        if g is not None:
            if which == "u":
                ax.plot(g[1], g[0], "ko", mfc="none", label="Ghia et al. 1982")
            else:
                ax.plot(g[0], g[1], "ko", mfc="none", label="Ghia et al. 1982")
        ax.legend()
    a.set_xlabel("u(0.5, y)")
    a.set_ylabel("y")
    b.set_xlabel("x")
    b.set_ylabel("v(x, 0.5)")
    fig.suptitle(f"lid-driven cavity, Re = {p.re:g}, t = {s.t:.3g}")
    fig.tight_layout()
    fig.savefig(out / "centrelines.png", dpi=100)
    figures.plt.close(fig)
    k = p.wall_cells
    um = s.u_mesh[:, k:k + p.n + 1, k:k + p.n + 1]
    fig, ax = figures.plt.subplots(figsize=(5.5, 5))
    speed = np.hypot(um[0], um[1])
    cs = np.arange(p.n + 1) / p.n
    im = ax.imshow(speed.T, origin="lower", extent=(0, 1, 0, 1), cmap="viridis")
    ax.streamplot(cs, cs, um[0].T, um[1].T, color="w", density=1.6, linewidth=0.6)
    fig.colorbar(im, ax=ax, label="|u|")
    ax.set_title(f"cavity Re = {p.re:g}, {p.n}$^2$: speed and streamlines")
    fig.tight_layout()
    fig.savefig(out / "velocity.png", dpi=100)
    figures.plt.close(fig)
    return files + ["centrelines.png", "velocity.png"]


CASE = Case(
    name="cavity",
    summary="lid-driven cavity, penalised walls and lid; centrelines against Ghia et al. 1982",
    params=Params,
    physics=physics,
    t_end=t_end,
    initial=initial,
    record=record,
    measures=measures,
    write=write,
    energy_rise_limit=None,  # the lid feeds energy in
    penalty=penalty,
)

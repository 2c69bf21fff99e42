"""Wall shear stress and y+ of the first cells on every wall patch.

From OpenFOAM's ``wallShearStress`` and ``yPlus`` function objects (kinematic tau_w, in
V_b^2, and y+ = y u_tau / nu of each wall face's cell), averaged by ``fieldAverage`` from
T_1 (wallShearStressMean, yPlusMean); the instantaneous fields of the latest time when the
means are missing. Statistics are over the faces of each patch, weighted by face area:
mean and max of y+, the area fraction with y+ above 1, 5 and 30 (the viscous sublayer, the
buffer layer and the log layer begin there: Pope 2000, Turbulent Flows, sec. 7.1.4), and
mean and max of |tau_w| / V_b^2 with the mean skin-friction coefficient c_f = 2 |tau_w| / V_b^2.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from outdirs.interrupts import deferred

YPLUS_THRESHOLDS = (1.0, 5.0, 30.0)
WALL_PATCHES = ("piston", "portWalls", "liner", "head", "exhaustPipe")


@dataclass(frozen=True)
class PatchStats:
    patch: str
    faces: int
    area: float
    yplus_mean: float | None
    yplus_max: float | None
    yplus_fraction_above: dict[str, float] | None  # threshold -> area fraction
    tau_mean: float | None  # area mean of |tau_w| / V_b^2
    tau_max: float | None
    cf_mean: float | None

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class WallStats:
    patches: tuple[PatchStats, ...]
    all_walls: PatchStats
    source: str  # "time means from T_1" or "instantaneous"
    time: float
    missing: dict[str, str] = field(default_factory=dict)  # field -> reason
    # per-face y+ and face areas of each patch, for a figure (not in as_dict)
    faces: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict, repr=False)

    def as_dict(self) -> dict:
        return {"patches": {p.patch: p.as_dict() for p in self.patches},
                "all_walls": self.all_walls.as_dict(), "source": self.source, "time": self.time,
                "missing": self.missing}


def patch_stats(name: str, area: ArrayLike, yplus: ArrayLike | None,
                tau: ArrayLike | None, V_b: float = 1.0,
                thresholds: tuple[float, ...] = YPLUS_THRESHOLDS) -> PatchStats:
    """Area-weighted statistics of one patch's faces; tau (N, 3) the wall shear stress
    vectors, yplus (N,); either may be None (not written)."""
    a = np.asarray(area, dtype=float)
    A = float(a.sum())
    ym = yx = frac = tm = tx = cf = None
    if yplus is not None:
        yp = np.asarray(yplus, dtype=float)
        ym, yx = float(np.sum(a * yp) / A), float(yp.max())
        frac = {f"{t:g}": float(np.sum(a[yp > t]) / A) for t in thresholds}
    if tau is not None:
        mag = np.linalg.norm(np.asarray(tau, dtype=float).reshape(a.size, -1), axis=1) / V_b**2
        tm, tx = float(np.sum(a * mag) / A), float(mag.max())
        cf = 2.0 * tm
    return PatchStats(name, int(a.size), A, ym, yx, frac, tm, tx, cf)


def read_wall_stats(case, V_b: float = 1.0, prefer_mean: bool = True) -> WallStats:
    """The statistics of the latest written time (reconstructed or decomposed case): of the
    time means where it holds them (unless not ``prefer_mean``), else of the instantaneous
    yPlus and wallShearStress; MissingData naming the fields when it holds neither."""
    from .readers import MissingData, foam_reader

    reader = foam_reader(case)
    t = max(reader.time_values)
    reader.set_active_time_value(t)
    names = set(reader.cell_array_names)
    choices = ((("yPlusMean", "wallShearStressMean"), "time means from T_1"),
               (("yPlus", "wallShearStress"), "instantaneous"))
    found = next(((m, s) for m, s in choices[0 if prefer_mean else 1:]
                  if names & set(m)), None)
    if found is None:
        raise MissingData(f"no yPlus or wallShearStress field in the latest time ({t:g}): "
                          "the case was written without wall_stats (`foamcases new "
                          "--wall-stats`)")
    means, source = found
    reader.disable_all_cell_arrays()
    for n in means:
        if n in names:
            reader.enable_cell_array(n)
    for p in reader.patch_array_names:
        if p.startswith("patch/") and p[6:] in WALL_PATCHES:
            reader.enable_patch_array(p)
        elif p != "internalMesh":
            reader.disable_patch_array(p)
    reader.disable_patch_array("internalMesh")
    with deferred():
        data = reader.read()["boundary"]
    missing = {n: "not written" for n in means if n not in names}
    out, cat = [], {"a": [], "y": [], "t": []}
    faces: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name in WALL_PATCHES:
        if name not in data.keys():
            continue
        blk = data[name]
        a = np.asarray(blk.compute_cell_sizes(length=False, volume=False).cell_data["Area"])
        y = np.asarray(blk.cell_data[means[0]]) if means[0] in blk.cell_data else None
        tau = np.asarray(blk.cell_data[means[1]]) if means[1] in blk.cell_data else None
        out.append(patch_stats(name, a, y, tau, V_b))
        if y is not None:
            faces[name] = (a, y)
        cat["a"].append(a)
        cat["y"].append(y)
        cat["t"].append(tau)
    a_all = np.concatenate(cat["a"])
    y_all = None if any(v is None for v in cat["y"]) else np.concatenate(cat["y"])
    t_all = None if any(v is None for v in cat["t"]) else np.concatenate(cat["t"])
    return WallStats(tuple(out), patch_stats("all walls", a_all, y_all, t_all, V_b), source,
                     float(t), missing, faces)

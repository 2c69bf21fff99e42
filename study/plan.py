"""The runs of the in-cylinder LES study, in the order they run.

The study runs on one mesh preset (``--mesh``). Its spin-up starts on the tiny mesh, which is
cheap (T = 0 to T_MAP from the uniform start, LDOEM); a study on a finer preset maps those
fields onto its own mesh and develops them there until T_MAP_FINE. Every other run maps the
latest fields of its spin-up onto its own mesh and model (`foamcases new --map-from`), lets
the flow adapt until T_1, then averages until T_2. The study mesh and the ladder are chosen
from the measured costs (see study/README.md, "Choice of mesh").
"""

from __future__ import annotations

from dataclasses import dataclass

from foamcases.spec import MODELS, PRESET_SCALE

# Time line in T = t V_b / L_c (flow-through times of the cylinder).
T_MAP = 15.0  # the tiny spin-ups end here
NP = 2

# The tiny study: every run starts from the tiny spin-ups at T_MAP and adapts for 5 T.
TINY = {"T_1": 20.0, "T_2": 25.0, "T_1_ladder": 17.5, "T_2_ladder": 21.0}
# A study on a finer mesh: the spin-ups develop on it from T_MAP to T_MAP_FINE (their
# averages over the ladder window are a result too); the runs from them adapt for 1 T (the
# subgrid k of a switched model settles within 1 T: the tiny DOEM run's mean k reached its
# plateau 0.75-0.8 at T = 16) and average for 3 T, sampling the planes every 0.25 T (12
# samples for the error of S; the monitor's integral time is 0.02-0.04 T). The finest ladder
# run costs 3.6 times the coarse mesh per T: it averages for 1.5 T.
FINE = {"T_map": 21.0, "T_1_spinup": 17.5, "T_1": 22.0, "T_2": 25.0, "T_2_finest": 23.5,
        "write_T": 0.25}

# Scale = cells per R (foamcases.spec.Resolution.from_scale). The study mesh per preset, and
# the mesh ladder around it (two coarser, the study mesh, one finer).
LADDERS = {
    "tiny": (4.0, 5.5, PRESET_SCALE["tiny"], PRESET_SCALE["coarse"]),
    "coarse": (7.0, 10.0, PRESET_SCALE["coarse"], 20.0),
}
# Courant numbers tried on the hard case (50 % open), one flow-through time each.
STABILITY_CO = (1.0, 1.5, 2.0, 3.0, 4.0, 5.0)  # 5 is the largest max_co CaseSpec takes
T_STAB = 1.0


@dataclass(frozen=True)
class Run:
    name: str
    opening: float
    model: str
    scale: float
    T_1: float
    T_2: float
    map_from: str | None = None  # name of the run whose fields this run starts from
    max_co: float = 0.8
    kind: str = "main"  # main | spinup | ladder | stability | extra
    mesh: str = "tiny"  # the preset the run belongs to (its scale may differ)
    in_ladder: bool = False  # a main run that is also the study mesh's point of the ladder
    write_T: float = 1.0  # interval of written fields and plane samples (the S error uses them)
    preset: str | None = None  # the case's mesh preset when it is not `mesh` (resolved ladder)
    intensity: float = 0.0  # inlet turbulence intensity

    @property
    def key(self) -> str:
        """mesh/name: where the run's case and results live."""
        return f"{self.mesh}/{self.name}"

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"run {self.name}: model must be one of {MODELS}, got {self.model}")
        if not 0 < self.opening <= 1:
            raise ValueError(f"run {self.name}: opening must be in (0, 1], got {self.opening}")


def scale_name(scale: float) -> str:
    return f"n{scale:g}".replace(".", "p")


def plan(mesh: str = "tiny") -> list[Run]:
    if mesh in RESOLVED_LADDERS:
        return _resolved(mesh)
    if mesh not in LADDERS:
        known = ", ".join((*LADDERS, *RESOLVED_LADDERS))
        raise ValueError(f"study mesh must be one of {known}, got {mesh!r}")
    return _tiny() if mesh == "tiny" else _fine(mesh)


# The resolved family (foamcases/resolved.py, docs/mesh.md): the study runs on its finest
# level, and the ladder is its three levels. Every run starts from the coarse spin-ups at
# T = 21, develops at least 2 T on its own mesh and averages over T = 25..30, the planes
# sampled every 0.25 T (20 samples for the error of S).
RESOLVED_LADDERS = {"res3": ("res1", "res2", "res3")}
RESOLVED = {"T_map": 21.0, "T_spinup": 23.0, "T_1": 25.0, "T_2": 30.0, "write_T": 0.25,
            "intensity": 0.05}


def core_scale(preset: str) -> float:
    """Cells per R across the vortex core (the core square's cells, split in two)."""
    from foamcases.resolved import LEVELS
    from foamcases.spec import CaseSpec

    side = 2.0 * CaseSpec().core_fraction * CaseSpec().R_e / 2.0**0.5
    return round(2 * LEVELS[preset][0] / side, 1)


def _resolved(mesh: str) -> list[Run]:
    t, w = RESOLVED, RESOLVED["write_T"]
    n = core_scale(mesh)
    runs = _fine("coarse")[:4]  # the tiny and coarse spin-ups (sources)
    # coarsest first: the cheap ladder runs give the first numbers within hours
    runs += [Run(f"ladder_{p}", 1.0, "LDOEM", core_scale(p), t["T_1"], t["T_2"],
                 "coarse/spinup_100", kind="ladder", mesh=mesh, write_T=w, preset=p)
             for p in RESOLVED_LADDERS[mesh] if p != mesh]
    runs += [Run(f"spinup_{o}", op, "LDOEM", n, t["T_spinup"] - 1.0, t["T_spinup"],
                 f"coarse/spinup_{o}", kind="spinup", mesh=mesh) for o, op in (("100", 1.0),)]
    main = [Run(f"open100_{m}", 1.0, m, n, t["T_1"], t["T_2"], f"{mesh}/spinup_100", mesh=mesh,
                in_ladder=m == "LDOEM", write_T=w) for m in ("LDOEM", "OEM", "MSM", "DOEM")]
    runs += main
    runs.append(Run("inlet5_LDOEM", 1.0, "LDOEM", n, t["T_1"], t["T_2"], f"{mesh}/spinup_100",
                    mesh=mesh, write_T=w, intensity=t["intensity"]))
    runs.append(Run("spinup_050", 0.5, "LDOEM", n, t["T_spinup"] - 1.0, t["T_spinup"],
                    "coarse/spinup_050", kind="spinup", mesh=mesh))
    runs.append(Run("open050_LDOEM", 0.5, "LDOEM", n, t["T_1"], t["T_2"], f"{mesh}/spinup_050",
                    mesh=mesh, write_T=w))
    return runs


def _spinups() -> list[Run]:
    return [Run(f"spinup_{o}", op, "LDOEM", PRESET_SCALE["tiny"], T_MAP - 1.0, T_MAP,
                kind="spinup") for o, op in (("100", 1.0), ("050", 0.5))]


def _stability(mesh: str, n: float, T0: float) -> list[Run]:
    return [Run(f"stab050_co{co:g}".replace(".", "p"), 0.5, "LDOEM", n, T0 + 0.5 * T_STAB,
                T0 + T_STAB, f"{mesh}/spinup_050", max_co=co, kind="stability", mesh=mesh)
            for co in STABILITY_CO]


def _tiny() -> list[Run]:
    n, t = PRESET_SCALE["tiny"], TINY
    runs = _spinups()
    runs += [Run(f"open100_{m}", 1.0, m, n, t["T_1"], t["T_2"], "tiny/spinup_100")
             for m in MODELS]
    runs.append(Run("open050_LDOEM", 0.5, "LDOEM", n, t["T_1"], t["T_2"], "tiny/spinup_050"))
    runs += _stability("tiny", n, T_MAP)
    runs += [Run(f"ladder_{scale_name(s)}", 1.0, "LDOEM", s, t["T_1_ladder"], t["T_2_ladder"],
                 "tiny/spinup_100", kind="ladder") for s in LADDERS["tiny"]]
    runs += [Run(f"open050_{m}", 0.5, m, n, t["T_1"], t["T_2"], "tiny/spinup_050",
                 kind="extra") for m in MODELS if m != "LDOEM"]
    return runs


def _fine(mesh: str) -> list[Run]:
    n, t = PRESET_SCALE[mesh], FINE
    runs = _spinups()
    runs += [Run(f"spinup_{o}", op, "LDOEM", n, t["T_1_spinup"], t["T_map"], f"tiny/spinup_{o}",
                 kind="spinup", mesh=mesh) for o, op in (("100", 1.0), ("050", 0.5))]
    w = t["write_T"]
    main = [Run(f"open100_{m}", 1.0, m, n, t["T_1"], t["T_2"], f"{mesh}/spinup_100", mesh=mesh,
                in_ladder=m == "LDOEM", write_T=w) for m in MODELS]
    runs += [r for r in main if r.model == "LDOEM"]
    runs.append(Run("open050_LDOEM", 0.5, "LDOEM", n, t["T_1"], t["T_2"], f"{mesh}/spinup_050",
                    mesh=mesh, write_T=w))
    runs += [r for r in main if r.model != "LDOEM"]
    ladder = [Run(f"ladder_{scale_name(s)}", 1.0, "LDOEM", s, t["T_1"],
                  t["T_2"] if s < n else t["T_2_finest"], f"{mesh}/spinup_100", kind="ladder",
                  mesh=mesh, write_T=w) for s in LADDERS[mesh] if s != n]
    # the cheap runs first: the coarser ladder meshes and the stability sweep (minutes), then
    # the finest mesh (about an hour)
    runs += [r for r in ladder if r.scale < n]
    runs += _stability(mesh, n, t["T_map"])
    runs += [r for r in ladder if r.scale > n]
    runs += [Run(f"open050_{m}", 0.5, m, n, t["T_1"], t["T_2"], f"{mesh}/spinup_050",
                 kind="extra", mesh=mesh, write_T=w) for m in MODELS if m != "LDOEM"]
    return runs

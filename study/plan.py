"""The runs of the in-cylinder LES study, in the order they run.

One spin-up per port opening (LDOEM from the uniform start) is shared: every other run maps
its fields at T_MAP onto its own mesh and model (`foamcases new --map-from`), lets the flow
adapt until T_1, then averages until T_2. The study mesh and the ladder are chosen from the
measured costs (see study/README.md, "Choice of mesh").
"""

from __future__ import annotations

from dataclasses import dataclass

from foamcases.spec import MODELS, PRESET_SCALE

# Time line in T = t V_b / L_c (flow-through times of the cylinder).
T_MAP = 15.0  # the spin-ups end here; the other runs start from their fields
T_1 = 20.0  # averaging starts 5 flow-through times after the model/mesh switch
T_2 = 25.0
NP = 2

# Scale = cells per R (foamcases.spec.Resolution.from_scale). The study mesh per preset, and
# the mesh ladder around it (two coarser, the study mesh, one finer). The ladder's finest run
# costs the most, so the whole ladder averages over a shorter window, the same for every mesh.
LADDERS = {
    "tiny": (4.0, 5.5, PRESET_SCALE["tiny"], PRESET_SCALE["coarse"]),
    "coarse": (7.0, 10.0, PRESET_SCALE["coarse"], 20.0),
}
T_1_LADDER = 17.5
T_2_LADDER = 21.0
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
    kind: str = "main"  # main | spinup | ladder | stability

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"run {self.name}: model must be one of {MODELS}, got {self.model}")
        if not 0 < self.opening <= 1:
            raise ValueError(f"run {self.name}: opening must be in (0, 1], got {self.opening}")


def scale_name(scale: float) -> str:
    return f"n{scale:g}".replace(".", "p")


def plan(mesh: str = "tiny") -> list[Run]:
    if mesh not in LADDERS:
        raise ValueError(f"study mesh must be one of {', '.join(LADDERS)}, got {mesh!r}")
    ladder = LADDERS[mesh]
    n = PRESET_SCALE[mesh]
    runs = [
        Run("spinup_100", 1.0, "LDOEM", n, T_MAP - 1.0, T_MAP, kind="spinup"),
        Run("spinup_050", 0.5, "LDOEM", n, T_MAP - 1.0, T_MAP, kind="spinup"),
    ]
    runs += [Run(f"open100_{m}", 1.0, m, n, T_1, T_2, "spinup_100") for m in MODELS]
    runs.append(Run("open050_LDOEM", 0.5, "LDOEM", n, T_1, T_2, "spinup_050"))
    runs += [Run(f"stab050_co{co:g}".replace(".", "p"), 0.5, "LDOEM", n, T_MAP + 0.5 * T_STAB,
                 T_MAP + T_STAB, "spinup_050", max_co=co, kind="stability")
             for co in STABILITY_CO]
    runs += [Run(f"ladder_{scale_name(s)}", 1.0, "LDOEM", s, T_1_LADDER, T_2_LADDER,
                 "spinup_100", kind="ladder") for s in ladder]
    runs += [Run(f"open050_{m}", 0.5, m, n, T_1, T_2, "spinup_050", kind="extra")
             for m in MODELS if m != "LDOEM"]
    return runs

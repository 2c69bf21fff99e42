"""The resolved mesh family (presets res1, res2, res3): cells where the measured flow lives.

A coarse blockMesh base (foamcases.geometry, with this family's gradings) and one level of
local refinement (OpenFOAM's refineMesh: every selected hexahedron split into 8, hanging
nodes at the zone's edge) in two zones, chosen in the block index space so that the
selection, and with it the cell count, is known before meshing (pure functions, no I/O):

- core: the vortex core, the core square and the inner rows of ring A (r up to about
  0.4 R), from the piston to a level below the head; above it the flow turns into the
  exhaust pipe at 4-7 V_b, and small cells there would set the time step;
- band: the liner near the ports and the port mouths (ring B's outer rows, ring C's inner
  rows), from the bottom of the inlet annulus (with the piston step at 50 % open) to
  band_z_top above the port edge: the port shear layer and the separation zone.

The three levels differ only in the base counts, each about 4/3 of the one below in every
direction, with the same gradings and zones: the refined cells keep that ratio, which a
Richardson extrapolation needs. docs/mesh.md gives the design rule and the measurements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import SpecError
from .geometry import base_cell_count, ring_gradings, topology
from .resolution import Resolution

if TYPE_CHECKING:  # the spec builds on this module (its resolution, cells and time step)
    from .spec import CaseSpec


@dataclass(frozen=True)
class Zones:
    """Extent of the two refinement zones, in units of R (the cell faces nearest these values
    are the zones' actual bounds, found by the geometry)."""

    core_rows_A: float = 0.5  # fraction of ring A's radial rows, from the core square out
    core_z_top: float = 9.0  # the core zone ends below the head
    band_r_in: float = 0.75  # ring B rows outside this radius (where its wall grading starts)
    band_r_out: float = 1.2  # ring C rows inside this radius
    band_z_top: float = 1.5  # above the port edge z = 0 (separation ends near 0.9 R)

    def __post_init__(self) -> None:
        if not 0.0 <= self.core_rows_A <= 1.0:
            raise SpecError(f"core_rows_A must be in [0, 1], got {self.core_rows_A!r}")
        for name in ("core_z_top", "band_r_in", "band_r_out", "band_z_top"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise SpecError(f"{name} must be a positive finite number, got {v!r}")
        if not self.band_r_in < 1.0 < self.band_r_out:
            raise SpecError(f"the band must straddle the liner r = R: band_r_in < 1 < band_r_out,"
                            f" got {self.band_r_in!r}, {self.band_r_out!r}")


ZONES = Zones()

# Base counts (n_t, n_ra, n_rb, n_rc, n_zl, n_zp, n_zc, n_ze) of each level: every count
# about 4/3 of the level below (ratios 1.33-1.5, see docs/mesh.md).
LEVELS: dict[str, tuple[int, ...]] = {
    "res1": (8, 4, 4, 4, 4, 6, 36, 6),
    "res2": (11, 6, 6, 6, 6, 8, 48, 8),
    "res3": (15, 8, 8, 8, 8, 11, 64, 11),
}
RESOLVED_PRESETS = tuple(LEVELS)


def is_resolved(spec: CaseSpec) -> bool:
    return spec.mesh in RESOLVED_PRESETS


def base_resolution(name: str, spec: CaseSpec) -> Resolution:
    n_t, n_ra, n_rb, n_rc, n_zl, n_zp, n_zc, n_ze = LEVELS[name]
    # The ports' counts are for the full port height; the piston step splits it as the
    # uniform presets do (at least one cell each side).
    o = spec.opening
    return Resolution(n_t, n_ra, n_rb, n_rc,
                      max(1, round(n_zl * (1.0 - o) / 0.5)) if o < 1 else n_zl,
                      max(2, round(n_zp * o)), n_zc, n_ze)


def _faces(sizes: list[float], start: float) -> list[float]:
    out = [start]
    for s in sizes:
        out.append(out[-1] + s)
    return out


def _at_or_below(faces: list[float], x: float) -> int:
    # Round-off in the summed spacings must not move a bound by a whole cell.
    return max(i for i, f in enumerate(faces) if f <= x + 1e-9) if faces[0] <= x + 1e-9 else 0


def _at_or_above(faces: list[float], x: float) -> int:
    return min((i for i, f in enumerate(faces) if f >= x - 1e-9), default=len(faces) - 1)


@dataclass(frozen=True)
class Selection:
    """The cells each zone refines, as index ranges per block (half-open), and the bounds
    they give (the cell faces at or beyond the asked ones)."""

    core: tuple[tuple[int, range, range, range], ...]  # (block, i, j, k)
    band: tuple[tuple[int, range, range, range], ...]
    core_z_top: float
    band_r_in: float
    band_r_out: float
    band_z_top: float

    @staticmethod
    def _count(ranges: tuple[tuple[int, range, range, range], ...]) -> int:
        return sum(len(i) * len(j) * len(k) for _b, i, j, k in ranges)

    @property
    def core_count(self) -> int:
        return self._count(self.core)

    @property
    def band_count(self) -> int:
        return self._count(self.band)


def selection(spec: CaseSpec, zones: Zones = ZONES) -> Selection:
    """The cells both zones select, from the block structure and its gradings."""
    topo = topology(spec)
    res = spec.res
    radii = topo.radii
    rg = ring_gradings(spec)
    rb = _faces(rg["B"].spacings(radii[2] - radii[1], res.n_rb), radii[1])
    rc = _faces(rg["C"].spacings(radii[3] - radii[2], res.n_rc), radii[2])
    # Each zone reaches at least as far as asked: the face at or beyond each bound.
    i_b = min(_at_or_below(rb, zones.band_r_in * spec.R), res.n_rb - 1)
    i_c = max(_at_or_above(rc, zones.band_r_out * spec.R), 1)
    rows_a = round(zones.core_rows_A * res.n_ra)
    zf: dict[str, list[float]] = {}
    for layer in topo.layers:
        z0, z1 = topo.levels[layer.bottom], topo.levels[layer.top]
        zf[layer.name] = _faces(layer.grading.spacings(z1 - z0, layer.n_z), z0)
    cyl = zf["cyl"]
    k_core = _at_or_above(cyl, zones.core_z_top * spec.R)
    k_band = _at_or_above(cyl, zones.band_z_top * spec.R)
    core, band = [], []
    for b, block in enumerate(topo.blocks):
        n_i, n_j, n_k = block.cells
        ring, layer = _block_ring(block), block.zone
        if layer == "exh":
            continue
        top = {"ports": n_k, "lower": n_k, "cyl": k_core if ring in ("core", "A") else k_band}
        kr = range(top[layer])
        if ring == "core":
            core.append((b, range(n_i), range(n_j), kr))
        elif ring == "A" and rows_a:
            core.append((b, range(rows_a), range(n_j), kr))
        elif ring == "B":
            band.append((b, range(i_b, n_i), range(n_j), kr))
        elif ring == "C":
            band.append((b, range(i_c), range(n_j), kr))
    return Selection(tuple(core), tuple(band), cyl[k_core], rb[i_b], rc[i_c], cyl[k_band])


def _block_ring(block) -> str:
    rings = {v[1] for v in block.vertices}
    if rings == {0}:
        return "core"
    return {(0, 1): "A", (1, 2): "B", (2, 3): "C"}[tuple(sorted(rings))]


def core_labels(spec: CaseSpec, zones: Zones = ZONES) -> list[int]:
    """blockMesh's cell labels of the core zone: blocks in order, i fastest, then j, then k."""
    topo = topology(spec)
    offsets = [0]
    for block in topo.blocks:
        offsets.append(offsets[-1] + block.count)
    out: list[int] = []
    for b, ir, jr, kr in selection(spec, zones).core:
        n_i, n_j, _ = topo.blocks[b].cells
        for k in kr:
            for j in jr:
                row = offsets[b] + n_i * (j + n_j * k)
                out.extend(row + i for i in ir)
    return sorted(out)


# The core is split across the axis only (2 x 2: the flow there is columnar, and a split in z
# would leave hanging faces whose cell centres are offset along the axis, up to 72 degrees
# non-orthogonal on these thin ring-A cells); the band is split in all three directions.
CORE_SPLIT = 4
BAND_SPLIT = 8


def refined_cell_count(spec: CaseSpec, zones: Zones = ZONES) -> int:
    """Cells after refinement: the base's, plus the children of every selected cell."""
    sel = selection(spec, zones)
    return (base_cell_count(spec) + (CORE_SPLIT - 1) * sel.core_count
            + (BAND_SPLIT - 1) * sel.band_count)


def _header(name: str) -> str:
    return ("FoamFile\n{\n    version 2.0;\n    format ascii;\n    class dictionary;\n"
            f"    location \"system\";\n    object {name};\n}}\n")


def core_set_dict(spec: CaseSpec, zones: Zones = ZONES) -> str:
    """topoSetDict of the core zone: blockMesh cell labels (exact before any refinement)."""
    labels = core_labels(spec, zones)
    rows = "\n".join(" ".join(str(x) for x in labels[i:i + 16])
                     for i in range(0, len(labels), 16))
    return ("actions\n(\n    {\n        name    core;\n        type    cellSet;\n"
            "        action  new;\n        source  labelToCell;\n"
            f"        sourceInfo\n        {{\n            value\n            (\n{rows}\n"
            "            );\n        }\n    }\n);\n")


def band_set_dict(spec: CaseSpec, zones: Zones = ZONES) -> str:
    """topoSetDict of the band, by cell centre (after the core's refinement has renumbered
    the cells): its bounds are cell faces, so every centre is half a cell clear of them."""
    sel = selection(spec, zones)
    z_lo = -2.0 * spec.port_height - spec.R
    return ("actions\n(\n    {\n        name    band;\n        type    cellSet;\n"
            "        action  new;\n        source  cylinderAnnulusToCell;\n"
            "        sourceInfo\n        {\n"
            f"            p1 (0 0 {z_lo:.10g});\n            p2 (0 0 {sel.band_z_top:.10g});\n"
            f"            outerRadius {sel.band_r_out:.10g};\n"
            f"            innerRadius {sel.band_r_in:.10g};\n        }}\n    }}\n);\n")


def refine_dict(set_name: str, directions: str) -> str:
    # Hex topology: each hexahedron is cut through its edge midpoints along its own edge
    # families nearest x, y (and z), which on the O-grid are the radial and tangential ones.
    return (f"set             {set_name};\ncoordinateSystem global;\n"
            "globalCoeffs\n{\n    tan1 (1 0 0);\n    tan2 (0 1 0);\n}\n"
            f"directions      ({directions});\nuseHexTopology  yes;\ngeometricCut    no;\n"
            "writeMesh       no;\n")


def mesh_steps(spec: CaseSpec) -> list[tuple[str, list[str]]]:
    """The commands after blockMesh (name for log.<name>, argv)."""
    if not is_resolved(spec):
        return []
    return [
        ("topoSet.core", ["topoSet", "-dict", "system/topoSetDict.core"]),
        ("refineMesh.core", ["refineMesh", "-dict", "system/refineMeshDict.core", "-overwrite"]),
        ("topoSet.band", ["topoSet", "-dict", "system/topoSetDict.band"]),
        ("refineMesh.band", ["refineMesh", "-dict", "system/refineMeshDict.band", "-overwrite"]),
    ]


def mesh_dictionaries(spec: CaseSpec) -> dict[str, str]:
    """The system/ files of the refinement, complete with their headers."""
    if not is_resolved(spec):
        return {}
    bodies = {"topoSetDict.core": core_set_dict(spec),
              "refineMeshDict.core": refine_dict("core", "tan1 tan2"),
              "topoSetDict.band": band_set_dict(spec),
              "refineMeshDict.band": refine_dict("band", "tan1 tan2 normal")}
    return {f"system/{name}": _header(name.split(".")[0]) + body
            for name, body in bodies.items()}


# The step formula (CaseSpec.dt_initial: max_co at 1.77 times the pipe's bulk speed over the
# fast-flow cell) gave peak Courant numbers of 0.84, 0.99 and 1.03 on res1-res3 over 30 steps
# from a mapped developed field at max_co 0.8; this brings res3's to 0.8 (the calibration the
# uniform presets have).
COURANT_SCALE = 0.8 / 1.03

# Written once refineMesh has finished (the runner and Allrun check it).
MARKER = ".mesh_refined"


def mesh_done(case) -> bool:
    return (Path(case) / MARKER).exists()


def fast_flow_spacing(spec: CaseSpec) -> float:
    """The resolved family's time-step length: the smallest cell where the flow is fast, the
    exhaust pipe and the cylinder's top below it (core square, ring A's tangential width, the
    axial cells at the head). The refined zones' cells are half the base size, but the flow
    there is 3-5 times slower than the pipe's peak (docs/mesh.md), so they do not count.
    Scaled by COURANT_SCALE, calibrated on res3's measured peak Courant number."""
    topo = topology(spec)
    res = spec.res
    r = topo.radii
    square = 2.0 * r[0] / math.sqrt(2.0) / res.n_t
    tangential = 0.5 * math.pi * r[1] / res.n_t
    layers = {layer.name: layer for layer in topo.layers}
    axial = []
    for name, end in (("cyl", -1), ("exh", 0)):
        layer = layers[name]
        dz = topo.levels[layer.top] - topo.levels[layer.bottom]
        axial.append(layer.grading.spacings(dz, layer.n_z)[end])
    return COURANT_SCALE * min(square, tangential, *axial)

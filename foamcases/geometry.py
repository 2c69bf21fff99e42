"""Block topology of the domain (pure, no I/O).

Cross-section: an O-grid, a core square (corners at radius core_fraction * R_e) and rings of
four blocks each, A (square -> R_e), B (R_e -> R) and C (R -> R_i, the inlet annulus). Axial
layers, bottom to top:

    lower  z in [-h, z_p]     ring C only (the inlet annulus beside the piston; opening < 1)
    ports  z in [z_p, 0]      core + A + B + C (the ports open into the cylinder)
    cyl    z in [0, L_c]      core + A + B
    exh    z in [L_c, L_c+L_e] core + A (the exhaust pipe, radius R_e)

A vertex is named (level, ring, k): level one of the z-levels, ring 0 (square corner), 1 (R_e),
2 (R), 3 (R_i), k the corner at angle 45 + 90 k degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the spec builds on this module (its cell count, its time step)
    from .spec import CaseSpec

VKey = tuple[str, int, int]


@dataclass(frozen=True)
class Grading:
    """A blockMesh multi-grading along one block direction: (length fraction, cell fraction,
    last/first cell size ratio) sections, as blockMesh reads them."""

    sections: tuple[tuple[float, float, float], ...] = ((1.0, 1.0, 1.0),)

    def foam(self) -> str:
        if len(self.sections) == 1:
            return f"{self.sections[0][2]:g}"
        inner = " ".join(f"({a:g} {b:g} {c:g})" for a, b, c in self.sections)
        return f"({inner})"

    def spacings(self, length: float, n: int) -> list[float]:
        """Cell sizes along an edge, as blockMesh distributes them (geometric per section)."""
        counts = _section_counts(self.sections, n)
        sizes: list[float] = []
        for (lf, _cf, ratio), m in zip(self.sections, counts, strict=True):
            if m == 0:
                continue
            seg = lf * length
            if m == 1 or abs(ratio - 1.0) < 1e-12:
                sizes += [seg / m] * m
                continue
            lam = ratio ** (1.0 / (m - 1))
            first = seg * (lam - 1.0) / (lam**m - 1.0)
            sizes += [first * lam**i for i in range(m)]
        return sizes


def _section_counts(sections: tuple[tuple[float, float, float], ...], n: int) -> list[int]:
    # blockMesh rounds each section's share of cells and gives the rest to the last one.
    counts = []
    used = 0
    for i, (_lf, cf, _r) in enumerate(sections):
        if i == len(sections) - 1:
            counts.append(n - used)
        else:
            m = max(1, round(cf * n)) if n >= len(sections) else (1 if used < n else 0)
            counts.append(m)
            used += m
    return counts


UNIFORM = Grading()


@dataclass(frozen=True)
class Block:
    vertices: tuple[VKey, ...]  # 8, blockMesh order
    cells: tuple[int, int, int]
    grading: tuple[Grading, Grading, Grading]
    zone: str

    @property
    def count(self) -> int:
        return self.cells[0] * self.cells[1] * self.cells[2]


@dataclass(frozen=True)
class Patch:
    name: str
    kind: str  # patch or wall
    faces: tuple[tuple[VKey, ...], ...]


@dataclass(frozen=True)
class Layer:
    name: str
    bottom: str
    top: str
    rings: tuple[str, ...]
    n_z: int
    grading: Grading


RING_RADII_INDEX = {"A": (0, 1), "B": (1, 2), "C": (2, 3)}


@dataclass(frozen=True)
class Topology:
    levels: dict[str, float]
    radii: tuple[float, float, float, float]
    layers: tuple[Layer, ...]
    blocks: tuple[Block, ...]
    patches: tuple[Patch, ...]
    square_bulge: float

    def vertex_position(self, key: VKey) -> tuple[float, float, float]:
        level, ring, k = key
        r = self.radii[ring]
        a = math.radians(45.0 + 90.0 * k)
        return (r * math.cos(a), r * math.sin(a), self.levels[level])

    def used_vertices(self) -> list[VKey]:
        seen: dict[VKey, None] = {}
        for b in self.blocks:
            for v in b.vertices:
                seen.setdefault(v, None)
        return list(seen)

    def arc_edges(self) -> list[tuple[VKey, VKey, tuple[float, float, float]]]:
        """Arcs along every circumferential block edge (and the bulged sides of the square)."""
        used = set(self.used_vertices())
        edges = []
        for level, z in self.levels.items():
            for ring in range(4):
                for k in range(4):
                    a, b = (level, ring, k), (level, ring, (k + 1) % 4)
                    if a not in used or b not in used:
                        continue
                    r = self.radii[ring]
                    if ring == 0:
                        r = r * self.square_bulge
                    ang = math.radians(90.0 + 90.0 * k)
                    edges.append((a, b, (r * math.cos(ang), r * math.sin(ang), z)))
        return edges


def ring_gradings(spec: CaseSpec) -> dict[str, Grading]:
    # Direction 1 of a ring block runs outwards. Cells shrink towards the liner at R; ring C is
    # fine at r = R where the jets enter the cylinder. Ring A is uniform: graded towards R_e its
    # cells below the head set the time step (the largest Courant numbers are there).
    return {
        "A": UNIFORM,
        "B": Grading(((0.5, 0.5, 1.0), (0.5, 0.5, 0.35))),
        # The resolved family is coarser in the far annulus, where nothing is measured.
        "C": Grading(((1.0, 1.0, 6.0 if _resolved(spec) else 4.0),)),
    }


def _resolved(spec: CaseSpec) -> bool:
    return spec.resolved_family


def _layer_gradings(spec: CaseSpec) -> dict[str, Grading]:
    if _resolved(spec):
        # No refinement at the head (its cells set the time step) and a pipe that coarsens
        # towards the outlet: nothing is measured there.
        return {"cyl": Grading(((0.1, 0.15, 4.0), (0.9, 0.85, 1.0))),
                "exh": Grading(((1.0, 1.0, 2.0),))}
    # Fine at z = 0 (port edge, separation), mildly at the head (finer there limits the time
    # step, see ring A); uniform through the planes.
    return {"cyl": Grading(((0.1, 0.15, 4.0), (0.75, 0.7, 1.0), (0.15, 0.15, 0.6))),
            "exh": Grading(((1.0, 1.0, 1.5),))}


def topology(spec: CaseSpec) -> Topology:
    res = spec.res
    h = spec.port_height
    levels: dict[str, float] = {}
    has_lower = spec.opening < 1.0
    if has_lower:
        levels["zl"] = -h
    levels["zp"] = spec.z_piston
    levels["z0"] = 0.0
    levels["zc"] = spec.L_c
    levels["ze"] = spec.L_c + spec.L_e
    radii = (spec.core_fraction * spec.R_e, spec.R_e, spec.R, spec.inlet_radius)

    layers = []
    if has_lower:
        layers.append(Layer("lower", "zl", "zp", ("C",), res.n_zl,
                            Grading(((0.5, 0.5, 3.0), (0.5, 0.5, 1.0)))))
    # Both port-layer ends are walls (annulus floor/ceiling, piston top): fine at both.
    layers.append(Layer("ports", "zp", "z0", ("core", "A", "B", "C"), res.n_zp,
                        Grading(((0.5, 0.5, 3.0), (0.5, 0.5, 1.0 / 3.0)))))
    lg = _layer_gradings(spec)
    layers.append(Layer("cyl", "z0", "zc", ("core", "A", "B"), res.n_zc, lg["cyl"]))
    layers.append(Layer("exh", "zc", "ze", ("core", "A"), res.n_ze, lg["exh"]))

    counts = {"A": res.n_ra, "B": res.n_rb, "C": res.n_rc}
    rgrad = ring_gradings(spec)
    blocks: list[Block] = []
    for layer in layers:
        lb, lt = layer.bottom, layer.top
        for ring in layer.rings:
            if ring == "core":
                order = (2, 3, 0, 1)
                vs = tuple((lb, 0, k) for k in order) + tuple((lt, 0, k) for k in order)
                blocks.append(Block(vs, (res.n_t, res.n_t, layer.n_z),
                                    (UNIFORM, UNIFORM, layer.grading), layer.name))
                continue
            i, o = RING_RADII_INDEX[ring]
            for k in range(4):
                k1 = (k + 1) % 4
                base = ((i, k), (o, k), (o, k1), (i, k1))
                vs = tuple((lb, r, kk) for r, kk in base) + tuple((lt, r, kk) for r, kk in base)
                blocks.append(Block(vs, (counts[ring], res.n_t, layer.n_z),
                                    (rgrad[ring], UNIFORM, layer.grading), layer.name))

    def side(level_lo: str, level_hi: str, ring: int) -> list[tuple[VKey, ...]]:
        return [((level_lo, ring, k), (level_lo, ring, (k + 1) % 4),
                 (level_hi, ring, (k + 1) % 4), (level_hi, ring, k)) for k in range(4)]

    def cap(level: str, rings: tuple[str, ...]) -> list[tuple[VKey, ...]]:
        faces: list[tuple[VKey, ...]] = []
        for ring in rings:
            if ring == "core":
                faces.append(tuple((level, 0, k) for k in range(4)))
                continue
            i, o = RING_RADII_INDEX[ring]
            faces += [((level, i, k), (level, o, k), (level, o, (k + 1) % 4),
                       (level, i, (k + 1) % 4)) for k in range(4)]
        return faces

    bottom = "zl" if has_lower else "zp"
    inlet = side("zp", "z0", 3) + (side("zl", "zp", 3) if has_lower else [])
    piston = cap("zp", ("core", "A", "B")) + (side("zl", "zp", 2) if has_lower else [])
    patches = (
        Patch("inlet", "patch", tuple(inlet)),
        Patch("outlet", "patch", tuple(cap("ze", ("core", "A")))),
        Patch("piston", "wall", tuple(piston)),
        Patch("portWalls", "wall", tuple(cap("z0", ("C",)) + cap(bottom, ("C",)))),
        Patch("liner", "wall", tuple(side("z0", "zc", 2))),
        Patch("head", "wall", tuple(cap("zc", ("B",)))),
        Patch("exhaustPipe", "wall", tuple(side("zc", "ze", 1))),
    )
    # Square sides bulge a quarter of the way to the circle: lower skewness in the ring A cells.
    bulge = 1.0 / math.sqrt(2.0) + 0.25 * (1.0 - 1.0 / math.sqrt(2.0))
    return Topology(levels, radii, tuple(layers), tuple(blocks), patches, bulge)


def base_cell_count(spec: CaseSpec) -> int:
    """Cells of the blockMesh mesh."""
    return sum(b.count for b in topology(spec).blocks)


def smallest_spacing(spec: CaseSpec) -> float:
    """The smallest cell edge of the mesh, estimated from the gradings (for the time step);
    the resolved family's time step is resolved.fast_flow_spacing's."""
    topo = topology(spec)
    res = spec.res
    r = topo.radii
    lengths = {"A": r[1] - r[0] * topo.square_bulge, "B": r[2] - r[1], "C": r[3] - r[2]}
    counts = {"A": res.n_ra, "B": res.n_rb, "C": res.n_rc}
    grads = ring_gradings(spec)
    smallest = min(min(grads[k].spacings(lengths[k], counts[k])) for k in lengths)
    for layer in topo.layers:
        dz = topo.levels[layer.top] - topo.levels[layer.bottom]
        smallest = min(smallest, min(layer.grading.spacings(dz, layer.n_z)))
    smallest = min(smallest, 2.0 * r[0] / math.sqrt(2.0) / res.n_t)
    return smallest

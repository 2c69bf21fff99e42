"""blockMeshDict text from the block topology."""

from __future__ import annotations

from .geometry import Topology, topology
from .resolved import MARKER, mesh_steps
from .spec import CaseSpec


def _fmt(p: tuple[float, float, float]) -> str:
    return "(" + " ".join(f"{c:.10g}" for c in p) + ")"


def blockmesh_fields(spec: CaseSpec) -> dict[str, str]:
    """The placeholders of foamcases/templates/system/blockMeshDict."""
    topo: Topology = topology(spec)
    verts = topo.used_vertices()
    index = {v: i for i, v in enumerate(verts)}
    vlines = [f"    {_fmt(topo.vertex_position(v))}  // {i} {v}" for i, v in enumerate(verts)]
    blines = []
    for b in topo.blocks:
        ids = " ".join(str(index[v]) for v in b.vertices)
        g = " ".join(x.foam() for x in b.grading)
        n = " ".join(str(c) for c in b.cells)
        blines.append(f"    hex ({ids}) {b.zone} ({n}) simpleGrading ({g})")
    elines = [f"    arc {index[a]} {index[b]} {_fmt(m)}" for a, b, m in topo.arc_edges()]
    plines = []
    for p in topo.patches:
        faces = "\n".join("            (" + " ".join(str(index[v]) for v in f) + ")"
                          for f in p.faces)
        plines.append(f"    {p.name}\n    {{\n        type {p.kind};\n        faces\n        (\n"
                      f"{faces}\n        );\n    }}")
    return {
        "scale": "1",
        "vertices": "\n".join(vlines),
        "blocks": "\n".join(blines),
        "edges": "\n".join(elines),
        "boundary": "\n".join(plines),
    }


def allrun_mesh_step(spec: CaseSpec) -> str:
    """Allrun's meshing lines: blockMesh, then the resolved family's refinement. A marker
    file says the refinement finished: a mesh left half-made by a killed run is redone."""
    steps = mesh_steps(spec)
    if not steps:
        return "[ -f constant/polyMesh/faces ] || step blockMesh blockMesh"
    lines = [f"if [ ! -f {MARKER} ]; then", "    step blockMesh blockMesh"]
    lines += [f"    step {name} {' '.join(cmd)}" for name, cmd in steps]
    lines += [f"    touch {MARKER}", "fi"]
    return "\n".join(lines)

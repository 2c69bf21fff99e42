"""The planes z_1 and z_3 written in time by ``--plane-series`` (postProcessing/planeSeries).

Every sample of a plane has the same faces (the mesh is fixed), so the series is one face
layout and a (samples, faces, 3) array of instantaneous U. Times are in t (R / V_b).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from outdirs.interrupts import deferred

from .readers import MissingData, Plane, merge_duplicate_faces

SERIES_PLANES = ("z1", "z3")


@dataclass
class PlaneSeries:
    name: str
    t: np.ndarray  # (N,)
    xyz: np.ndarray  # (F, 3) face centres
    area: np.ndarray  # (F,)
    U: np.ndarray  # (N, F, 3)


def read_plane_series(case: Path, name: str) -> PlaneSeries:
    with deferred():
        import pyvista as pv

    folder = Path(case) / "postProcessing/planeSeries"
    times = []
    for d in folder.iterdir() if folder.is_dir() else []:
        try:
            times.append((float(d.name), d))
        except ValueError:
            continue
    times = sorted(t for t in times if (t[1] / f"{name}.vtp").exists())
    if not times:
        raise MissingData(f"no postProcessing/planeSeries/<t>/{name}.vtp (the case was "
                          "written without `foamcases new --plane-series T`)")
    xyz = area = None
    us = []
    for _, d in times:
        with deferred():
            mesh = pv.read(d / f"{name}.vtp")
        sized = mesh.compute_cell_sizes(length=False, area=True, volume=False)
        p = merge_duplicate_faces(Plane(np.asarray(mesh.cell_centers().points, dtype=float),
                                        np.asarray(sized.cell_data["Area"], dtype=float),
                                        {"U": np.asarray(mesh.cell_data["U"], dtype=float)}))
        if xyz is None:
            xyz, area = p.xyz, p.area
        elif p.xyz.shape != xyz.shape:
            raise MissingData(f"{d / (name + '.vtp')}: {p.xyz.shape[0]} faces, the first "
                              f"sample has {xyz.shape[0]}")
        us.append(p.fields["U"])
    return PlaneSeries(name, np.array([t for t, _ in times]), xyz, area, np.stack(us))

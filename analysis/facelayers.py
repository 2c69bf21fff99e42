"""Cross-sections on the mesh's own faces: fluxes that keep continuity.

A cutting plane gives each polygon the value of the cell it crosses, so its mean volume
flux is off the inflow by several per cent (0.86-1.21 over the study's runs). A layer of
mesh faces normal to z, with the cell values interpolated linearly onto each face (the
solver's own `linear` scheme), carries the inflow to 0.8 % on tiny and 0.4 % on coarse:
those are the fluxes to integrate. The polyMesh and the fields are read, ascii or binary,
by foamcases.foamio.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foamcases import foamio

from .readers import MissingData, Plane, damaged


@dataclass
class PolyMesh:
    points: np.ndarray  # (P, 3)
    face_centres: np.ndarray  # (F, 3) of the internal faces: their vertex means
    face_areas: np.ndarray  # (F, 3) area vectors of the internal faces
    owner: np.ndarray  # (F,) internal faces only
    neighbour: np.ndarray  # (F,)
    cell_centres: np.ndarray  # (C, 3): area-weighted mean of each cell's face centres


def _read(read, path: Path, *args):
    """read(path, *args); a missing file as MissingData, an unreadable one as DamagedData,
    either naming the file."""
    try:
        return read(path, *args)
    except FileNotFoundError as exc:
        raise MissingData(f"{exc.filename or path} missing") from None
    except foamio.FoamReadError as exc:
        raise damaged(exc.path, exc.reason) from None


def read_polymesh(case: Path) -> PolyMesh:
    """The case's constant/polyMesh with the geometry of its internal faces. A face's centre
    is its vertex mean, not OpenFOAM's area-weighted centre (on coarse's trapezoids that
    moves the integral of r^2 dA over a layer by 0.16 %); its area vector is exact for a
    planar face."""
    mesh = _read(foamio.read_mesh, foamio.mesh_dir(case))
    faces = foamio.face_geometry(mesh.points, mesh.faces)
    ni = mesh.n_internal
    cc = foamio.cell_centres(mesh.owner, mesh.neighbour, faces.mean, faces.area, mesh.n_cells)
    return PolyMesh(mesh.points, faces.mean[:ni], faces.area[:ni], mesh.owner[:ni],
                    mesh.neighbour, cc)


def read_internal_field(path: Path, ncell: int) -> np.ndarray:
    """A vol field's internalField (uniform or nonuniform, ascii or binary)."""
    return _read(foamio.read_internal_field, Path(path), ncell)


@dataclass
class FaceLayer:
    z: float
    faces: np.ndarray  # indices of internal faces
    weight: np.ndarray  # linear interpolation weight of the owner cell


def face_layer(mesh: PolyMesh, z: float, tol: float = 1e-6) -> FaceLayer:
    """The layer of internal faces normal to z that lies nearest to z and spans the whole
    cross-section: a locally refined mesh has layers through its split cells only, which
    would miss the flux outside them."""
    a = mesh.face_areas
    normal = np.abs(a[:, 2]) > 0.999 * np.linalg.norm(a, axis=1)
    if not normal.any():
        raise MissingData("the mesh has no faces normal to z")
    zf = mesh.face_centres[:, 2]
    levels = np.unique(np.round(zf[normal], 9))
    near = levels[np.argsort(np.abs(levels - z))[:6]]
    area = np.array([np.abs(a[normal & (np.abs(zf - zl) <= tol * max(1.0, abs(zl))), 2]).sum()
                     for zl in near])
    zl = near[np.flatnonzero(area >= 0.999 * area.max())[0]]
    sel = np.flatnonzero(normal & (np.abs(zf - zl) <= tol * max(1.0, abs(zl))))
    zo = mesh.cell_centres[mesh.owner[sel], 2]
    zn = mesh.cell_centres[mesh.neighbour[sel], 2]
    w = np.abs(zn - zf[sel]) / np.abs(zn - zo)
    return FaceLayer(float(zl), sel, w)


def layer_plane(mesh: PolyMesh, layer: FaceLayer, fields: dict[str, np.ndarray]) -> Plane:
    """A Plane (analysis.readers) on the layer: +z area, face-interpolated cell values."""
    f = layer.faces
    out = {}
    for k, v in fields.items():
        w = layer.weight.reshape(-1, *([1] * (v.ndim - 1)))
        out[k] = w * v[mesh.owner[f]] + (1.0 - w) * v[mesh.neighbour[f]]
    return Plane(mesh.face_centres[f], np.abs(mesh.face_areas[f, 2]), out)

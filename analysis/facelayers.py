"""Cross-sections on the mesh's own faces: fluxes that keep continuity.

A cutting plane gives each polygon the value of the cell it crosses, so its mean volume
flux is off the inflow by several per cent (0.86-1.21 over the study's runs). A layer of
mesh faces normal to z, with the cell values interpolated linearly onto each face (the
solver's own `linear` scheme), carries the inflow to 0.8 % on tiny and 0.4 % on coarse:
those are the fluxes to integrate. Reads OpenFOAM's ascii polyMesh and fields (foamcases
writes ascii).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .readers import MissingData, Plane

_COUNT_LIST = re.compile(r"\n(\d+)\s*\n?\(")
_FACE = re.compile(rb"\d+\(([\d ]+)\)")
_WIDTH = {"scalar": 1, "vector": 3, "symmTensor": 6, "tensor": 9}


@dataclass
class PolyMesh:
    points: np.ndarray  # (P, 3)
    face_centres: np.ndarray  # (F, 3) of the internal faces
    face_areas: np.ndarray  # (F, 3) area vectors of the internal faces
    owner: np.ndarray  # (F,) internal faces only
    neighbour: np.ndarray  # (F,)
    cell_centres: np.ndarray  # (C, 3): mean of each cell's face centres


def _body(path: Path) -> bytes:
    """The text after the FoamFile header; an ascii file is required."""
    if not path.exists():
        raise MissingData(f"{path} missing")
    raw = path.read_bytes()
    head = raw[: raw.index(b"}") + 1] if b"FoamFile" in raw[:2000] else b""
    if re.search(rb"format\s+binary", head):
        raise MissingData(f"{path} is binary; face layers read ascii only")
    return raw[len(head):]


def _list(body: bytes) -> tuple[int, bytes]:
    m = _COUNT_LIST.search(body.decode("ascii", "replace"))
    if m is None:
        raise MissingData("no list found")
    return int(m.group(1)), body[m.end():]


def _numbers(body: bytes, n: int, width: int, dtype=float) -> np.ndarray:
    end = body.index(b"\n)")
    flat = np.array(body[:end].replace(b"(", b" ").replace(b")", b" ").split(), dtype=dtype)
    if flat.size != n * width:
        raise MissingData(f"expected {n} x {width} numbers, read {flat.size}")
    return flat.reshape(n, width) if width > 1 else flat


def _fan(points: np.ndarray, faces: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Centres and area vectors of polygons, by triangles from the vertex mean. The area
    vector is exact for a planar face; the centre is the vertex mean, not OpenFOAM's
    area-weighted centroid (on coarse's trapezoids that moves the integral of r^2 dA over a
    layer by 0.16 %)."""
    centres = np.empty((len(faces), 3))
    areas = np.empty((len(faces), 3))
    sizes = np.array([f.size for f in faces])
    for k in np.unique(sizes):
        idx = np.flatnonzero(sizes == k)
        v = points[np.stack([faces[i] for i in idx])]  # (n, k, 3)
        c = v.mean(axis=1)
        a = 0.5 * np.cross(v - c[:, None], np.roll(v, -1, axis=1) - c[:, None]).sum(axis=1)
        centres[idx], areas[idx] = c, a
    return centres, areas


def read_polymesh(case: Path) -> PolyMesh:
    pm = Path(case) / "constant/polyMesh"
    n, b = _list(_body(pm / "points"))
    points = _numbers(b, n, 3)
    n_own, b = _list(_body(pm / "owner"))
    owner = _numbers(b, n_own, 1, dtype=np.int64)
    n_nb, b = _list(_body(pm / "neighbour"))
    neighbour = _numbers(b, n_nb, 1, dtype=np.int64)
    n_f, b = _list(_body(pm / "faces"))
    faces = [np.array(m.split(), dtype=np.int64) for m in _FACE.findall(b)[:n_f]]
    if len(faces) != n_f or n_f != n_own:
        raise MissingData(f"{pm}: faces ({n_f}), owner ({n_own}) and neighbour ({n_nb}) "
                          "do not fit together")
    centres, areas = _fan(points, faces)
    # After local refinement a cell may own no face (it is every face's neighbour).
    ncell = int(max(owner.max(), neighbour.max(initial=0))) + 1
    # A cell's centre as the area-weighted mean of its face centres: for a cell extruded
    # along z its centroid's z exactly, and a face split into four by a refined neighbour
    # weighs as the one face it was.
    cc = np.zeros((ncell, 3))
    cnt = np.zeros(ncell)
    mag = np.linalg.norm(areas, axis=1)
    for cells, fc, w in ((owner, centres, mag), (neighbour, centres[:n_nb], mag[:n_nb])):
        np.add.at(cc, cells, fc * w[:, None])
        np.add.at(cnt, cells, w)
    return PolyMesh(points, centres[:n_nb], areas[:n_nb], owner[:n_nb], neighbour,
                    cc / np.maximum(cnt, 1e-300)[:, None])


def read_internal_field(path: Path, ncell: int) -> np.ndarray:
    """A vol field's internalField (uniform or nonuniform, ascii)."""
    text = _body(Path(path))
    m = re.search(rb"internalField\s+(uniform|nonuniform)\s+", text)
    if m is None:
        raise MissingData(f"{path}: no internalField")
    rest = text[m.end():]
    if m.group(1) == b"uniform":
        val = rest[: rest.index(b";")].replace(b"(", b" ").replace(b")", b" ").split()
        return np.tile(np.array(val, dtype=float), (ncell, 1)).squeeze()
    kind = re.match(rb"List<(\w+)>", rest)
    if kind is None:
        raise MissingData(f"{path}: unknown list type")
    width = _WIDTH[kind.group(1).decode()]
    n, b = _list(rest[kind.end():])
    if n != ncell:
        raise MissingData(f"{path}: {n} values for {ncell} cells")
    return _numbers(b, n, width)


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

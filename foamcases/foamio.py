"""OpenFOAM files through foamlib, and the mesh geometry foamlib does not compute.

Reads a polyMesh directory (points, faces, owner, neighbour, boundary), ascii or binary, of a
case (constant/polyMesh) or of one rank of a decomposed case (processor<k>/constant/polyMesh),
the internal field of a volume field, and a file's FoamFile header. foamlib parses the files
but an ascii faceList (see _ascii_faces); every reader gets the same arrays: float64 points,
int64 labels, one int64 array per face (a faceCompactList is split into its faces).

The geometry: face centres and area vectors by a triangle fan about the face's vertex mean
(OpenFOAM v1912's primitiveMesh), and cell centres as the area-weighted mean of their faces'
centres.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from foamlib import FoamFile, FoamFileDecodeError

HEADER_BYTES = 4096  # a FoamFile header, after OpenFOAM's banner, fits well within this
_COMMENT = re.compile(rb"/\*.*?\*/|//[^\n]*", re.S)


class FoamReadError(ValueError):
    """A file that is there but does not hold what was asked for: its path and the reason
    (the message is "path: reason")."""

    def __init__(self, path: Path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = Path(path), reason


@dataclass(frozen=True)
class Patch:
    name: str
    type: str
    start: int  # first face
    size: int  # number of faces


@dataclass
class Mesh:
    """The contents of a polyMesh directory."""

    points: np.ndarray  # (P, 3) float64
    faces: list[np.ndarray]  # F arrays of point labels (int64)
    owner: np.ndarray  # (F,) int64
    neighbour: np.ndarray  # (N,) int64: the first N faces are the internal ones
    patches: dict[str, Patch]  # in the boundary file's order

    @property
    def n_internal(self) -> int:
        return len(self.neighbour)

    @property
    def n_cells(self) -> int:
        # a cell may own no face (after local refinement it is every face's neighbour)
        return int(max(self.owner.max(initial=-1), self.neighbour.max(initial=-1))) + 1


@dataclass
class FaceGeometry:
    mean: np.ndarray  # (F, 3) vertex mean of each face
    centre: np.ndarray  # (F, 3) area-weighted centre of the fan's triangles
    area: np.ndarray  # (F, 3) area vector (sum of the triangles' area vectors)


def mesh_dir(case: Path, processor: int | None = None) -> Path:
    """constant/polyMesh of the case, or of its rank processor (a decomposed case)."""
    base = Path(case) if processor is None else Path(case) / f"processor{processor}"
    return base / "constant/polyMesh"


def _file(path: Path) -> FoamFile:
    """The file for foamlib to parse, once it is known to be complete (_check_complete)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    _check_complete(path)
    return FoamFile(path)


def _balanced(text: bytes) -> bool:
    return text.count(b"(") == text.count(b")") and text.count(b"{") == text.count(b"}")


def _check_complete(path: Path) -> None:
    """FoamReadError for an ascii file whose brackets do not close: a file cut short (being
    written, or by a killed writer). foamlib 1.7.10 rejects an unclosed ascii list only
    after a time exponential in its length (two seconds for 14 points, beyond any wait for
    30); a cut binary list it rejects at once. A closed list shorter than its stated count
    takes as long: a damaged file, not a cut one, which this check does not catch."""
    if read_header(path).get("format", "ascii") != "ascii":
        return
    raw = path.read_bytes()
    if not (_balanced(raw) or _balanced(_COMMENT.sub(b" ", raw))):
        raise FoamReadError(path, "cut short or damaged (its brackets do not close)")


def _data(path: Path):
    """The file's data after its header (a list file's list)."""
    try:
        return _file(path)[None]
    except FoamFileDecodeError as exc:
        raise FoamReadError(path, f"not a readable OpenFOAM file ({exc})") from None
    except KeyError:
        raise FoamReadError(path, "no list after the header") from None


def read_header(path: Path) -> dict:
    """The FoamFile header of a file (read from its first bytes only, so cheap on a large
    mesh file); empty when the file has none there."""
    with Path(path).open("rb") as fh:
        head = fh.read(HEADER_BYTES)
    start = head.find(b"FoamFile")
    end = head.find(b"}", start)
    if start < 0 or end < 0:
        return {}
    try:
        parsed = FoamFile.loads(head[: end + 1], include_header=True)
    except FoamFileDecodeError as exc:
        raise FoamReadError(path, f"damaged FoamFile header ({exc})") from None
    header = parsed.get("FoamFile") if isinstance(parsed, dict) else None
    return dict(header) if isinstance(header, dict) else {}


def _note(header: dict) -> dict[str, str]:
    """A mesh file's note ("nPoints:12820  nCells:11634 ...") as {name: value}."""
    note = " ".join(str(header.get("note", "")).strip('"').split()).replace(": ", ":")
    return dict(item.split(":", 1) for item in note.split() if ":" in item)


def cell_count(mesh: Path) -> int | None:
    """nCells as the owner file's header states it; None when there is no owner file or its
    header does not say."""
    owner = Path(mesh) / "owner"
    if not owner.exists():
        return None
    try:
        n = _note(read_header(owner)).get("nCells")
    except FoamReadError:
        return None
    return int(n) if n is not None and n.isdigit() else None


def _array(path: Path, dtype, ndim: int) -> np.ndarray:
    data = _data(path)
    if not isinstance(data, np.ndarray) or data.ndim != ndim:
        raise FoamReadError(path, f"not a list of {'vectors' if ndim == 2 else 'labels'}")
    return np.ascontiguousarray(data, dtype=dtype)


def read_points(path: Path) -> np.ndarray:
    """A vectorField (polyMesh/points) as (P, 3) float64."""
    pts = _array(path, np.float64, 2)
    if pts.shape[1] != 3:
        raise FoamReadError(path, f"{pts.shape[1]} components per point")
    return pts


def read_labels(path: Path) -> np.ndarray:
    """A labelList (polyMesh/owner, neighbour) as int64."""
    return _array(path, np.int64, 1)


def read_faces(path: Path) -> list[np.ndarray]:
    """A faceList or faceCompactList (polyMesh/faces) as one int64 array per face."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    header = read_header(path)
    if header.get("class") == "faceList" and header.get("format", "ascii") == "ascii":
        return _ascii_faces(path)
    data = _data(path)
    if isinstance(data, tuple) and len(data) == 2:  # compact: offsets, then all labels
        offsets, labels = (np.asarray(d, dtype=np.int64) for d in data)
        if offsets.ndim != 1 or offsets.size < 1 or offsets[-1] != labels.size:
            raise FoamReadError(path, "face offsets do not fit the labels")
        return np.split(labels, offsets[1:-1])
    if not isinstance(data, list) or not all(isinstance(f, np.ndarray) for f in data):
        raise FoamReadError(path, "not a list of faces")
    return [np.asarray(f, dtype=np.int64) for f in data]


def _ascii_faces(path: Path) -> list[np.ndarray]:
    """An ascii faceList, read here: foamlib parses a list of triangles and quads at numpy
    speed, but one holding a larger polygon (refineMesh's split neighbours) in a time that
    grows with the square of its length (foamlib 1.7.10: a minute for 200 faces; the fast
    path of 1.9.0 still takes triangles and quads only)."""
    raw = path.read_bytes()
    start = raw.find(b"FoamFile")
    body = raw[raw.index(b"}", start) + 1:] if start >= 0 else raw
    body = _COMMENT.sub(b" ", body).replace(b"(", b" ").replace(b")", b" ")
    try:
        tokens = np.array(body.split(), dtype=np.int64)
    except (ValueError, OverflowError):
        raise FoamReadError(path, "not a list of faces") from None
    if tokens.size == 0:
        raise FoamReadError(path, "no list after the header")
    n, sizes = int(tokens[0]), tokens.tolist()
    faces, i = [], 1
    while len(faces) < n and i < len(sizes):
        k = sizes[i]
        faces.append(tokens[i + 1:i + 1 + k])
        i += k + 1
    if len(faces) != n or i != len(sizes):
        raise FoamReadError(path, f"{n} faces stated, the list does not hold them")
    return faces


def read_boundary(path: Path) -> dict[str, Patch]:
    """A polyBoundaryMesh (polyMesh/boundary): name -> Patch, in the file's order."""
    data = _data(path)
    out: dict[str, Patch] = {}
    try:
        for name, entry in data:
            out[name] = Patch(name, str(entry["type"]), int(entry["startFace"]),
                              int(entry["nFaces"]))
    except (TypeError, ValueError, KeyError) as exc:
        raise FoamReadError(path, f"not a list of patches ({exc!r})") from None
    return out


def read_mesh(mesh: Path) -> Mesh:
    """Every file of a polyMesh directory (mesh_dir), checked to fit together."""
    mesh = Path(mesh)
    out = Mesh(read_points(mesh / "points"), read_faces(mesh / "faces"),
               read_labels(mesh / "owner"), read_labels(mesh / "neighbour"),
               read_boundary(mesh / "boundary"))
    n_f, n_own, n_nb = len(out.faces), out.owner.size, out.neighbour.size
    if n_f != n_own or n_nb > n_own:
        raise FoamReadError(mesh, f"faces ({n_f}), owner ({n_own}) and neighbour ({n_nb}) "
                            "do not fit together")
    return out


# components of a volume field's value, by the field's class
_WIDTH = {"volScalarField": 1, "volVectorField": 3, "volSymmTensorField": 6,
          "volSphericalTensorField": 1, "volTensorField": 9}


def read_internal_field(path: Path, ncell: int) -> np.ndarray:
    """A volume field's internalField on ncell cells, uniform or nonuniform: (ncell,) for a
    scalar, (ncell, k) for k components."""
    path = Path(path)
    f = _file(path)
    try:
        header = f.get("FoamFile")
        value = f.get("internalField")
    except FoamFileDecodeError as exc:
        raise FoamReadError(path, f"not a readable OpenFOAM file ({exc})") from None
    header = dict(header) if isinstance(header, FoamFile.SubDict) else {}
    if value is None:
        raise FoamReadError(path, f"no internalField (format {header.get('format')})")
    try:
        val = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise FoamReadError(path, "internalField is neither uniform nor a list") from None
    # foamlib gives a uniform value as a number or one vector, a nonuniform one as a list
    # of them: the field's class tells which (without it: a list is as long as the mesh)
    width = _WIDTH.get(str(header.get("class")))
    if width is not None:
        uniform = val.ndim == (0 if width == 1 else 1)
    else:
        uniform = val.ndim == 0 or (val.ndim == 1 and val.size != ncell
                                    and val.size in (3, 6, 9))
    if uniform:
        return np.tile(val, (ncell, 1)).squeeze()
    if val.ndim not in (1, 2):
        raise FoamReadError(path, "internalField is neither uniform nor a list")
    if val.shape[0] != ncell:
        raise FoamReadError(path, f"{val.shape[0]} values for {ncell} cells")
    return np.ascontiguousarray(val)


def face_geometry(points: np.ndarray, faces: list[np.ndarray]) -> FaceGeometry:
    """Vertex means, centres and area vectors of polygons, by the triangles from each face's
    vertex mean to its edges. The area vector is exact for a planar face; the centre is
    primitiveMesh's (each triangle's centroid weighted by its area)."""
    n = len(faces)
    mean, centre, area = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    sizes = np.fromiter((f.size for f in faces), dtype=np.int64, count=n)
    for k in np.unique(sizes):
        idx = np.flatnonzero(sizes == k)
        v = points[np.stack([faces[i] for i in idx])]  # (m, k, 3)
        c = v.mean(axis=1)
        nxt = np.roll(v, -1, axis=1)
        cross = np.cross(v - c[:, None], nxt - c[:, None])  # (m, k, 3): twice each triangle
        tri_a = 0.5 * np.linalg.norm(cross, axis=2)
        tri_c = (v + nxt + c[:, None]) / 3.0
        mean[idx] = c
        area[idx] = 0.5 * cross.sum(axis=1)
        centre[idx] = (tri_c * tri_a[:, :, None]).sum(axis=1) / tri_a.sum(axis=1)[:, None]
    return FaceGeometry(mean, centre, area)


def cell_centres(owner: np.ndarray, neighbour: np.ndarray, face_centres: np.ndarray,
                 face_areas: np.ndarray, n_cells: int) -> np.ndarray:
    """Each cell's centre as the area-weighted mean of its faces' centres: for a cell
    extruded along z its centroid's z exactly, and a face split into four by a refined
    neighbour weighs as the one face it was."""
    n_nb = neighbour.size
    cc = np.zeros((n_cells, 3))
    cnt = np.zeros(n_cells)
    mag = np.linalg.norm(face_areas, axis=1)
    for cells, fc, w in ((owner, face_centres, mag),
                         (neighbour, face_centres[:n_nb], mag[:n_nb])):
        np.add.at(cc, cells, fc * w[:, None])
        np.add.at(cnt, cells, w)
    return cc / np.maximum(cnt, 1e-300)[:, None]


def patch_face_centres(case: Path, patch: str) -> np.ndarray:
    """Face centres of a patch of the case's mesh, in patch face order (OpenFOAM's
    area-weighted centres)."""
    mesh = read_mesh(mesh_dir(case))
    p = mesh.patches[patch]
    return face_geometry(mesh.points, mesh.faces[p.start:p.start + p.size]).centre

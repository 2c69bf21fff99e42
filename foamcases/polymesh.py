"""A small reader of an ASCII polyMesh: points, faces and patches (for inlet face centres)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

_BODY = re.compile(r"^\s*(\d+)\s*\(", re.M)


def _list_body(path: Path) -> tuple[int, str]:
    text = path.read_text()
    head = text.find("FoamFile")
    start = text.find("}", head) + 1 if head >= 0 else 0
    m = _BODY.search(text, start)
    if m is None:
        raise ValueError(f"{path}: no list found (binary format is not read here)")
    return int(m.group(1)), text[m.end():]


def read_points(mesh_dir: Path) -> np.ndarray:
    n, body = _list_body(Path(mesh_dir) / "points")
    vals = np.array(re.findall(r"\(([^()]*)\)", body)[:n], dtype=object)
    return np.array([v.split() for v in vals], dtype=float)


def read_faces(mesh_dir: Path) -> list[list[int]]:
    n, body = _list_body(Path(mesh_dir) / "faces")
    return [[int(i) for i in f.split()] for f in re.findall(r"\d+\(([^()]*)\)", body)[:n]]


def read_patches(mesh_dir: Path) -> dict[str, tuple[int, int]]:
    """name -> (startFace, nFaces)."""
    text = (Path(mesh_dir) / "boundary").read_text()
    out = {}
    for m in re.finditer(r"(\w+)\s*\{([^}]*)\}", text):
        body = m.group(2)
        nf = re.search(r"nFaces\s+(\d+);", body)
        sf = re.search(r"startFace\s+(\d+);", body)
        if nf and sf:
            out[m.group(1)] = (int(sf.group(1)), int(nf.group(1)))
    return out


def patch_face_centres(case: Path, patch: str) -> np.ndarray:
    """Face centres of a patch, in patch face order (area-weighted over a triangle fan, as
    OpenFOAM computes them)."""
    mesh_dir = Path(case) / "constant/polyMesh"
    pts = read_points(mesh_dir)
    faces = read_faces(mesh_dir)
    start, n = read_patches(mesh_dir)[patch]
    out = np.empty((n, 3))
    for i, f in enumerate(faces[start:start + n]):
        p = pts[f]
        c0 = p.mean(axis=0)
        a = np.roll(p, -1, axis=0)
        tri_c = (p + a + c0) / 3.0
        tri_a = 0.5 * np.linalg.norm(np.cross(p - c0, a - c0), axis=1)
        out[i] = (tri_c * tri_a[:, None]).sum(axis=0) / tri_a.sum()
    return out

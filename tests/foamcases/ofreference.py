"""Independent Python re-implementation of the OpenFOAM v1912 operations the LES models use.

Reads an ascii polyMesh (points, faces, owner, neighbour, boundary) and written volume fields,
and recomputes what libengineLESModels computes, with the same discrete operators:

* face centres/areas and cell centres/volumes as primitiveMesh (triangle-fan decomposition
  about the face point average; pyramid decomposition about the face-centre average);
* linear interpolation weights as surfaceInterpolation (distance ratio along the face normal);
* ``simpleFilter``: surfaceSum(magSf * interpolate(f)) / surfaceSum(magSf), with boundary-face
  values taken from the written boundary field (or the function of it, for derived fields);
* ``Gauss linear`` gradient with gaussGrad's boundary correction
  (grad_b = grad_P + n (snGrad - n . grad_P), snGrad = deltaCoeff (f_b - f_P));
* ``cubeRootVol`` delta.

A volume field is a :class:`Vol`: internal (cell) values and boundary-face values, like a
GeometricField with calculated patches, so derived fields are evaluated on both parts.
It depends on numpy only and shares no code with the C++ library.
"""

from __future__ import annotations

import gzip
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
SMALL = 1.0e-15  # OpenFOAM's SMALL for double precision
VSMALL = 1.0e-300

# ---------------------------------------------------------------------------------------------
# Reading OpenFOAM ascii files


def read_text(path: Path) -> str:
    """File contents without comments and without the FoamFile header."""
    if not path.exists() and path.with_name(path.name + ".gz").exists():
        text = gzip.open(path.with_name(path.name + ".gz"), "rt").read()
    else:
        text = path.read_text()
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    match = re.search(r"\bFoamFile\s*\{", text)
    if match:
        end = text.index("}", match.end())
        text = text[:match.start()] + text[end + 1 :]
    return text


def _matching(text: str, start: int, open_: str = "(", close: str = ")") -> int:
    """Index of the bracket closing the one at text[start]."""
    depth = 0
    for i in range(start, len(text)):
        c = text[i]
        if c == open_:
            depth += 1
        elif c == close:
            depth -= 1
            if depth == 0:
                return i
    raise ValueError("unbalanced brackets")


def _numbers(text: str) -> Array:
    return np.array(text.replace("(", " ").replace(")", " ").split(), dtype=float)


def _counted_list(text: str, pos: int = 0) -> tuple[str, int]:
    """Contents of the first 'N ( ... )' list at or after pos, and the index past it."""
    match = re.compile(r"(\d+)\s*\(").search(text, pos)
    if match is None:
        raise ValueError("no list found")
    open_at = match.end() - 1
    close_at = _matching(text, open_at)
    return text[open_at + 1 : close_at], close_at + 1


def read_points(path: Path) -> Array:
    body, _ = _counted_list(read_text(path))
    return _numbers(body).reshape(-1, 3)


def read_labels(path: Path) -> NDArray[np.int64]:
    body, _ = _counted_list(read_text(path))
    return np.array(body.split(), dtype=np.int64)


def read_faces(path: Path) -> list[NDArray[np.int64]]:
    body, _ = _counted_list(read_text(path))
    return [np.array(m.group(2).split(), dtype=np.int64)
            for m in re.finditer(r"(\d+)\s*\(([^)]*)\)", body)]


@dataclass(frozen=True)
class Patch:
    name: str
    type: str
    start: int  # first face
    size: int


def read_boundary(path: Path) -> list[Patch]:
    body, _ = _counted_list(read_text(path))
    patches = []
    for match in re.finditer(r"([^\s{}]+)\s*\{([^}]*)\}", body):
        entries = dict(re.findall(r"(\w+)\s+([^;]+);", match.group(2)))
        patches.append(
            Patch(
                name=match.group(1),
                type=entries["type"].strip(),
                start=int(entries["startFace"]),
                size=int(entries["nFaces"]),
            )
        )
    return patches


def _parse_value(spec: str, n: int, ncomp: int) -> Array:
    """'uniform X' or 'nonuniform List<T> N(...)' as an (n,) or (n, ncomp) array."""
    spec = spec.strip()
    if spec.startswith("uniform"):
        vals = _numbers(spec[len("uniform") :])
        out = np.tile(vals, (n, 1))
    elif spec.startswith("nonuniform"):
        rest = spec[len("nonuniform") :]
        compact = re.match(r"\s*List<\w+>\s*(\d+)\s*\{([^}]*)\}", rest)
        if compact:  # a list of identical values, 'N{value}'
            out = np.tile(_numbers(compact.group(2)), (n, 1))
        else:
            body, _ = _counted_list(rest)
            out = _numbers(body).reshape(-1, ncomp)
    else:
        raise ValueError(f"cannot parse field value {spec[:40]!r}")
    if out.shape[0] != n:
        raise ValueError(f"expected {n} values, got {out.shape[0]}")
    return out[:, 0] if ncomp == 1 else out


# ---------------------------------------------------------------------------------------------
# Mesh and its geometry


@dataclass
class Mesh:
    points: Array
    faces: list[NDArray[np.int64]]
    owner: NDArray[np.int64]
    neighbour: NDArray[np.int64]
    patches: list[Patch]
    n_cells: int = 0
    Cf: Array = field(init=False)
    Sf: Array = field(init=False)
    magSf: Array = field(init=False)
    C: Array = field(init=False)
    V: Array = field(init=False)
    weights: Array = field(init=False)  # internal faces, owner-side weight
    nf_b: Array = field(init=False)  # boundary unit normals
    delta_coeffs_b: Array = field(init=False)  # 1/|patch-normal distance|

    def __post_init__(self) -> None:
        self.n_cells = int(max(self.owner.max(), self.neighbour.max(initial=-1)) + 1)
        self._face_geometry()
        self._cell_geometry()
        # 'empty' patches (2-D cases) have no finite-volume faces: they take no part in the
        # filters and gradients (their geometry still counts in the cell volumes above).
        for patch in self.patches:
            if patch.type == "empty":
                self.Sf[patch.start : patch.start + patch.size] = 0.0
                self.magSf[patch.start : patch.start + patch.size] = 0.0
        self._interpolation()

    @property
    def n_internal(self) -> int:
        return len(self.neighbour)

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    @property
    def owner_b(self) -> NDArray[np.int64]:
        return self.owner[self.n_internal :]

    def patch_slice(self, patch: Patch) -> slice:
        """The patch's faces as a slice into boundary-face arrays."""
        return slice(patch.start - self.n_internal, patch.start - self.n_internal + patch.size)

    def _face_geometry(self) -> None:
        # primitiveMesh::makeFaceCentresAndAreas, vectorised per face size
        nf = self.n_faces
        self.Cf = np.zeros((nf, 3))
        self.Sf = np.zeros((nf, 3))
        sizes = np.array([len(f) for f in self.faces])
        for n in np.unique(sizes):
            idx = np.nonzero(sizes == n)[0]
            pts = self.points[np.stack([self.faces[i] for i in idx])]  # (m, n, 3)
            if n == 3:
                self.Cf[idx] = pts.sum(axis=1) / 3.0
                self.Sf[idx] = 0.5 * np.cross(pts[:, 1] - pts[:, 0], pts[:, 2] - pts[:, 0])
                continue
            centre = pts.sum(axis=1) / n
            nxt = np.roll(pts, -1, axis=1)
            c = pts + nxt + centre[:, None, :]
            nvec = np.cross(nxt - pts, centre[:, None, :] - pts)
            a = np.linalg.norm(nvec, axis=2)
            sum_n = nvec.sum(axis=1)
            sum_a = a.sum(axis=1)
            sum_ac = (a[:, :, None] * c).sum(axis=1)
            self.Cf[idx] = (1.0 / 3.0) * sum_ac / sum_a[:, None]
            self.Sf[idx] = 0.5 * sum_n
        self.magSf = np.linalg.norm(self.Sf, axis=1)

    def _cell_geometry(self) -> None:
        # primitiveMesh::makeCellCentresAndVols
        nc, ni = self.n_cells, self.n_internal
        own, nei = self.owner, self.neighbour
        c_est = np.zeros((nc, 3))
        n_faces = np.zeros(nc)
        np.add.at(c_est, own, self.Cf)
        np.add.at(n_faces, own, 1.0)
        np.add.at(c_est, nei, self.Cf[:ni])
        np.add.at(n_faces, nei, 1.0)
        c_est /= n_faces[:, None]
        ctrs = np.zeros((nc, 3))
        vols = np.zeros(nc)
        pyr = np.einsum("ij,ij->i", self.Sf, self.Cf - c_est[own])
        pc = 0.75 * self.Cf + 0.25 * c_est[own]
        np.add.at(ctrs, own, pyr[:, None] * pc)
        np.add.at(vols, own, pyr)
        pyr = np.einsum("ij,ij->i", self.Sf[:ni], c_est[nei] - self.Cf[:ni])
        pc = 0.75 * self.Cf[:ni] + 0.25 * c_est[nei]
        np.add.at(ctrs, nei, pyr[:, None] * pc)
        np.add.at(vols, nei, pyr)
        self.C = ctrs / vols[:, None]
        self.V = vols / 3.0

    def _interpolation(self) -> None:
        # surfaceInterpolation::makeWeights and the boundary deltaCoeffs
        ni = self.n_internal
        own, nei = self.owner[:ni], self.neighbour
        sf = self.Sf[:ni]
        d_own = np.abs(np.einsum("ij,ij->i", sf, self.Cf[:ni] - self.C[own]))
        d_nei = np.abs(np.einsum("ij,ij->i", sf, self.C[nei] - self.Cf[:ni]))
        self.weights = d_nei / (d_own + d_nei)
        mag_b = np.where(self.magSf[ni:] > 0.0, self.magSf[ni:], 1.0)
        self.nf_b = self.Sf[ni:] / mag_b[:, None]
        dist = np.einsum("ij,ij->i", self.nf_b, self.Cf[ni:] - self.C[self.owner_b])
        self.delta_coeffs_b = np.divide(1.0, np.abs(dist), out=np.zeros_like(dist),
                                        where=dist != 0.0)


def read_mesh(case: Path) -> Mesh:
    poly = case / "constant" / "polyMesh"
    return Mesh(
        points=read_points(poly / "points"),
        faces=read_faces(poly / "faces"),
        owner=read_labels(poly / "owner"),
        neighbour=read_labels(poly / "neighbour"),
        patches=read_boundary(poly / "boundary"),
    )


# ---------------------------------------------------------------------------------------------
# Volume fields and the operators


@dataclass
class Vol:
    """Cell values (n_cells, ...) and boundary-face values (n_boundary_faces, ...)."""

    i: Array
    b: Array


def apply(fn: Callable[..., Array], *fields: Vol) -> Vol:
    """A pointwise function on internal and boundary values (a 'calculated' result)."""
    return Vol(fn(*(f.i for f in fields)), fn(*(f.b for f in fields)))


def read_vol(case: Path, time: str, name: str, mesh: Mesh) -> Vol:
    """A written volScalarField / volVectorField with its boundary values.

    Patches that write no value (zeroGradient) take the patch-internal values, which is what
    OpenFOAM's evaluate() left on them; noSlip without a value is zero.
    """
    text = read_text(case / time / name)
    cls = re.search(r"class\s+(\w+);", read_header(case / time / name))
    ncomp = {"volScalarField": 1, "volVectorField": 3}[cls.group(1) if cls else "volScalarField"]
    m = re.search(r"internalField\s+", text)
    if m is None:
        raise ValueError(f"no internalField in {name}")
    spec_end = _value_end(text, m.end())
    internal = _parse_value(text[m.end() : spec_end], mesh.n_cells, ncomp)
    nb = mesh.n_faces - mesh.n_internal
    boundary = np.zeros((nb, ncomp)) if ncomp > 1 else np.zeros(nb)
    bstart = text.index("{", text.index("boundaryField"))
    bbody = text[bstart + 1 : _matching(text, bstart, "{", "}")]
    patch_dicts = _patch_entries(bbody)
    for patch in mesh.patches:
        sl = mesh.patch_slice(patch)
        entry = patch_dicts.get(patch.name)
        if entry is None:
            raise ValueError(f"patch {patch.name} missing in {name}")
        vm = re.search(r"\bvalue\s+", entry)
        ptype = re.search(r"\btype\s+(\w+)\s*;", entry)
        if vm is not None:
            boundary[sl] = _parse_value(entry[vm.end() : _value_end(entry, vm.end())],
                                        patch.size, ncomp)
        elif ptype is not None and ptype.group(1) == "noSlip":
            boundary[sl] = 0.0
        else:
            boundary[sl] = internal[mesh.owner_b[sl]]
    return Vol(internal, boundary)


def read_header(path: Path) -> str:
    text = path.read_text() if path.exists() else gzip.open(str(path) + ".gz", "rt").read()
    m = re.search(r"FoamFile\s*\{([^}]*)\}", text)
    return m.group(1) if m else ""


def _value_end(text: str, pos: int) -> int:
    """Index of the ';' ending the value that starts at pos (skipping bracketed lists)."""
    depth = 0
    for i in range(pos, len(text)):
        c = text[i]
        if c in "({":
            depth += 1
        elif c in ")}":
            depth -= 1
        elif c == ";" and depth == 0:
            return i
    raise ValueError("unterminated value")


def _patch_entries(body: str) -> dict[str, str]:
    out: dict[str, str] = {}
    pos = 0
    pat = re.compile(r"\"?([^\s{}\";]+)\"?\s*\{")
    while True:
        m = pat.search(body, pos)
        if m is None:
            return out
        end = _matching(body, m.end() - 1, "{", "}")
        out[m.group(1)] = body[m.end() : end]
        pos = end + 1


def interpolate(mesh: Mesh, f: Vol) -> Array:
    """Linear face values (all faces); boundary faces carry the boundary values."""
    ni = mesh.n_internal
    w = mesh.weights.reshape((-1,) + (1,) * (f.i.ndim - 1))
    fi = w * f.i[mesh.owner[:ni]] + (1.0 - w) * f.i[mesh.neighbour]
    return np.concatenate([fi, f.b], axis=0)


def surface_sum(mesh: Mesh, face_values: Array) -> Array:
    ni = mesh.n_internal
    out = np.zeros((mesh.n_cells,) + face_values.shape[1:])
    np.add.at(out, mesh.owner, face_values)
    np.add.at(out, mesh.neighbour, face_values[:ni])
    return out


def simple_filter(mesh: Mesh, f: Vol) -> Vol:
    """OpenFOAM's simpleFilter; the result's boundary is extrapolated like fvc::surfaceSum's."""
    msf = mesh.magSf.reshape((-1,) + (1,) * (f.i.ndim - 1))
    num = surface_sum(mesh, msf * interpolate(mesh, f))
    den = surface_sum(mesh, mesh.magSf).reshape((-1,) + (1,) * (f.i.ndim - 1))
    filtered = num / den
    return Vol(filtered, filtered[mesh.owner_b])


def grad(mesh: Mesh, f: Vol) -> Vol:
    """Gauss linear gradient, G_ij = d f_j / d x_i (OpenFOAM's convention)."""
    ff = interpolate(mesh, f)
    if f.i.ndim == 1:
        flux = mesh.Sf * ff[:, None]
    else:
        flux = mesh.Sf[:, :, None] * ff[:, None, :]
    ni = mesh.n_internal
    acc = np.zeros((mesh.n_cells,) + flux.shape[1:])
    np.add.at(acc, mesh.owner, flux)
    np.subtract.at(acc, mesh.neighbour, flux[:ni])
    gi = acc / mesh.V.reshape((-1,) + (1,) * (flux.ndim - 1))
    # gaussGrad::correctBoundaryConditions
    gb = gi[mesh.owner_b].copy()
    n = mesh.nf_b
    sn = mesh.delta_coeffs_b.reshape((-1,) + (1,) * (f.i.ndim - 1)) * (
        f.b - f.i[mesh.owner_b]
    )
    if f.i.ndim == 1:
        gb += n * (sn - np.einsum("fi,fi->f", n, gb))[:, None]
    else:
        gb += n[:, :, None] * (sn - np.einsum("fi,fij->fj", n, gb))[:, None, :]
    return Vol(gi, gb)


def symm(t: Array) -> Array:
    return 0.5 * (t + np.swapaxes(t, -1, -2))


def dev(t: Array) -> Array:
    tr = np.trace(t, axis1=-2, axis2=-1)
    return t - (tr / 3.0)[..., None, None] * np.eye(3)


def ddot(a: Array, b: Array) -> Array:
    """Double inner product a && b."""
    return np.einsum("...ij,...ij->...", a, b)


def outer(u: Array, v: Array) -> Array:
    return u[..., :, None] * v[..., None, :]


def cube_root_vol_delta(mesh: Mesh, coeff: float = 1.0) -> Array:
    return coeff * np.cbrt(mesh.V)


def domain_mean(mesh: Mesh, x: Array) -> float:
    """Volume-weighted mean over all cells."""
    return float(np.sum(mesh.V * x) / np.sum(mesh.V))


def vorticity(grad_u: Array) -> Array:
    """curl U from G_ij = d U_j / d x_i."""
    g = grad_u
    return np.stack(
        [g[..., 1, 2] - g[..., 2, 1], g[..., 2, 0] - g[..., 0, 2], g[..., 0, 1] - g[..., 1, 0]],
        axis=-1,
    )


# ---------------------------------------------------------------------------------------------
# The models' outputs


@dataclass(frozen=True)
class DoemCoefficient:
    LM: float  # <L && M>
    MM: float  # <M && M>
    Ck: float  # max(LM/MM, 0)


def doem_ck(
    mesh: Mesh, U: Vol, k: Vol, delta_coeff: float = 1.0, filter_ratio: float = 2.0
) -> DoemCoefficient:
    """dynamicGlobalKEqn's Ck from U and k, simple test filter, volume-weighted means."""

    def F(f: Vol) -> Vol:
        return simple_filter(mesh, f)

    delta = cube_root_vol_delta(mesh, delta_coeff)
    D = apply(lambda g: dev(symm(g)), grad(mesh, U))
    LL = dev(F(apply(lambda u: outer(u, u), U)).i - outer(F(U).i, F(U).i))
    KK = np.maximum(0.5 * (F(apply(lambda u: np.sum(u * u, axis=-1), U)).i
                           - np.sum(F(U).i ** 2, axis=-1)), SMALL)
    sqrtk_D = apply(lambda kk, d: np.sqrt(kk)[:, None, None] * d, k, D)
    MM = 2.0 * delta[:, None, None] * (
        F(sqrtk_D).i - filter_ratio * np.sqrt(KK + F(k).i)[:, None, None] * F(D).i
    )
    lm = domain_mean(mesh, ddot(LL, MM))
    mm = domain_mean(mesh, ddot(MM, MM))
    return DoemCoefficient(LM=lm, MM=mm, Ck=max(lm / mm, 0.0) if mm > VSMALL else float("nan"))


def msm_nut(mesh: Mesh, U: Vol, Cm: float = 0.06, alpha: float = 0.5,
            delta_coeff: float = 1.0) -> Array:
    """mixedScale's nut in the cells: Cm |curl U|^alpha kt^((1-alpha)/2) Delta^(1+alpha)."""
    kt = 0.5 * np.sum((U.i - simple_filter(mesh, U).i) ** 2, axis=-1)
    omega = np.linalg.norm(vorticity(grad(mesh, U).i), axis=-1)
    delta = cube_root_vol_delta(mesh, delta_coeff)
    return Cm * omega**alpha * kt ** (0.5 * (1.0 - alpha)) * delta ** (1.0 + alpha)

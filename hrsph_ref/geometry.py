"""Solid geometry for Brinkman penalisation: STL surfaces, signed distances, masks.

Conventions: the signed distance is negative inside the solid and positive in the fluid; the
mask chi is 1 in the solid and 0 in the fluid. A 2-D case takes the section of an extruded
STL with the plane z = 0 (a set of closed polygons) and measures distances to its segments.
The STL's resolution is independent of the mesh's: distances are exact to the triangles.

STL files are read and written with numpy-stl (binary and ASCII are detected by the reader).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
MASKS = ("heaviside", "smooth")
# Points are processed in chunks so that points x triangles temporaries stay near 50 MB.
_CHUNK_ELEMENTS = 2_000_000


class GeometryError(ValueError):
    """A geometry the penalisation cannot use (message says why)."""


# ----------------------------------------------------------------------------- STL files


def read_stl(path: str | Path) -> Array:
    """Triangles (T, 3, 3) of an STL file (binary or ASCII), refused if missing or empty."""
    from stl import mesh as stl_mesh  # numpy-stl

    path = Path(path)
    if not path.is_file():
        raise GeometryError(f"stl = {str(path)!r}: no such file")
    try:
        m = stl_mesh.Mesh.from_file(str(path))
    except Exception as err:  # numpy-stl raises several types for unreadable files
        raise GeometryError(f"stl = {str(path)!r} is not a readable STL file: {err}") from err
    tri = np.asarray(m.vectors, dtype=np.float64)
    if tri.shape[0] == 0:
        raise GeometryError(f"stl = {str(path)!r} is empty (no triangles)")
    if not np.isfinite(tri).all():
        raise GeometryError(f"stl = {str(path)!r} has non-finite vertex coordinates")
    return tri


def write_stl(path: str | Path, triangles: ArrayLike, ascii: bool = False) -> Path:
    """Write triangles (T, 3, 3) as an STL file (binary by default)."""
    from stl import Mode
    from stl import mesh as stl_mesh

    tri = np.asarray(triangles, dtype=np.float64)
    m = stl_mesh.Mesh(np.zeros(tri.shape[0], dtype=stl_mesh.Mesh.dtype))
    m.vectors[:] = tri
    m.update_normals()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    m.save(str(path), mode=Mode.ASCII if ascii else Mode.BINARY)
    return path


def _vertex_ids(points: Array, scale: float) -> NDArray[np.int64]:
    """Ids of coincident vertices (to a tolerance of 1e-9 of the geometry's size)."""
    key = np.round(points / (1e-9 * scale)).astype(np.int64)
    return np.unique(key, axis=0, return_inverse=True)[1].reshape(-1)


def check_closed(triangles: Array, name: str = "stl") -> None:
    """Refuse a surface that is not closed: every edge must be shared by exactly 2 triangles."""
    tri = np.asarray(triangles, dtype=np.float64)
    if tri.ndim != 3 or tri.shape[1:] != (3, 3) or tri.shape[0] == 0:
        raise GeometryError(f"{name}: no triangles (expected an array of shape (T, 3, 3))")
    scale = float(np.ptp(tri.reshape(-1, 3), axis=0).max()) or 1.0
    ids = _vertex_ids(tri.reshape(-1, 3), scale).reshape(-1, 3)
    edges = np.sort(np.concatenate([ids[:, [0, 1]], ids[:, [1, 2]], ids[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    bad = int((counts != 2).sum())
    if bad:
        raise GeometryError(
            f"{name} is not a closed surface: {bad} edge(s) are not shared by exactly two "
            "triangles (a solid needs a watertight surface to have an inside)"
        )


# ----------------------------------------------------------------------------- generators


def extrude_polygon(poly: ArrayLike, z0: float = -1.0, z1: float = 1.0) -> Array:
    """Closed triangulated prism of a simple counter-clockwise polygon (P, 2), convex or star-
    shaped about its centroid (caps are fans from the centroid), between z0 and z1."""
    p = np.asarray(poly, dtype=np.float64)
    c = p.mean(axis=0)
    q = np.roll(p, -1, axis=0)
    lo = lambda a: np.column_stack([a, np.full(len(a), z0)])  # noqa: E731
    hi = lambda a: np.column_stack([a, np.full(len(a), z1)])  # noqa: E731
    cl, ch = np.array([*c, z0]), np.array([*c, z1])
    n = len(p)
    sides1 = np.stack([lo(p), lo(q), hi(q)], axis=1)
    sides2 = np.stack([lo(p), hi(q), hi(p)], axis=1)
    bottom = np.stack([np.tile(cl, (n, 1)), lo(q), lo(p)], axis=1)
    top = np.stack([np.tile(ch, (n, 1)), hi(p), hi(q)], axis=1)
    return np.concatenate([sides1, sides2, bottom, top])


def cylinder_triangles(
    centre: tuple[float, float], radius: float, segments: int = 256, z0: float = -1.0,
    z1: float = 1.0,
) -> Array:
    """Circular cylinder along z: the 2-D section is a regular polygon of ``segments`` sides,
    inscribed so that its area equals the circle's (the mean radius error is then second
    order: with 256 sides the vertex radius is 1.00003 radius)."""
    th = 2.0 * math.pi * np.arange(segments) / segments
    r = radius * math.sqrt(2.0 * math.pi / (segments * math.sin(2.0 * math.pi / segments)))
    poly = np.column_stack([centre[0] + r * np.cos(th), centre[1] + r * np.sin(th)])
    return extrude_polygon(poly, z0, z1)


def box_triangles(lo: ArrayLike, hi: ArrayLike) -> Array:
    """Axis-aligned box [lo, hi] in 3-D (12 triangles, outward normals)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[lo[0] if i & 1 == 0 else hi[0], lo[1] if i & 2 == 0 else hi[1],
                   lo[2] if i & 4 == 0 else hi[2]] for i in range(8)])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = []
    for a, b, c, d in quads:
        tris += [(a, b, c), (a, c, d)]
    return v[np.array(tris)]


def rectangle_triangles(lo: tuple[float, float], hi: tuple[float, float], z0: float = -1.0,
                        z1: float = 1.0) -> Array:
    """Extruded rectangle [lo, hi] (a 2-D box wall or lid)."""
    return box_triangles((lo[0], lo[1], z0), (hi[0], hi[1], z1))


def sphere_triangles(radius: float = 1.0, subdivisions: int = 3) -> Array:
    """Icosphere: an icosahedron subdivided ``subdivisions`` times, vertices on the sphere."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
             (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    tri = np.array(verts, float)[np.array(faces)]
    for _ in range(subdivisions):
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tri = np.concatenate([np.stack(s, axis=1) for s in
                              ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    tri /= np.linalg.norm(tri, axis=2, keepdims=True)
    return radius * tri


# ----------------------------------------------------------------------------- 3-D distance


def _closest_on_triangles(p: Array, a: Array, b: Array, c: Array) -> Array:
    """Closest points (N, T, 3) of points p (N, 1, 3) on triangles a, b, c (1, T, 3)
    (Ericson, Real-Time Collision Detection, 5.1.5, by Voronoi regions, vectorised)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(-1), (ac * ap).sum(-1)
    bp = p - b
    d3, d4 = (ab * bp).sum(-1), (ac * bp).sum(-1)
    cp = p - c
    d5, d6 = (ab * cp).sum(-1), (ac * cp).sum(-1)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    denom = va + vb + vc
    with np.errstate(divide="ignore", invalid="ignore"):
        v = vb / denom
        w = vc / denom
        out = a + ab * v[..., None] + ac * w[..., None]  # interior of the face
        # edges
        t_ab = d1 / (d1 - d3)
        e_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        out = np.where(e_ab[..., None], a + t_ab[..., None] * ab, out)
        t_ac = d2 / (d2 - d6)
        e_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        out = np.where(e_ac[..., None], a + t_ac[..., None] * ac, out)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        e_bc = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
        out = np.where(e_bc[..., None], b + t_bc[..., None] * (c - b), out)
    # vertices last (they take precedence)
    out = np.where(((d1 <= 0) & (d2 <= 0))[..., None], a, out)
    out = np.where(((d3 >= 0) & (d4 <= d3))[..., None], b, out)
    out = np.where(((d6 >= 0) & (d5 <= d6))[..., None], c, out)
    return out


def _winding_number(p: Array, a: Array, b: Array, c: Array) -> Array:
    """Generalised winding number (N,) of points p (N, 1, 3) about the closed surface
    (van Oosterom & Strackee solid angles): 1 inside, 0 outside, for either orientation's
    absolute value."""
    ra, rb, rc = a - p, b - p, c - p
    la, lb, lc = (np.linalg.norm(r, axis=-1) for r in (ra, rb, rc))
    num = (ra * np.cross(rb, rc)).sum(-1)
    den = (la * lb * lc + (ra * rb).sum(-1) * lc + (rb * rc).sum(-1) * la
           + (rc * ra).sum(-1) * lb)
    return np.abs(np.arctan2(num, den).sum(axis=1) / (2.0 * math.pi))


def signed_distance_3d(points: ArrayLike, triangles: ArrayLike) -> Array:
    """Signed distance (N,) from points (N, 3) to a closed triangulated surface, negative
    inside. The sign comes from the winding number, so it needs no consistent orientation."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    tri = np.asarray(triangles, dtype=np.float64)
    check_closed(tri)
    a, b, c = (tri[None, :, k, :] for k in range(3))
    out = np.empty(len(pts))
    step = max(1, _CHUNK_ELEMENTS // (3 * len(tri)))
    for s in range(0, len(pts), step):
        p = pts[s:s + step, None, :]
        q = _closest_on_triangles(p, a, b, c)
        d = np.sqrt(((q - p) ** 2).sum(-1).min(axis=1))
        inside = _winding_number(p, a, b, c) > 0.5
        out[s:s + step] = np.where(inside, -d, d)
    return out


# ----------------------------------------------------------------------------- 2-D section


def section_z(triangles: ArrayLike, z: float = 0.0, name: str = "stl") -> Array:
    """Segments (S, 2, 2) of the section of a closed surface with the plane z (for a 2-D case,
    the section of an extruded STL). Refused if the plane misses the surface or the section is
    not made of closed loops."""
    tri = np.asarray(triangles, dtype=np.float64)
    check_closed(tri, name)
    # A vertex exactly on the plane counts as above it, so each crossing edge is cut once.
    above = tri[:, :, 2] >= z
    n_above = above.sum(axis=1)
    cut = (n_above == 1) | (n_above == 2)
    if not cut.any():
        zmin, zmax = tri[:, :, 2].min(), tri[:, :, 2].max()
        raise GeometryError(
            f"{name}: the plane z = {z:g} does not cut the surface (its z range is "
            f"[{zmin:g}, {zmax:g}]); a 2-D case needs an STL extruded across z = {z:g}"
        )
    t = tri[cut]
    ab = above[cut]
    segs = []
    for i, j in ((0, 1), (1, 2), (2, 0)):
        crosses = ab[:, i] != ab[:, j]
        pi, pj = t[:, i], t[:, j]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (z - pi[:, 2]) / (pj[:, 2] - pi[:, 2])
            pt = pi[:, :2] + s[:, None] * (pj[:, :2] - pi[:, :2])
        segs.append(np.where(crosses[:, None], pt, np.nan))
    pts = np.stack(segs, axis=1)  # (S, 3, 2), exactly two finite per triangle
    ok = np.isfinite(pts[:, :, 0])
    seg = pts[ok].reshape(-1, 2, 2)
    length = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    seg = seg[length > 0.0]
    scale = float(np.ptp(seg.reshape(-1, 2), axis=0).max()) or 1.0
    ids = _vertex_ids(seg.reshape(-1, 2), scale)
    counts = np.bincount(ids)
    if (counts % 2).any():
        raise GeometryError(f"{name}: the section with z = {z:g} is not made of closed loops")
    return seg


def signed_distance_2d(points: ArrayLike, segments: ArrayLike) -> Array:
    """Signed distance (N,) from points (N, 2) to closed polygons given as segments (S, 2, 2),
    negative inside. Inside by the crossing number of a ray in +x (even-odd rule, half-open
    in y so a ray through a vertex counts once), so the segments need no orientation."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    seg = np.asarray(segments, dtype=np.float64)
    a, b = seg[None, :, 0, :], seg[None, :, 1, :]
    ab = b - a
    l2 = (ab * ab).sum(-1)
    out = np.empty(len(pts))
    step = max(1, _CHUNK_ELEMENTS // (2 * len(seg)))
    for s in range(0, len(pts), step):
        p = pts[s:s + step, None, :]
        ap = p - a
        tt = np.clip((ap * ab).sum(-1) / l2, 0.0, 1.0)
        d2 = ((ap - tt[..., None] * ab) ** 2).sum(-1).min(axis=1)
        ya, yb, py = a[..., 1], b[..., 1], p[..., 1]
        straddle = (ya <= py) != (yb <= py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = a[..., 0] + (py - ya) / (yb - ya) * ab[..., 0]
        inside = (straddle & (xc > p[..., 0])).sum(axis=1) % 2 == 1
        out[s:s + step] = np.where(inside, -np.sqrt(d2), np.sqrt(d2))
    return out


def signed_distance_periodic_2d(
    nodes: Array, segments: Array, length: float, cutoff: float | None = None
) -> Array:
    """Signed distance on a periodic square of side ``length``: the body and its 8 nearest
    images (a body crossing the periodic edge, such as a wall, is seen whole from every node).
    nodes: (2, N). With ``cutoff``, only points within ``cutoff`` of an image's bounding box
    are measured exactly; farther points get their (smaller) distance to the box, with the
    right sign (outside), which is all a mask needs and saves most of the work."""
    pts = np.asarray(nodes, dtype=np.float64).T
    seg = np.asarray(segments, dtype=np.float64)
    lo, hi = seg.reshape(-1, 2).min(axis=0), seg.reshape(-1, 2).max(axis=0)
    dist = np.full(len(pts), np.inf)
    inside = np.zeros(len(pts), dtype=bool)
    for sx in (-1, 0, 1):
        for sy in (-1, 0, 1):
            q = pts - length * np.array([sx, sy])
            box = np.sqrt((np.maximum(0.0, np.maximum(lo - q, q - hi)) ** 2).sum(axis=1))
            near = np.ones(len(q), bool) if cutoff is None else box <= cutoff
            d = np.abs(box)
            if near.any():
                dn = signed_distance_2d(q[near], seg)
                d[near] = np.abs(dn)
                inside[np.flatnonzero(near)[dn < 0.0]] = True
            dist = np.minimum(dist, d)
    return np.where(inside, -dist, dist)


# ----------------------------------------------------------------------------- masks


def check_mask(mask: str) -> str:
    if mask not in MASKS:
        raise ValueError(f"mask = {mask!r} is not known; allowed: {', '.join(MASKS)}")
    return mask


def check_band(band: float) -> float:
    if isinstance(band, bool) or not isinstance(band, int | float) or not (
        math.isfinite(band) and 0.0 < band <= 20.0
    ):
        raise ValueError(f"band = {band!r} is out of range: the mask band in cells, (0, 20]")
    return float(band)


def smooth_step(s: ArrayLike) -> Array:
    """1 at s <= 0, 0 at s >= 1: quadratic over the first and last quarters, linear between
    (C1; slope -4/3 in the middle, value 5/6 at s = 1/4, 1/2 at s = 1/2)."""
    s = np.clip(np.asarray(s, dtype=np.float64), 0.0, 1.0)
    g = np.where(s < 0.25, (8.0 / 3.0) * s * s,
                 np.where(s <= 0.75, 1.0 / 6.0 + (4.0 / 3.0) * (s - 0.25),
                          1.0 - (8.0 / 3.0) * (1.0 - s) ** 2))
    return 1.0 - g


def mask_from_distance(sd: ArrayLike, kind: str, h: float, band: float = 4.0) -> Array:
    """chi of the signed distance sd (negative in the solid). Heaviside: 1 inside, 0 outside,
    1/2 on the surface. Smooth: the polynomial step over ``band`` cells centred on the
    surface (chi = 1/2 there, so the two masks put the wall at the same place)."""
    sd = np.asarray(sd, dtype=np.float64)
    if check_mask(kind) == "heaviside":
        return np.where(sd < 0.0, 1.0, np.where(sd > 0.0, 0.0, 0.5))
    w = check_band(band) * h
    return smooth_step((sd + 0.5 * w) / w)


def combine(chis: list[Array], velocities: list[ArrayLike], dim: int) -> tuple[Array, Array]:
    """One mask and one solid velocity field from several solids, each with its own U_o:
    chi = min(1, sum chi_i) and U_o = sum chi_i U_i / sum chi_i where any chi_i > 0."""
    total = np.sum(chis, axis=0)
    u_o = np.zeros((dim, *total.shape))
    for c, v in zip(chis, velocities, strict=True):
        u_o += c[None] * np.asarray(v, dtype=np.float64).reshape((dim,) + (1,) * total.ndim)
    with np.errstate(invalid="ignore", divide="ignore"):
        u_o = np.where(total[None] > 0, u_o / total[None], 0.0)
    return np.minimum(total, 1.0), u_o


def solid_mask_2d(
    triangles: Array, nodes: Array, length: float, h: float, kind: str, band: float = 4.0,
    name: str = "stl",
) -> tuple[Array, Array]:
    """(chi, signed distance) on the nodes (2, N) of a periodic square for an extruded STL;
    refused if the body covers no node or every node."""
    seg = section_z(triangles, 0.0, name)
    # Exact distances only where the mask is not yet 0 or 1 (plus a margin of 2 cells).
    sd = signed_distance_periodic_2d(nodes, seg, length, cutoff=(band + 2.0) * h)
    chi = mask_from_distance(sd, kind, h, band)
    lo, hi = seg.reshape(-1, 2).min(axis=0), seg.reshape(-1, 2).max(axis=0)
    if not (chi > 0).any():
        raise GeometryError(
            f"{name} does not overlap the domain [0, {length:g}]^2: its section spans "
            f"x [{lo[0]:g}, {hi[0]:g}], y [{lo[1]:g}, {hi[1]:g}] and covers no mesh node"
        )
    if (chi >= 1.0).all():
        raise GeometryError(f"{name} covers the whole domain: no fluid is left")
    return chi, sd


def solid_mask_3d(
    triangles: Array, nodes: Array, h: float, kind: str, band: float = 4.0, name: str = "stl",
    solid: str = "inside",
) -> tuple[Array, Array]:
    """(chi, signed distance, negative in the solid) on the nodes (3, N) of a 3-D case for a
    closed STL; ``solid`` says which side of it is solid ("outside": a duct or pipe whose
    STL is the fluid's volume). Distances are not periodic: the surface must not come
    within the band of a periodic edge, except where it runs on beyond the box (a pipe's
    length). Refused if the solid covers no node or every node."""
    if solid not in ("inside", "outside"):
        raise ValueError(f"solid = {solid!r} is not known; allowed: inside, outside")
    sd = signed_distance_3d(nodes.T, triangles)
    if solid == "outside":
        sd = -sd
    chi = mask_from_distance(sd, kind, h, band)
    if not (chi > 0).any():
        raise GeometryError(f"{name}: the solid covers no mesh node of the domain")
    if (chi >= 1.0).all():
        raise GeometryError(f"{name} covers the whole domain: no fluid is left")
    return chi, sd

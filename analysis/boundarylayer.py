"""The liner's boundary layer on a cross-section: delta_99 and the displacement thickness.

On a plane z_k the mean velocity is averaged round each ring of faces at the same radius
(the O-grid's rings between R_e and R are circles); the wall-parallel speed of that mean,
V = (V_z^2 + V_theta^2)^(1/2), is the profile against the wall distance y = R - r. Its edge
is its largest value within ``y_max`` of the wall, U_e at y_e; delta_99 is where V first
reaches 0.99 U_e (linear between samples, V = 0 at the wall), and the displacement thickness
delta* = int_0^y_e (1 - V / U_e) dy (trapezoidal, from the wall). Curvature is neglected
(delta << R). Reference: Schlichting & Gersten, Boundary-Layer Theory, 8th ed. (2000),
ch. 2 and 18 (the 1/7 power law and delta / x = 0.37 Re_x^(-1/5)). Lengths in R.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike

from .cylindrical import to_cylindrical
from .streamrotation import layer_edges


@dataclass(frozen=True)
class BoundaryLayer:
    z: float
    delta_99: float | None
    delta_star: float | None
    U_e: float | None
    y_e: float | None  # where the profile peaks: the edge of the layer
    y_first: float  # the wall distance of the first ring of faces
    points: int  # rings within y_e
    reason: str | None

    def as_dict(self) -> dict:
        return asdict(self)


def ring_profile(xyz: ArrayLike, area: ArrayLike, U: ArrayLike, R: float = 1.0,
                 r_min: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """(y, V) of the ring means with r > r_min, y = R - r ascending: the area-weighted mean
    V_z and V_theta of each ring of faces at one radius, and their wall-parallel speed."""
    r, _, _, vt, vz = to_cylindrical(xyz, U)
    a = np.asarray(area, dtype=float)
    keep = (r > r_min) & (r < R)
    edges = layer_edges(r[keep], r_min, R)
    i = np.digitize(r[keep], edges) - 1
    n = edges.size - 1
    w = np.bincount(i, a[keep], n)
    mz = np.bincount(i, a[keep] * vz[keep], n) / np.where(w > 0, w, 1)
    mt = np.bincount(i, a[keep] * vt[keep], n) / np.where(w > 0, w, 1)
    rr = np.bincount(i, a[keep] * r[keep], n) / np.where(w > 0, w, 1)
    ok = w > 0
    y = R - rr[ok]
    order = np.argsort(y)
    return y[order], np.hypot(mz[ok], mt[ok])[order]


def thickness(y: ArrayLike, V: ArrayLike, z: float = 0.0, y_max: float = 0.5) -> BoundaryLayer:
    """delta_99, delta* and the edge of a wall profile V(y), y > 0 ascending (the wall at
    y = 0, V = 0 there). Null with the reason where the profile has no edge within y_max, or
    where it reaches 0.99 U_e before its first point (the layer is thinner than the mesh
    resolves there)."""
    ys = np.asarray(y, dtype=float)
    vs = np.asarray(V, dtype=float)
    inside = ys <= y_max
    ys, vs = ys[inside], vs[inside]
    first = float(ys[0]) if ys.size else float("nan")

    def null(reason: str, **kw) -> BoundaryLayer:
        return BoundaryLayer(z, None, None, kw.get("U_e"), kw.get("y_e"), first,
                             int(ys.size), reason)

    if ys.size < 2:
        return null(f"fewer than 2 points within {y_max:g} R of the wall")
    k = int(np.argmax(vs))
    U_e, y_e = float(vs[k]), float(ys[k])
    if k == ys.size - 1:
        return null(f"no edge: the speed still rises at {y_max:g} R from the wall", U_e=U_e)
    yw = np.concatenate([[0.0], ys[: k + 1]])
    vw = np.concatenate([[0.0], vs[: k + 1]])
    if k == 0 or vs[0] >= 0.99 * U_e:
        return null(f"not resolved: 0.99 U_e is reached before the first cell centre at "
                    f"y = {first:.3g} R", U_e=U_e, y_e=y_e)
    j = int(np.nonzero(vw >= 0.99 * U_e)[0][0])
    d99 = float(yw[j - 1] + (0.99 * U_e - vw[j - 1]) * (yw[j] - yw[j - 1]) / (vw[j] - vw[j - 1]))
    dstar = float(np.trapezoid(1.0 - vw / U_e, yw))
    return BoundaryLayer(z, d99, dstar, U_e, y_e, first, k + 1, None)

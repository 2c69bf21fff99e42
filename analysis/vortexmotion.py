"""Motion of the vortex core on a cross-section in time (a precessing vortex core).

Centre of each sample (``vorticity_centroid``): the axial vorticity omega_z of the in-plane
velocity, from linear gradients on the Delaunay triangles of the face centres averaged to
the faces; within ``search_radius`` of the axis, the faces whose omega_z has the sense of
the mean rotation and at least ``fraction`` of its peak there; the centre is their
centroid weighted by omega_z times face area (the vorticity centroid of the core, Saffman
1992, Vortex Dynamics, sec. 2.1). Wander (``wander``): the mean centre, its offset from the
axis, and the rms and largest distance of the centres from their mean; the dominant
frequency of the complex offset (x_c - <x_c>) + i (y_c - <y_c>) from a Welch spectrum
(scipy.signal.welch, Hann window, segments of half the record overlapping by half), so its
sign is the sense of precession (positive: anticlockwise seen from +z, the swirl's sense
here); as a Strouhal number St = f 2R / V_b with the resolution of the spectrum. Lengths in
R, velocities in V_b, times in R / V_b.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import welch
from scipy.spatial import Delaunay

MIN_SPECTRUM_SAMPLES = 16


class PlaneGradient:
    """d/dx and d/dy at scattered points as sparse matrices: linear on each Delaunay
    triangle of the points, averaged to its corners weighted by triangle area. Built once
    for a plane's fixed faces, applied to every sample."""

    def __init__(self, xy: ArrayLike) -> None:
        from scipy.sparse import csr_matrix

        p = np.asarray(xy, dtype=float)[:, :2]
        tri = Delaunay(p).simplices
        a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
        e1, e2 = b - a, c - a
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        ok = np.abs(det) > 1e-14 * np.max(np.abs(det))
        tri, e1, e2, det = tri[ok], e1[ok], e2[ok], det[ok]
        # gradient of the linear interpolant: coefficients of f0, f1, f2 per triangle
        cx = np.column_stack([(e1[:, 1] - e2[:, 1]), e2[:, 1], -e1[:, 1]]) / det[:, None]
        cy = np.column_stack([(e2[:, 0] - e1[:, 0]), -e2[:, 0], e1[:, 0]]) / det[:, None]
        area = 0.5 * np.abs(det)
        weight = np.zeros(p.shape[0])
        for k in range(3):
            np.add.at(weight, tri[:, k], area)
        rows = np.repeat(tri, 3, axis=1).ravel()  # corner receiving
        cols = np.tile(tri, (1, 3)).ravel()  # value used
        w = (area / 1.0)[:, None] / np.where(weight > 0, weight, 1.0)[tri]  # (T, 3) per corner
        n = p.shape[0]
        self.dx = csr_matrix(((w[:, :, None] * cx[:, None, :]).ravel(), (rows, cols)),
                             shape=(n, n))
        self.dy = csr_matrix(((w[:, :, None] * cy[:, None, :]).ravel(), (rows, cols)),
                             shape=(n, n))

    def vorticity(self, U: ArrayLike) -> np.ndarray:
        u = np.asarray(U, dtype=float)
        return self.dx @ u[:, 1] - self.dy @ u[:, 0]


def axial_vorticity(xy: ArrayLike, U: ArrayLike) -> np.ndarray:
    """omega_z = dU_y/dx - dU_x/dy at scattered points (``PlaneGradient``)."""
    return PlaneGradient(xy).vorticity(U)


def vorticity_centroid(xyz: ArrayLike, area: ArrayLike, U: ArrayLike,
                       search_radius: float = 0.5, fraction: float = 0.5,
                       omega: ArrayLike | None = None) -> tuple[float, float]:
    """The vortex centre of one plane sample (see the module's docstring)."""
    p = np.asarray(xyz, dtype=float)
    a = np.asarray(area, dtype=float)
    w = axial_vorticity(p, U) if omega is None else np.asarray(omega, dtype=float)
    near = np.hypot(p[:, 0], p[:, 1]) <= search_radius
    if near.sum() < 3:
        raise ValueError(f"fewer than 3 faces within {search_radius:g} R of the axis")
    sense = 1.0 if np.sum(w[near] * a[near]) >= 0 else -1.0
    ws = sense * w
    peak = float(ws[near].max())
    core = near & (ws >= fraction * peak)
    wt = ws[core] * a[core]
    return float(np.sum(p[core, 0] * wt) / wt.sum()), float(np.sum(p[core, 1] * wt) / wt.sum())


@dataclass(frozen=True)
class Wander:
    samples: int
    duration: float  # t units
    mean_centre: tuple[float, float]
    mean_offset: float  # |mean centre|, from the axis
    rms_radius: float  # rms distance of the centres from their mean
    max_radius: float
    St: float | None  # dominant Strouhal number f 2R / V_b; its sign: sense of precession
    St_resolution: float | None  # the spectrum's bin width in St
    reason: str | None  # why there is no frequency

    def as_dict(self) -> dict:
        return asdict(self)


def wander(t: ArrayLike, xc: ArrayLike, yc: ArrayLike, R: float = 1.0,
           V_b: float = 1.0) -> Wander:
    """Wander of a series of centres (see the module's docstring); a non-uniform record is
    resampled linearly onto its median step first."""
    ts = np.asarray(t, dtype=float)
    x, y = np.asarray(xc, dtype=float), np.asarray(yc, dtype=float)
    mx, my = float(x.mean()), float(y.mean())
    d = np.hypot(x - mx, y - my)
    base = dict(samples=int(ts.size), duration=float(ts[-1] - ts[0]) if ts.size else 0.0,
                mean_centre=(mx, my), mean_offset=float(np.hypot(mx, my)),
                rms_radius=float(np.sqrt(np.mean(d**2))), max_radius=float(d.max()))
    if ts.size < MIN_SPECTRUM_SAMPLES:
        return Wander(**base, St=None, St_resolution=None,
                      reason=f"{ts.size} samples: a spectrum needs {MIN_SPECTRUM_SAMPLES}")
    st, psd, res = precession_spectrum(ts, x, y, R, V_b)
    k = np.nonzero(st != 0.0)[0]
    return Wander(**base, St=float(st[k[np.argmax(psd[k])]]), St_resolution=res, reason=None)


def precession_spectrum(t: ArrayLike, xc: ArrayLike, yc: ArrayLike, R: float = 1.0,
                        V_b: float = 1.0) -> tuple[np.ndarray, np.ndarray, float]:
    """(St, PSD, St resolution) of the complex centre offset, two-sided, St ascending."""
    ts = np.asarray(t, dtype=float)
    x, y = np.asarray(xc, dtype=float), np.asarray(yc, dtype=float)
    dt = float(np.median(np.diff(ts)))
    grid = ts[0] + dt * np.arange(int(round((ts[-1] - ts[0]) / dt)) + 1)
    zc = np.interp(grid, ts, x - x.mean()) + 1j * np.interp(grid, ts, y - y.mean())
    nper = max(grid.size // 2, 8)
    f, psd = welch(zc, fs=1.0 / dt, nperseg=nper, noverlap=nper // 2, return_onesided=False,
                   detrend="constant")
    to_st = 2.0 * R / V_b
    return np.fft.fftshift(f) * to_st, np.fft.fftshift(psd), to_st / (nper * dt)


def centres(xyz: ArrayLike, area: ArrayLike, U_series: ArrayLike,
            **kw) -> tuple[np.ndarray, np.ndarray]:
    """(x_c, y_c) of every sample of a series (N, F, 3)."""
    grad = PlaneGradient(xyz)
    out = np.array([vorticity_centroid(xyz, area, u, omega=grad.vorticity(u), **kw)
                    for u in np.asarray(U_series)])
    return out[:, 0], out[:, 1]

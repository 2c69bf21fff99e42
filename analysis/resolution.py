"""How much of the turbulent kinetic energy the LES resolves (Pope 2004).

Resolved energy k_res = tr<u'u'> / 2 from the resolved Reynolds stresses (UPrime2Mean);
modelled energy k_sgs = <k> of the sub-grid model (kMean: OEM, DOEM and LDOEM carry a k
equation). MSM carries no k: its k field is the test-filter energy k_t = |U - F(U)|^2 / 2,
the energy of the resolved scales between the grid filter Delta and the test filter F,
of width about 2 Delta. With an inertial-range spectrum E ~ kappa^(-5/3) down to the
smallest scales, the energy beyond a cut-off kappa_c is proportional to kappa_c^(-2/3), so
the band between pi / (2 Delta) and pi / Delta holds (2^(2/3) - 1) = 0.587 times the energy
beyond pi / Delta: k_sgs = k_t / (2^(2/3) - 1) = 1.70 k_t (the scale-similarity idea of
Bardina, Ferziger & Reynolds 1980, AIAA 80-1357, with a sharp test filter; Pope 2000,
Turbulent Flows, sec. 13.4). Pope's measure of resolution M = k_sgs / (k_res + k_sgs), with
M < 0.2 (80 % of the energy resolved) his criterion for a well-resolved LES (Pope 2004,
"Ten questions concerning the large-eddy simulation of turbulent flows", New J. Phys. 6, 35).

Also the monitor point's turbulence intensity I = (2 k / 3)^(1/2) / |<U>| from its own
series, and its frequency spectrum (Welch) with the slope of a straight-line fit in log-log
over a band, against Kolmogorov's -5/3 (Taylor's hypothesis turning the wavenumber law into
one in frequency).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import welch

M_LIMIT = 0.2
TEST_FILTER_FACTOR = 1.0 / (2.0 ** (2.0 / 3.0) - 1.0)  # k_sgs / k_t, see the docstring


def resolved_k(R2: ArrayLike, order: str = "vtk") -> np.ndarray:
    """tr<u'u'> / 2 of symmetric tensors (N, 6): VTK's order xx yy zz xy yz xz, or
    OpenFOAM's xx xy xz yy yz zz (``order="foam"``)."""
    t = np.asarray(R2, dtype=float)
    idx = (0, 1, 2) if order == "vtk" else (0, 3, 5)
    return 0.5 * (t[:, idx[0]] + t[:, idx[1]] + t[:, idx[2]])


def subgrid_k(k_mean: ArrayLike, model: str) -> np.ndarray:
    """The mean modelled energy: kMean itself, or for MSM the test-filter estimate."""
    k = np.asarray(k_mean, dtype=float)
    return k * TEST_FILTER_FACTOR if model == "MSM" else k


def pope_m(k_res: ArrayLike, k_sgs: ArrayLike) -> np.ndarray:
    """M = k_sgs / (k_res + k_sgs), NaN where both vanish (no turbulence at all)."""
    kr, ks = np.asarray(k_res, dtype=float), np.asarray(k_sgs, dtype=float)
    tot = kr + ks
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(tot > 0, ks / np.where(tot > 0, tot, 1.0), np.nan)


@dataclass(frozen=True)
class Resolution:
    volume_fraction_M_above: float | None  # of the cells with turbulence (M defined)
    M_volume_mean: float | None
    M_max: float | None
    k_res_volume_mean: float | None
    k_sgs_volume_mean: float | None
    sgs_estimate: str  # how k_sgs was obtained
    M_limit: float = M_LIMIT

    def as_dict(self) -> dict:
        return asdict(self)


def resolution_stats(k_res: ArrayLike, k_sgs: ArrayLike, volume: ArrayLike,
                     how: str) -> Resolution:
    kr, ks = np.asarray(k_res, dtype=float), np.asarray(k_sgs, dtype=float)
    v = np.asarray(volume, dtype=float)
    m = pope_m(kr, ks)
    ok = np.isfinite(m)
    if not ok.any():
        return Resolution(None, None, None, None, None, how)
    vol = float(v[ok].sum())
    return Resolution(float(v[ok & (m > M_LIMIT)].sum() / vol), float(np.sum(m[ok] * v[ok]) / vol),
                      float(m[ok].max()), float(np.sum(kr * v) / v.sum()),
                      float(np.sum(ks * v) / v.sum()), how)


@dataclass(frozen=True)
class MonitorTurbulence:
    intensity: float  # (2 k / 3)^(1/2) / |<U>|
    k: float  # (var u_x + var u_y + var u_z) / 2
    samples: int
    slope: float | None  # log-log slope of the spectrum over [f_lo, f_hi]
    f_lo: float | None
    f_hi: float | None
    reason: str | None

    def as_dict(self) -> dict:
        return asdict(self)


def monitor_spectrum(t: ArrayLike, U: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(f, E): the Welch spectrum of the fluctuation energy, sum of the three components'
    one-sided PSDs over 2 (so that its integral is k), Hann window, 8 segments overlapping
    by half. A non-uniform record is resampled onto its median step first."""
    ts = np.asarray(t, dtype=float)
    u = np.asarray(U, dtype=float)
    dt = float(np.median(np.diff(ts)))
    grid = ts[0] + dt * np.arange(int(round((ts[-1] - ts[0]) / dt)) + 1)
    ug = np.column_stack([np.interp(grid, ts, u[:, k]) for k in range(3)])
    nper = max(grid.size // 4, 8)
    f, p = welch(ug, fs=1.0 / dt, nperseg=nper, axis=0, detrend="constant")
    return f, 0.5 * p.sum(axis=1)


def monitor_turbulence(t: ArrayLike, U: ArrayLike, band: tuple[float, float] = (0.1, 0.5),
                       min_samples: int = 64) -> MonitorTurbulence:
    """Intensity and spectral slope of a monitor series; the slope is fitted over the band
    of frequencies from band[0] to band[1] times the Nyquist frequency."""
    ts = np.asarray(t, dtype=float)
    u = np.asarray(U, dtype=float)
    k = 0.5 * float(np.sum(u.var(axis=0)))
    mean = float(np.linalg.norm(u.mean(axis=0)))
    inten = float(np.sqrt(2.0 * k / 3.0) / mean) if mean > 0 else float("inf")
    if ts.size < min_samples:
        return MonitorTurbulence(inten, k, int(ts.size), None, None, None,
                                 f"{ts.size} samples: the spectrum needs {min_samples}")
    f, e = monitor_spectrum(ts, u)
    nyq = 0.5 / float(np.median(np.diff(ts)))
    lo, hi = band[0] * nyq, band[1] * nyq
    sel = (f >= lo) & (f <= hi) & (e > 0)
    if sel.sum() < 3:
        return MonitorTurbulence(inten, k, int(ts.size), None, lo, hi,
                                 "fewer than 3 spectral points in the band")
    slope = float(np.polyfit(np.log(f[sel]), np.log(e[sel]), 1)[0])
    return MonitorTurbulence(inten, k, int(ts.size), slope, lo, hi, None)

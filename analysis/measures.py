"""The measures of the in-cylinder flow (docs/analysis.md) as plain functions on arrays (no I/O).

Input conventions: see ``analysis.cylindrical``. Lengths are in units of R, velocities in
units of V_b and times in the units of ``t`` (the project uses T = t V_b / L_c). rho is
constant and cancels in every normalised quantity, so it does not appear.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from analysis.cylindrical import to_cylindrical

FloatArray = NDArray[np.float64]

# x_peak / c of the Lamb-Oseen profile (root of d/dx [(1 - exp(-s^2)) / s] = 0) and
# V_peak / (Omega c) there; used for the starting guess of the fit.
_LO_PEAK_X = 1.1209190
_LO_PEAK_V = 0.6381726


# --- fluxes over a cross-section -------------------------------------------------------


def _fluxes(
    xyz: ArrayLike, area: ArrayLike, U: ArrayLike, R: float, centre: tuple[float, float]
) -> tuple[float, float]:
    """(F_zz / rho, F_theta_z / rho): area-weighted sums over the faces with r <= R."""
    r, _, _, v_theta, v_z = to_cylindrical(xyz, U, centre)
    a = np.asarray(area, dtype=float)
    # a relative margin so that faces whose centre sits on r = R up to round-off count
    inside = r <= R * (1.0 + 1e-9)
    f_zz = float(np.sum(v_z[inside] ** 2 * a[inside]))
    f_tz = float(np.sum(v_theta[inside] * v_z[inside] * r[inside] * a[inside]))
    return f_zz, f_tz


def swirl_number(
    xyz: ArrayLike,
    area: ArrayLike,
    U: ArrayLike,
    R: float = 1.0,
    centre: tuple[float, float] = (0.0, 0.0),
) -> float:
    """S = F_theta_z / (R F_zz) over the faces of a plane with r <= R."""
    f_zz, f_tz = _fluxes(xyz, area, U, R, centre)
    return f_tz / (R * f_zz)


def flux_zz_norm(
    xyz: ArrayLike,
    area: ArrayLike,
    U: ArrayLike,
    R: float = 1.0,
    V_b: float = 1.0,
    centre: tuple[float, float] = (0.0, 0.0),
) -> float:
    """F_zz / (rho V_b^2 pi R^2): 1 for plug flow V_z = V_b."""
    return _fluxes(xyz, area, U, R, centre)[0] / (V_b**2 * np.pi * R**2)


def flux_thetaz_norm(
    xyz: ArrayLike,
    area: ArrayLike,
    U: ArrayLike,
    R: float = 1.0,
    V_b: float = 1.0,
    centre: tuple[float, float] = (0.0, 0.0),
) -> float:
    """F_theta_z / (rho V_b^2 pi R^3): Omega R / (2 V_b) for plug flow with V_theta = Omega r."""
    return _fluxes(xyz, area, U, R, centre)[1] / (V_b**2 * np.pi * R**3)


def flux_thetaz_resolved_turbulent_norm(
    xyz: ArrayLike,
    area: ArrayLike,
    R2: ArrayLike,
    R: float = 1.0,
    V_b: float = 1.0,
    centre: tuple[float, float] = (0.0, 0.0),
) -> float:
    """Angular-momentum flux of the resolved fluctuations, rho int <u_theta' u_z'> r dA, over
    rho V_b^2 pi R^3: the part of F_theta_z that the mean field's flux leaves out.

    R2: the mean of u' u' per face as VTK stores a symmetric tensor, columns xx, yy, zz,
    xy, yz, xz (OpenFOAM's UPrime2Mean sampled to VTK; OpenFOAM's own order is xx xy xz yy
    yz zz). <u_theta' u_z'> = -sin(theta) <u_x' u_z'> + cos(theta) <u_y' u_z'>.
    """
    t = np.asarray(R2, dtype=float)
    # (<u_x'u_z'>, <u_y'u_z'>) turned like a vector: its theta component is <u_theta' u_z'>
    r, _, _, tz, _ = to_cylindrical(xyz, t[:, [5, 4, 2]], centre)
    inside = r <= R * (1.0 + 1e-9)
    a = np.asarray(area, dtype=float)
    return float(np.sum((tz * r * a)[inside])) / (V_b**2 * np.pi * R**3)


def design_swirl(V_theta_i: float, V_r_i: float, h: float, R: float = 1.0) -> float:
    """Design swirl number S_d = (V_theta,i / V_r,i) * 2R / (4h)."""
    return (V_theta_i / V_r_i) * 2.0 * R / (4.0 * h)


def boundary_layer_delta(Re: float) -> float:
    """Wall boundary-layer estimate delta / R = 0.37 Re^(-1/5), Re = 2 R V_b / nu."""
    return 0.37 * Re ** (-0.2)


# --- vortex profiles -----------------------------------------------------------------


def lamb_oseen(x: ArrayLike, Omega: float, c: float) -> FloatArray:
    """V(x) = (Omega c^2 / x)(1 - exp(-x^2 / c^2)), odd in x, with V = Omega x at x = 0.

    Written as Omega x g(x^2/c^2), g(s) = (1 - e^-s) / s, so that x = 0 is not 0/0.
    """
    xs = np.asarray(x, dtype=float)
    s = (xs / c) ** 2
    small = s < 1e-8
    g = np.where(small, 1.0 - 0.5 * s, -np.expm1(-s) / np.where(small, 1.0, s))
    return Omega * xs * g


def _fit_points(
    x: ArrayLike, v: ArrayLike, r_max: float | None, odd: bool
) -> tuple[FloatArray, FloatArray]:
    """Finite points with |x| <= r_max; an even profile (V_theta both sides) is folded to |x|."""
    xs = np.asarray(x, dtype=float)
    vs = np.asarray(v, dtype=float)
    keep = np.isfinite(xs) & np.isfinite(vs)
    if r_max is not None:
        keep &= np.abs(xs) <= r_max
    xs, vs = xs[keep], vs[keep]
    if not odd:
        xs = np.abs(xs)
    if xs.size < 3:
        raise ValueError("fewer than 3 points to fit")
    return xs, vs


def fit_lamb_oseen(
    x: ArrayLike, Vtheta: ArrayLike, r_max: float | None = None, odd: bool = True
) -> tuple[float, float, float]:
    """Least-squares Lamb-Oseen fit of a profile through the vortex centre: (Omega, c, rms).

    ``odd=True`` (default) takes the profile as U_y on y = 0, odd in x (V_theta for x > 0,
    -V_theta for x < 0), which is what the model gives for signed x. ``odd=False`` takes
    V_theta itself (even in x) and fits against |x|. The sign of Omega is the sense of
    rotation. The start comes from the peak of |V| (x_peak = 1.121 c, V_peak = 0.638 Omega c)
    and the fit is repeated from c/2 and 2c, keeping the lowest residual, because a noisy
    peak can put a single start in the wrong basin. rms is over the fitted points.
    """
    xs, vs = _fit_points(x, Vtheta, r_max, odd)
    span = float(np.max(np.abs(xs)))
    w = np.abs(xs) > 1e-12 * span
    # sense of rotation from the odd moment; the peak gives the size
    sign = 1.0 if np.sum(xs * vs) >= 0 else -1.0
    i = int(np.argmax(np.abs(vs[w]) * (sign * np.sign(xs[w] * vs[w]) > 0)))
    c0 = max(abs(float(xs[w][i])) / _LO_PEAK_X, 1e-2 * span)
    omega0 = sign * abs(float(vs[w][i])) / (_LO_PEAK_V * c0)
    lower, upper = [-np.inf, 1e-4 * span], [np.inf, 1e3 * span]
    best = None
    for factor in (1.0, 0.5, 2.0):
        c_start = float(np.clip(c0 * factor, lower[1] * 1.01, upper[1] / 1.01))
        res = least_squares(
            lambda p: lamb_oseen(xs, p[0], p[1]) - vs,
            x0=[omega0 * c0 / c_start, c_start],
            bounds=(lower, upper),
            x_scale=[max(abs(omega0), 1e-12), c0],
        )
        if best is None or res.cost < best.cost:
            best = res
    assert best is not None
    omega, c = float(best.x[0]), float(best.x[1])
    rms = float(np.sqrt(np.mean(best.fun**2)))
    return omega, c, rms


def fit_solid_body(
    x: ArrayLike, Vtheta: ArrayLike, r_max: float | None = None, odd: bool = True
) -> tuple[float, float]:
    """Least-squares solid-body fit V = Omega x over |x| <= r_max: (Omega, rms)."""
    xs, vs = _fit_points(x, Vtheta, r_max, odd)
    omega = float(np.sum(xs * vs) / np.sum(xs * xs))
    rms = float(np.sqrt(np.mean((omega * xs - vs) ** 2)))
    return omega, rms


@dataclass(frozen=True)
class VortexFits:
    """Both fits of one tangential profile over the same points, and which is better."""

    Omega_lamb_oseen: float
    c: float
    rms_lamb_oseen: float
    Omega_solid_body: float
    rms_solid_body: float
    better: Literal["lamb_oseen", "solid_body"]


def better_fit(
    x: ArrayLike, Vtheta: ArrayLike, r_max: float | None = None, odd: bool = True,
    lamb_oseen_fit: tuple[float, float, float] | None = None,
) -> VortexFits:
    """Fit both models on the same points; the better one has the lower residual standard error.

    The residual standard error sqrt(SSR / (n - p)) charges the Lamb-Oseen model for its second
    parameter, so on a solid-body profile (Lamb-Oseen with c -> infinity fits it equally well)
    the simpler model wins; ties also go to solid-body rotation. ``lamb_oseen_fit`` (Omega, c,
    rms) is a Lamb-Oseen fit already made of the same points (corefit.lamb_oseen_core's), so
    that it is not fitted twice.
    """
    xs, vs = _fit_points(x, Vtheta, r_max, odd)
    omega_lo, c, rms_lo = lamb_oseen_fit or fit_lamb_oseen(xs, vs, odd=True)
    omega_sb, rms_sb = fit_solid_body(xs, vs, odd=True)
    n = xs.size
    se_lo = rms_lo * np.sqrt(n / (n - 2))
    se_sb = rms_sb * np.sqrt(n / (n - 1))
    better: Literal["lamb_oseen", "solid_body"] = "lamb_oseen" if se_lo < se_sb else "solid_body"
    return VortexFits(omega_lo, c, rms_lo, omega_sb, rms_sb, better)


def axis_over_max(x: ArrayLike, Vz: ArrayLike) -> float:
    """The axial velocity at the point nearest the vortex axis (x = 0) over its maximum along
    the line: 1 for a flat profile, below 1 for a deficit on the axis."""
    xs, vz = np.asarray(x, dtype=float), np.asarray(Vz, dtype=float)
    return float(vz[int(np.argmin(np.abs(xs)))]) / float(np.nanmax(vz))


def centre_slope(x: ArrayLike, Vtheta: ArrayLike, half_width: float) -> float:
    """Slope dV/dx of a straight-line fit (with intercept) over |x| <= half_width.

    On an odd profile (U_y on y = 0) through the vortex centre this is Omega of the core, and
    the axial vorticity there is 2 * slope (see ``axial_vorticity_from_slope``).
    """
    xs = np.asarray(x, dtype=float)
    vs = np.asarray(Vtheta, dtype=float)
    keep = (np.abs(xs) <= half_width) & np.isfinite(vs)
    if keep.sum() < 2:
        raise ValueError("fewer than 2 points within half_width of x = 0")
    slope, _ = np.polyfit(xs[keep], vs[keep], 1)
    return float(slope)


def axial_vorticity_from_slope(slope: float) -> float:
    """omega_z = dU_y/dx - dU_x/dy = 2 Omega at the centre of an axisymmetric vortex."""
    return 2.0 * slope


# --- time series -----------------------------------------------------------------------


def _uniform(t: ArrayLike, u: ArrayLike) -> tuple[float, FloatArray]:
    """(dt, u) on a uniform grid; a non-uniform record (adjustable time step) is resampled."""
    ts = np.asarray(t, dtype=float)
    us = np.asarray(u, dtype=float)
    if ts.size < 4:
        raise ValueError("need at least 4 samples")
    steps = np.diff(ts)
    dt = float(np.median(steps))
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        grid = np.arange(ts[0], ts[-1] + 0.5 * dt, dt)
        return dt, np.interp(grid, ts, us)
    return dt, us


def autocorrelation(u: ArrayLike) -> FloatArray:
    """Normalised autocorrelation rho(k), k = 0..N-1, biased (divided by N) and by FFT.

    The biased estimator has the lower variance and stays a valid (positive definite)
    correlation; its bias (1 - k/N) is negligible at the lags that matter here.
    """
    us = np.asarray(u, dtype=float)
    d = us - us.mean()
    n = d.size
    f = np.fft.rfft(d, 2 * n)  # zero-padded: no wrap-around
    acov = np.fft.irfft(f * np.conj(f), 2 * n)[:n]
    if acov[0] <= 0.0:
        raise ValueError("constant signal: autocorrelation undefined")
    return acov / acov[0]


def integral_time_scale(
    t: ArrayLike,
    u: ArrayLike,
    method: Literal["zero_crossing", "window"] = "zero_crossing",
    window_c: float = 5.0,
) -> float:
    """Integral time scale tau = integral of the autocorrelation rho(s) ds, in units of t.

    ``zero_crossing`` (default): the sampled rho integrated by the trapezoidal rule up to the
    last positive lag, plus the triangle to the linearly interpolated zero. If rho does not
    cross zero within half the record, the record is too short for a proper estimate and the
    integral up to half the record is returned (an underestimate).

    ``window``: Sokal's automatic window, tau(M) = dt (1/2 + sum_{k=1..M} rho_k) with the
    smallest M >= window_c * tau(M) / dt. Its spread is about 0.6 times that of the zero
    crossing on AR(1) records (1.1 % against 1.9 % for 2^20 samples of phi = 0.9), because it
    stops summing noise sooner; it is the better choice for long records.

    Both give, for an AR(1) series rho_k = phi^k sampled every dt,
    tau = dt (sum_k phi^k - 1/2) = dt (1 + phi) / (2 (1 - phi)): the value for which
    2 tau sigma^2 / T is the variance of the mean of the discrete series.
    """
    dt, us = _uniform(t, u)
    rho = autocorrelation(us)
    half = rho[: max(rho.size // 2, 2)]
    if method == "window":
        tau_m = 0.5 + np.cumsum(half[1:])  # tau(M) / dt for M = 1, 2, ...
        ok = np.nonzero(np.arange(1, half.size) >= window_c * tau_m)[0]
        return float(dt * (tau_m[ok[0]] if ok.size else tau_m[-1]))
    if method != "zero_crossing":
        raise ValueError(f"unknown method {method!r}")
    neg = np.nonzero(half <= 0.0)[0]
    if neg.size == 0:
        return float(dt * (np.sum(half) - 0.5 * half[0] - 0.5 * half[-1]))
    k = int(neg[0])  # rho[k] <= 0 < rho[k - 1]
    trap = np.sum(rho[:k]) - 0.5 * rho[0] - 0.5 * rho[k - 1]
    tail = 0.5 * rho[k - 1] ** 2 / (rho[k - 1] - rho[k])
    return float(dt * (trap + tail))


def statistical_error(
    t: ArrayLike,
    u: ArrayLike,
    T1: float,
    T2: float,
    method: Literal["zero_crossing", "window"] = "zero_crossing",
) -> tuple[float, float]:
    """Relative statistical error of the time mean over [T1, T2]: (eps, tau).

    eps = sqrt(2 tau / (T2 - T1)) * sigma_u / |<u>|, with tau the integral time scale of the
    signal within the window (``integral_time_scale``). eps is inf where <u> = 0: use a
    component or the magnitude whose mean is not zero.
    """
    ts = np.asarray(t, dtype=float)
    us = np.asarray(u, dtype=float)
    window = (ts >= T1) & (ts <= T2)
    tau = integral_time_scale(ts[window], us[window], method=method)
    mean = float(np.mean(us[window]))
    sigma = float(np.std(us[window]))
    if mean == 0.0:
        return float("inf"), tau
    return float(np.sqrt(2.0 * tau / (T2 - T1)) * sigma / abs(mean)), tau


def mean_standard_error(samples: ArrayLike, r1_max: float = 0.9) -> tuple[float, float]:
    """Standard error of the mean of a short series of samples, and its lag-1 correlation r1.

    sem = s / sqrt(n) * sqrt((1 + r1) / (1 - r1)): the variance of the mean of an AR(1)
    series of lag-1 correlation r1 (large n), so samples taken closer than their correlation
    time do not make the error look smaller than it is. r1 is estimated from the samples and
    clipped to [0, r1_max]: a negative estimate (noise in a short series) is not taken as a
    gain. Needs at least 3 samples.
    """
    v = np.asarray(samples, dtype=float)
    if v.size < 3:
        raise ValueError(f"need at least 3 samples, got {v.size}")
    d = v - v.mean()
    den = float(np.sum(d * d))
    r1 = float(np.sum(d[1:] * d[:-1]) / den) if den > 0.0 else 0.0
    r1c = min(max(r1, 0.0), r1_max)
    sem = float(v.std(ddof=1) / np.sqrt(v.size) * np.sqrt((1.0 + r1c) / (1.0 - r1c)))
    return sem, r1


# --- separation along the wall --------------------------------------------------------


class SeparationZone(NamedTuple):
    """Streamwise extent of reversed flow next to the wall; all zero when there is none."""

    length: float
    start: float
    end: float


def separation_length(
    z: ArrayLike, Vz_wall: ArrayLike, z_start: float = 0.0, min_gap: float = 0.0
) -> SeparationZone:
    """First zone downstream of ``z_start`` where the mean V_z just inside the wall is < 0.

    Its ends are the linearly interpolated zeros of V_z (or ``z_start`` if V_z < 0 there, or
    the last sample if it is still negative there). Negative stretches separated by positive
    gaps shorter than ``min_gap`` count as one zone, so that noise in a mean field near
    reattachment does not cut the zone short.
    """
    zs = np.asarray(z, dtype=float)
    vs = np.asarray(Vz_wall, dtype=float)
    order = np.argsort(zs)
    zs, vs = zs[order], vs[order]
    if zs[0] < z_start < zs[-1]:
        # the value at z_start itself, so that a zone already open there starts at z_start
        v0 = float(np.interp(z_start, zs, vs))
        after = zs > z_start
        zs = np.concatenate([[z_start], zs[after]])
        vs = np.concatenate([[v0], vs[after]])
    else:
        zs, vs = zs[zs >= z_start], vs[zs >= z_start]
    if zs.size < 2:
        return SeparationZone(0.0, 0.0, 0.0)

    def zero(i: int) -> float:
        # zero of V_z between samples i and i + 1, which have opposite signs
        return float(zs[i] - vs[i] * (zs[i + 1] - zs[i]) / (vs[i + 1] - vs[i]))

    neg = vs < 0.0
    zones: list[tuple[float, float]] = []
    i, n = 0, zs.size
    while i < n:
        if not neg[i]:
            i += 1
            continue
        start = zs[0] if i == 0 else zero(i - 1)
        j = i
        while j + 1 < n and neg[j + 1]:
            j += 1
        end = zs[-1] if j == n - 1 else zero(j)
        zones.append((start, end))
        i = j + 1
    if not zones:
        return SeparationZone(0.0, 0.0, 0.0)
    start, end = zones[0]
    for s, e in zones[1:]:
        if s - end >= min_gap:
            break
        end = e
    return SeparationZone(end - start, start, end)

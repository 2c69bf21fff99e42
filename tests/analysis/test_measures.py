"""The in-cylinder measures against synthetic fields with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.spatial import Delaunay

from analysis.cylindrical import (
    shift_profile,
    to_cylindrical,
    vortex_centre_line,
    vortex_centre_plane,
)
from analysis.measures import (
    autocorrelation,
    axial_vorticity_from_slope,
    better_fit,
    boundary_layer_delta,
    centre_slope,
    design_swirl,
    fit_lamb_oseen,
    fit_solid_body,
    flux_thetaz_norm,
    flux_thetaz_resolved_turbulent_norm,
    flux_zz_norm,
    integral_time_scale,
    lamb_oseen,
    mean_standard_error,
    separation_length,
    statistical_error,
    swirl_number,
)

# --- synthetic sampled planes --------------------------------------------------------


def polar_mesh(R: float = 1.0, n_r: int = 30, seed: int = 0):
    """Annular-sector faces, graded towards the wall, ring counts varying: unequal areas.

    Returns centres (N, 3), exact areas (N,) and, per face, the largest distance h from its
    centroid to any of its points: on each edge the distance is largest at an end (the
    centroid lies on the sector's mid-ray), so h is the distance to the farthest corner.
    """
    rng = np.random.default_rng(seed)
    edges = R * np.sin(0.5 * np.pi * np.linspace(0.0, 1.0, n_r + 1))  # fine near r = R
    xyz, area, h = [], [], []
    for r1, r2 in zip(edges[:-1], edges[1:], strict=True):
        n_t = max(6, int(round(2 * np.pi * 0.5 * (r1 + r2) / (r2 - r1) / 2)))
        dth = 2 * np.pi / n_t
        th = rng.uniform(0, dth) + dth * np.arange(n_t)  # each ring rotated at random
        rc = (2 / 3) * (r2**3 - r1**3) / (r2**2 - r1**2) * np.sin(dth / 2) / (dth / 2)
        mid = th + dth / 2
        xyz.append(np.column_stack([rc * np.cos(mid), rc * np.sin(mid), np.zeros(n_t)]))
        area.append(np.full(n_t, 0.5 * dth * (r2**2 - r1**2)))
        h_far = max(np.hypot(rr * np.cos(dth / 2) - rc, rr * np.sin(dth / 2)) for rr in (r1, r2))
        h.append(np.full(n_t, h_far))
    return np.vstack(xyz), np.concatenate(area), np.concatenate(h)


def triangle_mesh(R: float = 1.0, n_b: int = 160, n_in: int = 1500, seed: int = 1):
    """Delaunay triangles of random points, denser near the wall, with n_b points on r = R.

    Face centres and areas as a sampled plane gives them (centroid, area of each polygon);
    the meshed domain is the inscribed regular n_b-gon. Also returns each triangle's largest
    centroid-to-vertex distance, the largest centroid-to-point distance.
    """
    rng = np.random.default_rng(seed)
    tb = 2 * np.pi * np.arange(n_b) / n_b
    # graded: more points near the wall, all inside the inscribed polygon
    r_in = R * np.cos(np.pi / n_b) * (1 - 0.97 * rng.uniform(0, 1, n_in) ** 2)
    t_in = rng.uniform(0, 2 * np.pi, n_in)
    pts = np.vstack(
        [
            np.column_stack([R * np.cos(tb), R * np.sin(tb)]),
            np.column_stack([r_in * np.cos(t_in), r_in * np.sin(t_in)]),
            [[0.0, 0.0]],
        ]
    )
    tri = pts[Delaunay(pts).simplices]  # (T, 3, 2)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    cen = tri.mean(axis=1)
    h = np.linalg.norm(tri - cen[:, None, :], axis=2).max(axis=1)
    return np.column_stack([cen, np.zeros(len(cen))]), area, h


def plug_solid_body(xyz: np.ndarray, Omega: float, V_b: float) -> np.ndarray:
    return np.column_stack([-Omega * xyz[:, 1], Omega * xyz[:, 0], np.full(len(xyz), V_b)])


def lamb_oseen_field(xyz: np.ndarray, Omega: float, c: float, centre: tuple[float, float]):
    dx, dy = xyz[:, 0] - centre[0], xyz[:, 1] - centre[1]
    r = np.hypot(dx, dy)
    v = lamb_oseen(r, Omega, c)  # V_theta(r) for r >= 0
    with np.errstate(invalid="ignore", divide="ignore"):
        ux = np.where(r > 0, -v * dy / r, 0.0)
        uy = np.where(r > 0, v * dx / r, 0.0)
    return np.column_stack([ux, uy, np.ones(len(xyz))])


# --- cylindrical components ----------------------------------------------------------


def test_to_cylindrical_pure_rotation_and_radial():
    xyz = np.array([[0.5, 0.0, 0], [0.0, 0.5, 0], [-0.5, 0.0, 0], [0.3, -0.4, 0]])
    U = plug_solid_body(xyz, Omega=2.0, V_b=1.0) + 0.7 * np.column_stack(
        [xyz[:, 0], xyz[:, 1], np.zeros(4)]
    )  # add a radial outflow u_r = 0.7 r
    r, theta, vr, vt, vz = to_cylindrical(xyz, U)
    np.testing.assert_allclose(r, [0.5, 0.5, 0.5, 0.5])
    np.testing.assert_allclose(theta, [0, np.pi / 2, np.pi, np.arctan2(-0.4, 0.3)])
    np.testing.assert_allclose(vt, 2.0 * r)
    np.testing.assert_allclose(vr, 0.7 * r)
    np.testing.assert_allclose(vz, 1.0)


# --- swirl number and fluxes ---------------------------------------------------------


def test_plug_flow_solid_body_on_graded_polar_mesh():
    """S = Omega R / (2 V_b), F_zz_norm = 1, F_tz_norm = Omega R / (2 V_b) (plug flow).

    Faces are exact annular sectors, so sum(area) = pi R^2 and F_zz_norm = 1 to round-off.
    F_theta_z = Omega V_b sum(r_c^2 A): the midpoint rule at the centroid misses exactly the
    polar moment of each face about its centroid, at most A h^2 (h: centroid-to-point bound),
    so the stated tolerance is sum(A h^2) / (pi R^4 / 2) relative.
    """
    R, Omega, V_b = 1.0, 0.8, 1.3
    xyz, area, h = polar_mesh(R)
    assert area.max() / area.min() > 20  # really unequal faces
    U = plug_solid_body(xyz, Omega, V_b)
    # faces outside the cylinder (the inlet annulus) must not count
    far = np.array([[1.5, 0.0, 0.0], [0.0, -1.8, 0.0]])
    xyz_all = np.vstack([xyz, far])
    area_all = np.concatenate([area, [0.5, 0.5]])
    U_all = np.vstack([U, [[5.0, 5.0, 5.0], [-3.0, 9.0, 4.0]]])

    tol = float(np.sum(area * h**2) / (np.pi * R**4 / 2))
    S_exact = Omega * R / (2 * V_b)
    S = swirl_number(xyz_all, area_all, U_all, R)
    assert 1e-5 < tol < 0.01  # a discretisation tolerance, neither vacuous nor loose
    assert abs(S / S_exact - 1) <= tol
    assert flux_zz_norm(xyz_all, area_all, U_all, R, V_b) == pytest.approx(1.0, abs=1e-12)
    ftz = flux_thetaz_norm(xyz_all, area_all, U_all, R, V_b)
    assert abs(ftz / S_exact - 1) <= tol
    # the test can fail: without area weights (or with the outer faces) S is far off
    assert abs(swirl_number(xyz, np.ones_like(area), U, R) / S_exact - 1) > 10 * tol
    assert abs(swirl_number(xyz_all, area_all, U_all, R=2.0) / S_exact - 1) > 10 * tol


def test_plug_flow_solid_body_on_random_triangles():
    """The same check on a Delaunay mesh of triangles of very different sizes.

    The meshed domain is the inscribed n_b-gon: its area A_p = (n_b/2) R^2 sin(2 pi / n_b)
    and polar moment J_p = n_b R^4 sin a (2 + cos a) / 12 (a = 2 pi / n_b) are exact, so
    F_zz_norm = A_p / (pi R^2) to round-off and S = Omega J_p / (R A_p V_b) within the midpoint
    bound sum(A h^2) / J_p. Against the circle's S = Omega R / (2 V_b) the tolerance adds the
    polygon's own defect.
    """
    R, Omega, V_b = 1.0, -1.1, 1.0  # clockwise swirl: S < 0
    xyz, area, h = triangle_mesh(R)
    assert area.max() / area.min() > 20
    U = plug_solid_body(xyz, Omega, V_b)
    n_b = 160
    a = 2 * np.pi / n_b
    A_p = 0.5 * n_b * R**2 * np.sin(a)
    J_p = n_b * R**4 * np.sin(a) * (2 + np.cos(a)) / 12
    assert flux_zz_norm(xyz, area, U, R, V_b) == pytest.approx(A_p / (np.pi * R**2), rel=1e-12)
    S = swirl_number(xyz, area, U, R)
    S_poly = Omega * J_p / (R * A_p * V_b)
    quad_tol = float(np.sum(area * h**2) / J_p)
    assert abs(S / S_poly - 1) <= quad_tol
    S_exact = Omega * R / (2 * V_b)
    assert abs(S / S_exact - 1) <= quad_tol + abs(S_poly / S_exact - 1)
    assert abs(flux_zz_norm(xyz, area, U, R, V_b) - 1) <= 2 * (1 - A_p / (np.pi * R**2))


def test_resolved_turbulent_angular_momentum_flux_of_a_known_correlation():
    """<u_theta' u_z'> = c r/R on a fine polar disc, written as the Cartesian tensor in VTK's
    column order: the flux is (c / R) int r^2 dA / (pi R^3) = c / 2 (V_b = 1). A tensor in
    OpenFOAM's own order (xy, xz in columns 1, 2) gives another value: the order matters."""
    R, c = 0.7, 0.013
    rr = np.linspace(0, R, 401)
    tt = np.linspace(0, 2 * np.pi, 721)
    rc, tc = 0.5 * (rr[1:] + rr[:-1]), 0.5 * (tt[1:] + tt[:-1])
    Rg, Tg = np.meshgrid(rc, tc, indexing="ij")
    area = (0.5 * (rr[1:] ** 2 - rr[:-1] ** 2))[:, None] * np.diff(tt)[None, :]
    xyz = np.stack([Rg * np.cos(Tg), Rg * np.sin(Tg), np.zeros_like(Rg)], -1).reshape(-1, 3)
    tz = c * Rg / R
    t = np.zeros((Rg.size, 6))
    t[:, 0] = t[:, 1] = t[:, 2] = 0.05  # normal stresses do not enter
    t[:, 5] = (-np.sin(Tg) * tz).ravel()  # xz
    t[:, 4] = (np.cos(Tg) * tz).ravel()  # yz
    t[:, 3] = 0.02  # xy does not enter
    got = flux_thetaz_resolved_turbulent_norm(xyz, area.ravel(), t, R=R)
    assert got == pytest.approx(c / 2, rel=1e-5)  # midpoint rule in r
    foam_order = t[:, [0, 3, 5, 1, 4, 2]]
    assert abs(flux_thetaz_resolved_turbulent_norm(xyz, area.ravel(), foam_order, R=R)
               - c / 2) > 0.1 * c / 2


def test_design_swirl_thesis_numbers_and_delta():
    # V_theta,i = 0.11, V_r,i = 0.23, h = 1.087 R give S_d = 0.22
    assert design_swirl(0.11, 0.23, 1.087, 1.0) == pytest.approx(0.22, abs=5e-4)
    assert design_swirl(0.11, 0.23, 2 * 1.087, 2.0) == pytest.approx(0.22, abs=5e-4)
    assert boundary_layer_delta(1e5) == pytest.approx(0.37 / 10.0, rel=1e-12)  # 1e5^-0.2 = 0.1


# --- vortex centre -------------------------------------------------------------------


@pytest.mark.parametrize("centre", [(0.04, 0.0), (-0.03, 0.025)])
def test_vortex_centre_plane_off_axis(centre):
    """A Lamb-Oseen vortex at (0.04 R, 0), on a mesh centred on the axis, found within 0.005 R.

    2 % noise (of the peak swirl velocity) on the in-plane velocity, fixed seed.
    """
    xyz, area, _ = polar_mesh(n_r=40)
    U = lamb_oseen_field(xyz, Omega=2.0, c=0.3, centre=centre)
    rng = np.random.default_rng(3)
    U[:, :2] += 0.02 * 0.64 * 2.0 * 0.3 * rng.standard_normal((len(xyz), 2))
    xc, yc = vortex_centre_plane(xyz, area, U)
    assert np.hypot(xc - centre[0], yc - centre[1]) < 0.005
    # the cylinder axis itself would fail this test
    assert np.hypot(*centre) > 0.005


def test_vortex_centre_plane_spiral_inflow():
    """A converging spiral (radial inflow near the core) still has its in-plane zero at the
    centre; a vortex in a uniform cross-flow has it where the cross-flow cancels the swirl."""
    xyz, area, _ = polar_mesh(n_r=40)
    centre = (0.04, 0.0)
    U = lamb_oseen_field(xyz, Omega=2.0, c=0.3, centre=centre)
    dx, dy = xyz[:, 0] - centre[0], xyz[:, 1] - centre[1]
    sink = -0.5 * np.exp(-(dx**2 + dy**2) / 0.09)  # u_r = -0.5 r exp(-r^2 / c^2)
    U[:, 0] += sink * dx
    U[:, 1] += sink * dy
    xc, yc = vortex_centre_plane(xyz, area, U)
    assert np.hypot(xc - centre[0], yc - centre[1]) < 0.005
    # solid-body rotation (Omega = 2) in a cross-flow U_y = -0.1: zero at x = 0.05 exactly
    U = plug_solid_body(xyz, 2.0, 1.0)
    U[:, 1] -= 0.1
    xc, yc = vortex_centre_plane(xyz, area, U)
    assert xc == pytest.approx(0.05, abs=1e-9) and yc == pytest.approx(0.0, abs=1e-9)


def test_vortex_centre_line_off_line_vortex():
    """A vortex centred off the line, at (0.04, 0.02): U_y on y = 0 still vanishes at x = 0.04."""
    x = np.linspace(-1, 1, 81)
    pts = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    U = lamb_oseen_field(pts, Omega=2.0, c=0.3, centre=(0.04, 0.02))
    assert vortex_centre_line(x, U[:, 1]) == pytest.approx(0.04, abs=0.005)


def test_vortex_centre_line_and_shift():
    x = np.linspace(-1, 1, 81)
    x0 = 0.04
    rng = np.random.default_rng(4)
    uy = lamb_oseen(x - x0, 2.0, 0.3) + 0.01 * rng.standard_normal(x.size)
    uy[[0, -1]] = 0.0  # no-slip walls: zeros the search must skip
    xc = vortex_centre_line(x, uy)
    assert abs(xc - x0) < 0.005
    xs, vs = shift_profile(x, uy, xc)
    np.testing.assert_allclose(xs, x - xc)
    grid, vg = shift_profile(x, uy, xc, onto=x)
    assert np.isnan(vg[-1]) and np.isfinite(vg[0])  # shifted right edge is out of range
    # after the shift the Lamb-Oseen fit sees a centred vortex
    omega, c, _ = fit_lamb_oseen(grid[np.isfinite(vg)], vg[np.isfinite(vg)])
    assert omega == pytest.approx(2.0, rel=0.03) and c == pytest.approx(0.3, rel=0.03)


# --- vortex fits ---------------------------------------------------------------------


def test_lamb_oseen_formula():
    x = np.array([-1.0, -1e-6, 0.0, 1e-6, 0.5])
    v = lamb_oseen(x, 2.0, 0.3)
    np.testing.assert_allclose(v[1:4], 2.0 * x[1:4], rtol=1e-6)  # V = Omega x at the centre
    assert v[4] == pytest.approx(2.0 * 0.09 / 0.5 * (1 - np.exp(-0.25 / 0.09)), rel=1e-12)
    assert v[0] == pytest.approx(-2.0 * 0.09 * (1 - np.exp(-1 / 0.09)), rel=1e-12)  # odd
    s = np.linspace(0.5, 2, 150001)
    g = -np.expm1(-(s**2)) / s  # the peak constants used for the starting guess
    assert s[np.argmax(g)] == pytest.approx(1.1209190, abs=2e-5)
    assert g.max() == pytest.approx(0.6381726, abs=1e-6)


@pytest.mark.parametrize(
    ("Omega", "c", "odd"), [(2.0, 0.3, True), (-1.5, 0.45, True), (2.0, 0.3, False)]
)
def test_fit_lamb_oseen_noisy(Omega, c, odd):
    """2 % noise (Gaussian, std 2 % of the peak |V|, fixed seed) -> Omega and c within 2 %."""
    x = np.linspace(-1, 1, 201)
    v = lamb_oseen(x, Omega, c)
    rng = np.random.default_rng(5)
    noise = 0.02 * np.abs(v).max() * rng.standard_normal(x.size)
    data = (v if odd else np.abs(v)) + noise  # odd=False: V_theta >= 0 on both sides
    if not odd:
        data = np.sign(Omega) * data
    om, cc, rms = fit_lamb_oseen(x, data, odd=odd)
    assert om == pytest.approx(Omega, rel=0.02)
    assert cc == pytest.approx(c, rel=0.02)
    assert rms == pytest.approx(0.02 * np.abs(v).max(), rel=0.15)  # residual = the noise


def test_fit_lamb_oseen_bad_start():
    """The starting guess is taken from the peak: an outlier there must not wreck the fit."""
    x = np.linspace(-1, 1, 201)
    v = lamb_oseen(x, 1.0, 0.2)
    v[180] += 0.4  # a spike at x = 0.8, larger than the true peak
    om, cc, _ = fit_lamb_oseen(x, v)
    assert om == pytest.approx(1.0, rel=0.05) and cc == pytest.approx(0.2, rel=0.05)


def test_solid_body_and_better_fit():
    x = np.linspace(-1, 1, 101)
    omega, rms = fit_solid_body(x, 1.7 * x, r_max=0.5)
    assert omega == pytest.approx(1.7, rel=1e-12) and rms == pytest.approx(0.0, abs=1e-12)
    # a solid-body profile inside |x| < 0.5, wall region beyond it ignored
    v = np.where(np.abs(x) < 0.5, 1.7 * x, 0.0)
    omega, rms = fit_solid_body(x, v, r_max=0.45)
    assert omega == pytest.approx(1.7, rel=1e-12)
    assert better_fit(x, v, r_max=0.45).better == "solid_body"
    lo = better_fit(x, lamb_oseen(x, 2.0, 0.3))
    assert lo.better == "lamb_oseen"
    assert lo.rms_lamb_oseen < 1e-6 < lo.rms_solid_body
    assert lo.Omega_lamb_oseen == pytest.approx(2.0, rel=1e-6) and lo.c == pytest.approx(0.3)


def test_centre_slope_and_vorticity():
    x = np.linspace(-1, 1, 201)
    v = lamb_oseen(x, 2.0, 0.3)
    # V = Omega x (1 - x^2 / (2 c^2) + ...): over |x| <= 0.05 the slope is within 1 % of Omega
    slope = centre_slope(x, v, half_width=0.05)
    assert slope == pytest.approx(2.0, rel=0.01)
    assert axial_vorticity_from_slope(slope) == pytest.approx(4.0, rel=0.01)
    assert centre_slope(x, v + 0.3, half_width=0.05) == pytest.approx(slope)  # intercept free


# --- time series ---------------------------------------------------------------------


def ar1(phi: float, n: int, seed: int, sigma_e: float = 1.0, burn: int = 2000) -> np.ndarray:
    """Stationary AR(1): u_k = phi u_{k-1} + e_k (burn-in discarded)."""
    e = sigma_e * np.random.default_rng(seed).standard_normal(n + burn)
    return lfilter([1.0], [1.0, -phi], e)[burn:]


def test_autocorrelation_of_ar1():
    rho = autocorrelation(ar1(0.8, 2**16, seed=6))
    np.testing.assert_allclose(rho[:5], 0.8 ** np.arange(5), atol=0.02)


@pytest.mark.parametrize("method", ["zero_crossing", "window"])
@pytest.mark.parametrize("seed", [7, 8, 9])
def test_integral_time_scale_ar1(method, seed):
    """tau = dt (1 + phi) / (2 (1 - phi)) (trapezoid integral of rho_k = phi^k) within 10 %.

    phi = 0.9, dt = 1e-3 -> tau = 9.5e-3; 2^18 samples. Over 40 seeds the zero-crossing
    estimate had a spread of 3.5 % (worst 12 % at 2^16-2^18 samples), the window one 3 %.
    """
    phi, dt, n = 0.9, 1e-3, 2**18
    tau_exact = dt * (1 + phi) / (2 * (1 - phi))
    t = 0.5 + dt * np.arange(n)
    tau = integral_time_scale(t, ar1(phi, n, seed), method=method)
    assert tau == pytest.approx(tau_exact, rel=0.10)
    # white noise (phi = 0) has tau = dt / 2 with this definition: checks the half sample at
    # lag 0, which the 10 % above cannot see (it is 5 % of the AR(1) value)
    white = integral_time_scale(t, np.random.default_rng(seed).standard_normal(n), method=method)
    assert white == pytest.approx(0.5 * dt, rel=0.1)


def test_integral_time_scale_nonuniform_sampling():
    phi, dt, n = 0.9, 1e-3, 2**17
    t = dt * np.arange(n)
    u = ar1(phi, n, seed=10)
    keep = np.ones(n, bool)
    keep[1::7] = False  # drop samples: the record is resampled to its median step
    tau = integral_time_scale(t[keep], u[keep])
    assert tau == pytest.approx(dt * (1 + phi) / (2 * (1 - phi)), rel=0.15)


def test_statistical_error_matches_spread_of_means():
    """eps * |<u>| must equal the standard deviation of the time mean over many records.

    1000 independent AR(1) records (phi = 0.9, 4000 samples each, mean 2). The exact spread of
    the mean is sigma sqrt((1 + phi) / ((1 - phi) N)), sigma^2 = 1 / (1 - phi^2); the sampled
    spread is known to 1/sqrt(2*1000) = 2.2 % and eps (averaged over 100 records) to about
    1 %; the zero-crossing tau is biased by about +2 % on records this short. Tolerances: 6 %
    for the sampled spread against the exact one, 8 % for eps against both.
    """
    phi, dt, n, m = 0.9, 1e-3, 4000, 1000
    e = np.random.default_rng(11).standard_normal((m, n + 500))
    u = 2.0 + lfilter([1.0], [1.0, -phi], e, axis=1)[:, 500:]
    t = dt * np.arange(n)
    T1, T2 = t[0], t[-1]
    exact = np.sqrt(1 / (1 - phi**2) * (1 + phi) / ((1 - phi) * n))
    observed = float(np.std(u.mean(axis=1), ddof=1))
    assert observed == pytest.approx(exact, rel=0.06)  # the records are what they claim
    for method in ("zero_crossing", "window"):
        eps = [statistical_error(t, ui, T1, T2, method=method)[0] * ui.mean() for ui in u[:100]]
        assert np.mean(eps) == pytest.approx(exact, rel=0.08)
        assert np.mean(eps) == pytest.approx(observed, rel=0.08)
    # treating the samples as independent (tau = dt / 2) would be far off: the test can fail
    assert np.std(u[0]) / np.sqrt(n) < 0.5 * observed
    # the window restricts the record: the first half alone has a larger error
    e_half, _ = statistical_error(t, u[0], T1, 0.5 * T2)
    assert e_half > statistical_error(t, u[0], T1, T2)[0]


@pytest.mark.parametrize("phi", [0.0, 0.3, 0.5])
def test_mean_standard_error_of_short_correlated_series(phi):
    """12 samples of an AR(1) series (as the study's plane samples of S): the rms estimated
    error over 4000 records against the exact spread of the mean of 12 samples,
    sqrt((n + 2 sum_k (n - k) phi^k) / n^2 / (1 - phi^2)). Measured: 1.09, 0.95, 0.86 of it
    for phi = 0, 0.3, 0.5 (the lag-1 estimate from 12 samples is biased low); the naive
    s / sqrt(n) gives 0.56 at phi = 0.5."""
    n, m = 12, 4000
    e = np.random.default_rng(3).standard_normal((m, n + 200))
    u = lfilter([1.0], [1.0, -phi], e, axis=1)[:, 200:]
    k = np.arange(1, n)
    exact = np.sqrt((n + 2 * np.sum((n - k) * phi**k)) / n**2 / (1 - phi**2))
    assert float(np.std(u.mean(axis=1), ddof=1)) == pytest.approx(exact, rel=0.04)
    est = np.sqrt(np.mean([mean_standard_error(x)[0] ** 2 for x in u]))
    assert 0.8 * exact < est < 1.15 * exact
    r1 = np.mean([mean_standard_error(x)[1] for x in u])
    assert r1 == pytest.approx(phi - (1 + 4 * phi) / n, abs=0.06)  # the known small-n bias
    if phi == 0.5:
        assert np.sqrt(np.mean(u.var(axis=1, ddof=1) / n)) < 0.6 * exact


def test_mean_standard_error_needs_three_samples():
    with pytest.raises(ValueError, match="at least 3"):
        mean_standard_error([1.0, 2.0])


def test_statistical_error_zero_mean_is_inf():
    t = np.arange(100.0)
    u = np.tile([1.0, -1.0], 50)
    assert statistical_error(t, u, 0.0, 99.0)[0] == float("inf")


# --- separation length ---------------------------------------------------------------


def wall_velocity(z: np.ndarray, zs: float, ze: float) -> np.ndarray:
    """Negative exactly for zs < z < ze downstream of z = -0.3 (and for z < -0.3 upstream)."""
    return 0.2 * (z - zs) * (z - ze) * (z + 0.3)


def test_separation_length_constructed():
    """Zone built on (0.12, 1.35) on a jittered grid: length 1.23 within the chord error.

    The zero of the chord between two samples dz apart is off by at most
    |f''| dz^2 / (8 |f'|) at the root (to leading order): 1.4e-3 at the start, 1.3e-3 at the
    end for dz <= 0.06. That bound, computed from the grid, is the tolerance.
    """
    zs, ze = 0.12, 1.35
    rng = np.random.default_rng(12)
    z = np.sort(np.arange(-0.8, 6.0, 0.05) + rng.uniform(0, 0.01, 136))
    zone = separation_length(z, wall_velocity(z, zs, ze))
    dz = float(np.max(np.diff(z)))

    def bound(z0: float) -> float:
        d1 = 0.2 * ((z0 - ze) * (z0 + 0.3) + (z0 - zs) * (z0 + 0.3) + (z0 - zs) * (z0 - ze))
        d2 = 0.2 * (6 * z0 - 2 * (zs + ze - 0.3))
        return abs(d2) * dz**2 / (8 * abs(d1))

    assert zone.start == pytest.approx(zs, abs=bound(zs))
    assert zone.end == pytest.approx(ze, abs=bound(ze))
    assert zone.length == pytest.approx(ze - zs, abs=bound(zs) + bound(ze))
    assert bound(zs) + bound(ze) < 0.01 * (ze - zs)


def test_separation_length_edge_cases():
    z = np.linspace(-1.0, 5.0, 121)
    # reversed flow already at z = 0 (upstream part excluded): starts at z = 0
    zone = separation_length(z, wall_velocity(z, -0.2, 0.8))
    assert zone.start == 0.0 and zone.end == pytest.approx(0.8, abs=1e-3)
    # no reversed flow downstream of z = 0
    assert separation_length(z, np.abs(z) + 0.1) == (0.0, 0.0, 0.0)
    # still reversed at the last sample: ends there
    assert separation_length(z, np.where(z > 2.0, -1.0, 1.0)).end == 5.0
    # two zones split by a short positive blip: merged with min_gap, not without
    v = np.where((z > 0.5) & (z < 2.0), -0.1, 0.1)
    v[(z > 1.2) & (z < 1.3)] = 0.05
    assert separation_length(z, v).end == pytest.approx(1.2, abs=0.05)
    assert separation_length(z, v, min_gap=0.2).end == pytest.approx(2.0, abs=0.05)

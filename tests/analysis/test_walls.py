"""Liner boundary-layer thicknesses of a 1/7 power law, and wall statistics by face area."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.boundarylayer import ring_profile, thickness
from analysis.walls import patch_stats


def power_law(y: np.ndarray, delta: float, U_e: float = 1.3) -> np.ndarray:
    """V = U_e (y / delta)^(1/7) up to delta, U_e beyond: delta_99 = 0.99^7 delta and
    delta* = delta / 8 (Schlichting & Gersten 2000, ch. 18)."""
    return U_e * np.minimum(y / delta, 1.0) ** (1 / 7)


def test_power_law_thicknesses():
    delta = 0.05
    y = np.geomspace(2e-5, 0.4, 400)
    bl = thickness(y, power_law(y, delta), z=1.72)
    assert bl.reason is None and bl.U_e == pytest.approx(1.3)
    assert bl.y_e == pytest.approx(delta, rel=0.03)  # the first sample at U_e
    assert bl.delta_99 == pytest.approx(0.99**7 * delta, rel=2e-3)
    assert bl.delta_star == pytest.approx(delta / 8, rel=0.01)


def test_unresolved_and_edgeless_profiles_are_null_with_reasons():
    y = np.linspace(0.02, 0.4, 20)  # first point beyond delta_99 = 0.0093
    bl = thickness(y, power_law(y, 0.01))
    assert bl.delta_99 is None and bl.reason.startswith("not resolved")
    assert bl.y_first == pytest.approx(0.02)
    bl = thickness(y, 1.0 + y)  # still rising at the end
    assert bl.delta_99 is None and bl.reason.startswith("no edge")


def test_ring_profile_of_a_swirling_layer():
    """Rings of faces at 40 radii, 64 angles each, V_z and V_theta both 1/7 laws: the ring
    means give the wall-parallel speed sqrt(2) U (y / delta)^(1/7), so the same thicknesses."""
    delta, n_theta = 0.08, 64
    y = np.geomspace(1e-4, 0.45, 40)
    th = np.linspace(0, 2 * np.pi, n_theta, endpoint=False)
    Y, TH = np.meshgrid(y, th, indexing="ij")
    r = 1.0 - Y.ravel()
    xyz = np.column_stack([r * np.cos(TH.ravel()), r * np.sin(TH.ravel()), np.zeros(r.size)])
    v = power_law(Y.ravel(), delta, 1.0)
    U = np.column_stack([-v * np.sin(TH.ravel()), v * np.cos(TH.ravel()), v])
    yy, vv = ring_profile(xyz, np.ones(r.size), U)
    np.testing.assert_allclose(yy, y, rtol=1e-9)  # 1 - (1 - y) loses digits
    np.testing.assert_allclose(vv, np.sqrt(2) * power_law(y, delta, 1.0), rtol=1e-12)
    bl = thickness(yy, vv)
    assert bl.delta_99 == pytest.approx(0.99**7 * delta, rel=0.01)


def test_patch_stats_weighted_by_area():
    a = np.array([1.0, 2.0, 3.0, 4.0])
    yp = np.array([0.5, 3.0, 10.0, 40.0])
    tau = np.array([[0.0, 0.0, 0.01], [0.0, 0.02, 0.0], [0.03, 0.0, 0.04], [0.0, 0.0, -0.1]])
    p = patch_stats("liner", a, yp, tau, V_b=2.0)
    assert p.yplus_mean == pytest.approx((0.5 + 6 + 30 + 160) / 10)
    assert p.yplus_max == 40.0
    assert p.yplus_fraction_above == {"1": 0.9, "5": 0.7, "30": 0.4}
    mags = np.array([0.01, 0.02, 0.05, 0.1]) / 4.0  # |tau| / V_b^2
    assert p.tau_mean == pytest.approx(np.sum(a * mags) / 10)
    assert p.tau_max == pytest.approx(0.025) and p.cf_mean == pytest.approx(2 * p.tau_mean)
    q = patch_stats("head", a, None, None)
    assert q.yplus_mean is None and q.tau_mean is None and q.area == 10.0

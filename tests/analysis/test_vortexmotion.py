"""A Lamb-Oseen vortex precessing at a known radius and frequency."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.measures import lamb_oseen
from analysis.vortexmotion import axial_vorticity, centres, vorticity_centroid, wander

H = 0.02
A, F, DT, N = 0.05, 0.4, 0.2, 250  # precession radius (R), frequency (V_b / R), step, samples


def disc() -> tuple[np.ndarray, np.ndarray]:
    g = np.arange(-1 + H / 2, 1, H)
    X, Y = np.meshgrid(g, g)
    keep = np.hypot(X, Y) < 1.0
    xyz = np.column_stack([X[keep], Y[keep], np.zeros(keep.sum())])
    return xyz, np.full(keep.sum(), H * H)


def vortex(xyz: np.ndarray, centre: tuple[float, float], Omega: float = 2.0,
           c: float = 0.3) -> np.ndarray:
    dx, dy = xyz[:, 0] - centre[0], xyz[:, 1] - centre[1]
    r = np.hypot(dx, dy)
    vt = lamb_oseen(r, Omega, c)
    with np.errstate(invalid="ignore", divide="ignore"):
        s, co = np.where(r > 0, dy / r, 0.0), np.where(r > 0, dx / r, 0.0)
    return np.column_stack([-vt * s, vt * co, np.ones(r.size)])


def test_vorticity_of_a_lamb_oseen_vortex():
    """omega_z = 2 Omega exp(-r^2 / c^2) (the derivative of r V_theta over r)."""
    xyz, _ = disc()
    w = axial_vorticity(xyz, vortex(xyz, (0.0, 0.0)))
    r = np.hypot(xyz[:, 0], xyz[:, 1])
    inner = r < 0.9  # the hull's edge has one-sided triangles
    exact = 4.0 * np.exp(-((r / 0.3) ** 2))
    assert np.max(np.abs(w - exact)[inner]) < 0.015 * 4.0  # 1.3 % of the peak, at the centre


def test_centre_of_an_off_axis_vortex():
    xyz, area = disc()
    for centre in ((0.05, 0.0), (0.031, -0.027), (-0.2, 0.1)):
        xc, yc = vorticity_centroid(xyz, area, vortex(xyz, centre))
        assert np.hypot(xc - centre[0], yc - centre[1]) < 2e-3  # a tenth of the spacing
    xc, yc = vorticity_centroid(xyz, area, vortex(xyz, (0.05, 0.0), Omega=-2.0))  # clockwise
    assert xc == pytest.approx(0.05, abs=2e-3)


def test_precession_radius_and_strouhal_number():
    xyz, area = disc()
    t = DT * np.arange(N)
    U = np.stack([vortex(xyz, (0.01 + A * np.cos(2 * np.pi * F * s), A * np.sin(2 * np.pi * F * s)))
                  for s in t])
    xc, yc = centres(xyz, area, U)
    w = wander(t, xc, yc)
    assert w.mean_centre[0] == pytest.approx(0.01, abs=1e-3) and w.mean_offset < 0.012
    assert w.rms_radius == pytest.approx(A, rel=0.03)
    assert w.max_radius == pytest.approx(A, rel=0.06)
    # St = f 2R / V_b = 0.8, anticlockwise (positive); bins of 2 / (125 * 0.2) = 0.08
    assert w.St_resolution == pytest.approx(0.08)
    assert w.St == pytest.approx(2 * F, abs=w.St_resolution / 2)
    back = wander(t, xc, -yc)  # the mirror image precesses clockwise
    assert back.St == pytest.approx(-2 * F, abs=w.St_resolution / 2)
    few = wander(t[:10], xc[:10], yc[:10])
    assert few.St is None and "16" in few.reason and few.rms_radius > 0

"""Streamline rotation in a helical field of known pitch, and one with reversed flow."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

from analysis.streamrotation import (
    SEED_RADII,
    azimuthal_means,
    layer_edges,
    profile_revolutions,
    revolutions_along,
    trace,
)

H, OMEGA, W, Z6 = 0.05, 2.0, 1.0, 6.98


def helix(p: np.ndarray, bubble: bool) -> np.ndarray:
    """V_z = W, V_theta = Omega r (1 - r^2 / 2): dtheta/dz = Omega (1 - r^2 / 2) / W, so a
    streamline at radius r turns Omega (1 - r^2 / 2) L / (2 pi W) times over a length L.
    With ``bubble``, V_z < 0 in a ring about r = 0.4, z = 3."""
    r = np.hypot(p[:, 0], p[:, 1])
    th = np.arctan2(p[:, 1], p[:, 0])
    vt = OMEGA * r * (1 - r**2 / 2)
    vz = np.full(r.size, W)
    if bubble:
        vz = W - 2 * W * np.exp(-(((r - 0.4) / 0.1) ** 2 + ((p[:, 2] - 3.0) / 0.3) ** 2))
    return np.column_stack([-vt * np.sin(th), vt * np.cos(th), vz])


def cylinder(bubble: bool):
    n = int(round(2 / H))
    box = pv.ImageData(dimensions=(n + 1, n + 1, int(round(7.5 / H)) + 1), spacing=(H, H, H),
                       origin=(-1, -1, -0.25)).cast_to_unstructured_grid()
    c = box.cell_centers().points
    mesh = box.extract_cells(np.nonzero(np.hypot(c[:, 0], c[:, 1]) < 1.0)[0])
    mesh.point_data["UMean"] = helix(np.asarray(mesh.points), bubble)
    centres = np.asarray(mesh.cell_centers().points)
    mesh.cell_data["UMean"] = helix(centres, bubble)
    vol = np.abs(mesh.compute_cell_sizes(length=False, area=False).cell_data["Volume"])
    means = azimuthal_means(centres, vol, mesh.cell_data["UMean"], np.linspace(0, 1, 21),
                            layer_edges(centres[:, 2], -0.5, 7.5))
    return mesh, means


def exact(r: float) -> float:
    return OMEGA * (1 - r**2 / 2) * Z6 / (2 * np.pi * W)


def test_helix_revolutions_traced_and_from_the_means():
    mesh, (rm, zm, mean) = cylinder(bubble=False)
    lines = trace(mesh, SEED_RADII, 0.0, Z6)
    for r0, pts in zip(SEED_RADII, lines, strict=True):
        rev, r_end, why = revolutions_along(pts, Z6)
        assert why is None
        # linear interpolation of the cubic V_theta within the cells: 0.12 % at most
        assert rev == pytest.approx(exact(r0), rel=2e-3)
        assert r_end == pytest.approx(r0, abs=1e-3)  # V_r = 0: the radius is kept
        prof, why_p = profile_revolutions(rm, zm, mean, r0, 0.0, Z6)
        assert why_p is None and prof == pytest.approx(exact(r0), rel=6e-3)


def test_reversed_flow_is_reported():
    mesh, (rm, zm, mean) = cylinder(bubble=True)
    lines = trace(mesh, SEED_RADII, 0.0, Z6)
    rev, _, why = revolutions_along(lines[1], Z6)  # the seed at r = 0.4 runs into the ring
    assert rev is None and why.startswith("meets reversed flow")
    assert 2.6 < lines[1][:, 2].max() < 3.0  # stopped at the ring's upstream edge
    prof, why_p = profile_revolutions(rm, zm, mean, 0.4, 0.0, Z6)
    assert prof is None and ("reversed" in why_p)
    # the seed at r = 0.8 passes well outside the ring (V_z > 0.99 W there)
    rev, _, why = revolutions_along(lines[3], Z6)
    assert why is None and rev == pytest.approx(exact(0.8), rel=2e-3)


def test_revolutions_along_a_drawn_helix():
    """Points on a helix of pitch 2 (one turn per 2 R of z), sampled coarsely, z beyond z_6."""
    z = np.linspace(0.0, 8.0, 401)
    pts = np.column_stack([0.5 * np.cos(np.pi * z), 0.5 * np.sin(np.pi * z), z])
    rev, r_end, why = revolutions_along(pts, Z6)
    assert why is None and rev == pytest.approx(Z6 / 2, rel=1e-12)
    assert r_end == pytest.approx(0.5, rel=1e-12)
    rev, _, why = revolutions_along(pts[pts[:, 2] < 5.0], Z6)
    assert rev is None and why.startswith("ends at z = 4.98")

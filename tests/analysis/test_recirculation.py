"""Recirculation zones of a known field: a toroidal bubble at the liner and one on the axis."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

from analysis.recirculation import Geometry, recirculation_zones, zone_kind

H = 0.04  # cell size of the synthetic cylinder, R = 1, length 4


@pytest.fixture(scope="module")
def bubbles():
    n = int(round(2 / H))
    box = pv.ImageData(dimensions=(n + 1, n + 1, int(round(4 / H)) + 1), spacing=(H, H, H),
                       origin=(-1, -1, 0)).cast_to_unstructured_grid()
    c = box.cell_centers().points
    mesh = box.extract_cells(np.nonzero(np.hypot(c[:, 0], c[:, 1]) < 1.0)[0])
    c = mesh.cell_centers().points
    r, z = np.hypot(c[:, 0], c[:, 1]), c[:, 2]
    # V_z < 0 inside a torus of elliptic section (centre r = 0.8, z = 0.6, half-axes 0.1 and
    # 0.5) and inside an ellipsoid on the axis (z = 2.5, half-axes 0.3 and 0.6)
    torus = ((r - 0.8) / 0.1) ** 2 + ((z - 0.6) / 0.5) ** 2 - 1.0
    axis = (r / 0.3) ** 2 + ((z - 2.5) / 0.6) ** 2 - 1.0
    U = np.zeros((r.size, 3))
    U[:, 2] = np.minimum(torus, axis)
    mesh.cell_data["UMean"] = U
    return recirculation_zones(mesh, Geometry(R=1.0, L_c=4.0, z_piston=-1.0))


def test_two_zones_of_the_known_volumes_kinds_and_extents(bubbles):
    assert len(bubbles.zones) == 2 and bubbles.small_zones == 0
    tor, cen = bubbles.zones  # largest first
    # Pappus: 2 pi r_0 (pi a b); the ellipsoid 4/3 pi a^2 b
    assert tor.kind == "toroidal" and cen.kind == "central"
    assert tor.volume == pytest.approx(2 * np.pi * 0.8 * np.pi * 0.1 * 0.5, rel=0.01)
    assert cen.volume == pytest.approx(4 / 3 * np.pi * 0.3**2 * 0.6, rel=0.02)
    assert bubbles.total_volume == pytest.approx(tor.volume + cen.volume, rel=1e-12)
    # extents from cell centres: within one cell of the exact ones
    for got, want in ((tor.z_min, 0.1), (tor.z_max, 1.1), (tor.r_min, 0.7), (tor.r_max, 0.9),
                      (cen.z_min, 1.9), (cen.z_max, 3.1), (cen.r_max, 0.3)):
        assert got == pytest.approx(want, abs=H)
    assert cen.r_min < H and cen.r_centroid < 0.3
    assert tor.z_centroid == pytest.approx(0.6, abs=1e-9)  # symmetric about its mid-plane
    assert tor.circumference_fraction == 1.0 and cen.circumference_fraction == 1.0
    assert tor.Vz_min == pytest.approx(-1.0, abs=0.05) and cen.Vz_min >= -1.0


def test_zone_kinds():
    geo = Geometry(R=1.0, L_c=10.0, z_piston=-0.5)
    #            r_min, r_max, z_min, z_centroid, r_centroid
    assert zone_kind(0.9, 1.0, 0.05, 0.4, 0.95, geo) == "toroidal"
    assert zone_kind(0.9, 1.0, 4.0, 5.0, 0.95, geo) == "liner"
    assert zone_kind(0.0, 0.3, 3.0, 4.0, 0.1, geo) == "central"
    assert zone_kind(1.1, 1.5, -1.0, -0.7, 1.3, geo) == "piston_step"
    assert zone_kind(0.2, 0.8, -0.5, -0.4, 0.5, geo) == "piston_top"
    assert zone_kind(1.1, 1.9, -0.3, -0.1, 1.5, geo) == "port"
    assert zone_kind(0.3, 0.5, 9.4, 9.5, 0.4, geo) == "head"
    assert zone_kind(0.0, 0.2, 11.0, 12.0, 0.1, geo) == "exhaust"

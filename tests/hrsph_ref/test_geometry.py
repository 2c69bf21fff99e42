"""Geometry: STL round trips, signed distances at known points, masks, refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hrsph_ref import geometry as g


def _fine_sphere_bounds(subdiv: int) -> tuple[float, float]:
    """An icosphere of the unit sphere lies between its inscribed radius and 1."""
    t = g.sphere_triangles(1.0, subdiv)
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    r_in = float(np.abs((n * t[:, 0]).sum(axis=1)).min())
    return r_in, 1.0


@pytest.mark.parametrize("ascii", [False, True])
def test_unit_sphere_signed_distance_from_stl(tmp_path, ascii):
    path = g.write_stl(tmp_path / "sphere.stl", g.sphere_triangles(1.0, 3), ascii=ascii)
    tri = g.read_stl(path)
    r_in, _ = _fine_sphere_bounds(3)
    rng = np.random.default_rng(1)
    dirs = rng.normal(size=(50, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    radii = rng.uniform(0.0, 3.0, size=50)
    pts = dirs * radii[:, None]
    sd = g.signed_distance_3d(pts, tri)
    exact = radii - 1.0  # the unit sphere's signed distance
    # The faceted surface lies between r_in and 1, so the error is at most 1 - r_in (0.005).
    assert np.all(np.abs(sd - exact) <= (1.0 - r_in) + 1e-12)
    assert 1.0 - r_in < 6e-3
    assert np.all(np.sign(sd[np.abs(exact) > 0.01]) == np.sign(exact[np.abs(exact) > 0.01]))
    assert g.signed_distance_3d([[0.0, 0.0, 0.0]], tri)[0] == pytest.approx(-r_in, abs=2e-3)


def test_unit_square_signed_distance_from_stl(tmp_path):
    path = g.write_stl(tmp_path / "sq.stl", g.rectangle_triangles((0, 0), (1, 1), -1, 1))
    tri = g.read_stl(path)
    pts3 = np.array([[0.5, 0.5, 0], [0.25, 0.5, 0], [2.0, 0.5, 0], [2.0, 2.0, 0], [0.5, -0.1, 0]])
    # 3-D distance to the extruded box at z = 0 is the 2-D distance to the square.
    exact = np.array([-0.5, -0.25, 1.0, math.sqrt(2.0), 0.1])
    assert np.allclose(g.signed_distance_3d(pts3, tri), exact, atol=1e-12)
    seg = g.section_z(tri)
    assert np.allclose(g.signed_distance_2d(pts3[:, :2], seg), exact, atol=1e-12)


def test_cylinder_section_distance_on_a_mesh():
    tri = g.cylinder_triangles((0.5, 0.5), 0.2, 256)
    n = 64
    x = np.stack(np.meshgrid(np.arange(n) / n, np.arange(n) / n, indexing="ij")).reshape(2, -1)
    sd = g.signed_distance_periodic_2d(x, g.section_z(tri), 1.0)
    exact = np.hypot(x[0] - 0.5, x[1] - 0.5) - 0.2
    # 256-gon of equal area: vertex radius 1.00003 R, edge midpoint radius 0.99995 R
    assert np.abs(sd - exact).max() < 2e-5


def test_periodic_wall_across_the_edge():
    # A wall band y in [-0.1, 0.1] seen through the periodic edge at y = 1.
    tri = g.rectangle_triangles((-1.0, -0.1), (2.0, 0.1))
    x = np.array([[0.5, 0.5, 0.5, 0.5], [0.0, 0.95, 0.5, 0.15]])
    sd = g.signed_distance_periodic_2d(x, g.section_z(tri), 1.0)
    assert np.allclose(sd, [-0.1, -0.05, 0.4, 0.05], atol=1e-12)


def test_masks_at_known_distances():
    h = 0.1
    sd = np.array([-1.0, -0.2, -0.15, -0.1, 0.0, 0.1, 0.15, 0.2, 1.0])
    assert np.array_equal(g.mask_from_distance(sd, "heaviside", h),
                          [1, 1, 1, 1, 0.5, 0, 0, 0, 0])
    # band 4 cells = 0.4 centred on the surface: s = (sd + 0.2) / 0.4
    smooth = g.mask_from_distance(sd, "smooth", h, band=4)
    assert np.allclose(smooth, [1, 1, 1 - 1 / 24, 5 / 6, 0.5, 1 / 6, 1 / 24, 0, 0], atol=1e-14)
    s = np.linspace(0, 1, 4001)
    f = g.smooth_step(s)
    assert np.all(np.diff(f) <= 0) and np.abs(np.diff(f, 2)).max() < 1e-5  # C1, monotone
    assert np.allclose(f + f[::-1], 1.0)  # odd about s = 1/2


def test_combine_solids_with_their_own_velocities():
    chi_a = np.array([1.0, 0.5, 0.0, 0.0])
    chi_b = np.array([0.0, 0.5, 0.5, 0.0])
    chi, u_o = g.combine([chi_a, chi_b], [(0.0, 0.0), (1.0, 0.0)], 2)
    assert np.allclose(chi, [1, 1, 0.5, 0])
    assert np.allclose(u_o[0], [0, 0.5, 1, 0]) and np.allclose(u_o[1], 0)


def test_refused_geometries(tmp_path):
    closed = g.sphere_triangles(1.0, 1)
    with pytest.raises(g.GeometryError, match="not a closed surface"):
        g.check_closed(closed[:-1])
    with pytest.raises(g.GeometryError, match="no such file"):
        g.read_stl(tmp_path / "missing.stl")
    (tmp_path / "empty.stl").write_text("solid empty\nendsolid empty\n")
    with pytest.raises(g.GeometryError, match="empty|not a readable"):
        g.read_stl(tmp_path / "empty.stl")
    with pytest.raises(g.GeometryError, match="does not cut"):
        g.section_z(g.rectangle_triangles((0, 0), (1, 1), 0.5, 1.0))
    x = np.stack(np.meshgrid(np.arange(16) / 16, np.arange(16) / 16, indexing="ij")).reshape(2, -1)
    far = g.cylinder_triangles((0.5 + 1 / 32, 0.5 + 1 / 32), 0.01, 32)  # between nodes
    with pytest.raises(g.GeometryError, match="does not overlap"):
        g.solid_mask_2d(far, x, 1.0, 1 / 16, "heaviside")
    with pytest.raises(ValueError, match="mask = 'box'"):
        g.mask_from_distance(np.zeros(3), "box", 0.1)
    with pytest.raises(ValueError, match="band = 0"):
        g.mask_from_distance(np.zeros(3), "smooth", 0.1, band=0)

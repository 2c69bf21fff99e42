"""read_plane on a VTK file written here: duplicated polygons (a cut on mesh faces) merged."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.readers import read_plane


def _grid_polys(n: int, z: float):
    """n x n unit-square quads on [0, 1]^2 at height z: points and VTK face connectivity."""
    xs = np.linspace(0.0, 1.0, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), np.full(X.size, z)], axis=1)
    idx = np.arange(X.size).reshape(n + 1, n + 1)
    faces = [[4, idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]]
             for i in range(n) for j in range(n)]
    return pts, np.array(faces).ravel()


def test_duplicated_faces_are_merged_with_the_mean_of_their_cells(tmp_path):
    import pyvista as pv

    n, z = 4, 0.3
    pts, faces = _grid_polys(n, z)
    k = n * n
    # the first 6 polygons appear twice, as a cut on faces gives them (one per cell)
    dup = np.arange(6)
    conn = faces.reshape(k, 5)
    mesh = pv.PolyData(pts, np.concatenate([conn, conn[dup]]).ravel())
    u = np.arange(k + dup.size, dtype=float)
    U = np.stack([u, 2 * u, -u], axis=1)
    mesh.cell_data["p"] = u
    mesh.cell_data["U"] = U
    d = tmp_path / "postProcessing/planes/1"
    d.mkdir(parents=True)
    mesh.save(d / "z0.vtp")

    p = read_plane(tmp_path, "z0", "1")
    assert p.area.size == k
    assert p.area.sum() == pytest.approx(1.0, rel=1e-12)  # the unit square, once
    want = u[:k].copy()
    want[dup] = 0.5 * (u[dup] + u[k:])  # the two cells' mean on a shared face
    assert np.allclose(p.fields["p"], want)
    assert np.allclose(p.fields["U"], np.stack([want, 2 * want, -want], axis=1))
    assert np.allclose(p.xyz[:, 2], z)
    # without duplicates nothing changes
    mesh2 = pv.PolyData(pts, faces)
    mesh2.cell_data["p"] = u[:k]
    mesh2.save(d / "z1.vtp")
    q = read_plane(tmp_path, "z1", "1")
    assert np.array_equal(q.fields["p"], u[:k]) and q.area.size == k

"""The 3-D penalised case: Hagen-Poiseuille flow in a pipe cut from an STL cylinder."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hrsph_ref import geometry as g
from hrsph_ref.cases import CASES, pipe
from hrsph_ref.interpolation import node_positions
from hrsph_ref.params import SolverParams
from hrsph_ref.solver import run


def test_pipe_24_heaviside_against_hagen_poiseuille(tmp_path):
    """24^3, Re = 10, from the parabola to t = 1 (4.7 times the slowest relaxation time).
    In the fluid the profile is a parabola of the exact curvature -G / (4 nu) (the momentum
    balance; measured 1.003 of it), the wall acts beyond the surface (measured +0.38 cells,
    as the 2-D channel's Heaviside wall does: +0.21 to +1.06 cells from 32^2 to 128^2), and
    the penalty drag balances the body force on the fluid (0.998). L_inf 0.133 of U."""
    case = CASES["pipe"]
    p = case.params(n=24, mask="heaviside", start="parabola", t_end=1.0)
    s = run(case, p, SolverParams(), tmp_path, progress=False)
    assert s["status"] == "completed"
    assert s["curvature_ratio_end"] == pytest.approx(1.0, abs=0.01)
    assert 0.25 < s["wall_shift_cells_end"] < 0.5
    assert s["u_centre_end"] == pytest.approx((s["effective_radius_end"] / pipe.RADIUS) ** 2,
                                              rel=0.01)
    assert s["drag_over_body_force"] == pytest.approx(1.0, abs=0.005)
    assert s["linf_end"] < 0.15
    h = 1.0 / 24
    prof = np.genfromtxt(tmp_path / "profile.csv", delimiter=",", names=True)
    assert np.all(np.abs(prof["u"][prof["r"] > pipe.RADIUS + 2 * h]) < 0.01)  # held in the wall
    assert (tmp_path / "pipe.stl").exists() and (tmp_path / "profile.png").exists()


def test_pipe_mask_from_the_stl_is_the_circle():
    """The 3-D mask of the pipe on 32^3 nodes: the signed distance is R - r (the 64-sided
    polygon of equal area is within 3e-4 of the circle: measured 2.8e-4, at its vertices),
    positive in the fluid; the Heaviside mask's fluid fraction is the circle's area."""
    n = 32
    nodes = node_positions((n, n, n), 1.0 / n)
    chi, sd = g.solid_mask_3d(pipe.pipe_triangles(), nodes, 1.0 / n, "heaviside",
                              name="pipe", solid="outside")
    r = np.hypot(nodes[0] - 0.5, nodes[1] - 0.5)
    np.testing.assert_allclose(sd, pipe.RADIUS - r, atol=3e-4)
    assert np.all(chi[r < pipe.RADIUS - 2e-3] == 0.0) and np.all(chi[r > pipe.RADIUS + 2e-3] == 1)
    fluid_fraction = 1.0 - chi.mean()
    assert fluid_fraction == pytest.approx(math.pi * pipe.RADIUS**2, rel=0.03)


def test_solid_side_and_refusals():
    nodes = node_positions((8, 8, 8), 1.0 / 8)
    ball = g.sphere_triangles(0.3, 2) + 0.5
    chi_in, _ = g.solid_mask_3d(ball, nodes, 1 / 8, "heaviside")
    chi_out, _ = g.solid_mask_3d(ball, nodes, 1 / 8, "heaviside", solid="outside")
    np.testing.assert_array_equal(chi_in + chi_out, 1.0)  # no node on the surface here
    with pytest.raises(ValueError, match="solid = 'both' is not known; allowed: inside, outside"):
        g.solid_mask_3d(ball, nodes, 1 / 8, "heaviside", solid="both")
    with pytest.raises(g.GeometryError, match="covers no mesh node"):
        g.solid_mask_3d(g.sphere_triangles(0.3, 1) + 5.0, nodes, 1 / 8, "heaviside")
    with pytest.raises(ValueError, match="n = 15 is out of range: an even integer >= 16"):
        CASES["pipe"].params(n=15)

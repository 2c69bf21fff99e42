"""Time-step limits."""

import math

import numpy as np
import pytest

from hrsph_ref import operators as op
from hrsph_ref import timestep as ts


def test_stability_maxima():
    assert ts.max_acoustic_number(2) == pytest.approx(math.sqrt(1.5))
    assert ts.max_acoustic_number(3) == pytest.approx(1.0)
    assert ts.max_viscous_number(2) == pytest.approx(2.5127453266 / 10)
    assert ts.max_viscous_number(3) == pytest.approx(2.5127453266 / 14)


def test_lagrangian_limit_of_a_shear_flow():
    # u = (sin(2 pi y), 0): |du/dy| peaks at 2 pi (times the central-difference factor).
    n = 64
    h = 1.0 / n
    y = np.arange(n)[None, :] * h * np.ones((n, 1))
    u = np.stack([np.sin(2 * math.pi * y), np.zeros((n, n))])
    g = ts.velocity_gradient_norm(op.velocity_gradient(u, h))
    assert g == pytest.approx(math.sin(2 * math.pi * h) / h, rel=1e-12)
    assert ts.lagrangian_limit(g, 0.5) == pytest.approx(0.5 / g)
    assert ts.lagrangian_limit(0.0, 0.5) == math.inf


def test_binding_limit_is_the_smallest():
    lims = ts.limits(grad_norm=2.0, h=0.01, c=10.0, nu=1.0, cfl=0.5, acoustic=0.8, viscous=0.2)
    assert lims == pytest.approx({"lagrangian": 0.25, "acoustic": 8e-4, "viscous": 2e-5})
    assert ts.binding(lims) == (pytest.approx(2e-5), "viscous")
    assert ts.binding(ts.limits(2.0, 0.01, 10.0, 1e-4, 0.5, 0.8, 0.2))[1] == "acoustic"

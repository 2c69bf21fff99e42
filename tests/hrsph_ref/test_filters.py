"""The conservative high-order filter: its transfer function and conservation."""

import math

import numpy as np
import pytest

from hrsph_ref.filters import high_order_filter
from hrsph_ref.interpolation import node_positions, remesh


@pytest.mark.parametrize("order", [4, 6, 8])
def test_transfer_function(order):
    n, sigma = 32, 0.4
    i = np.arange(n)
    for k in (1, 5, 12, 16):
        f = np.cos(2 * math.pi * k * i / n)
        factor = 1 - sigma * math.sin(math.pi * k / n) ** order  # (2 sin(kh/2))^q / 2^q
        np.testing.assert_allclose(high_order_filter(f, sigma, order), factor * f, atol=1e-13)
    # The odd-even mode loses exactly sigma.
    np.testing.assert_allclose(high_order_filter((-1.0) ** i, sigma, order),
                               (1 - sigma) * (-1.0) ** i, atol=1e-13)


def test_remesh_filter_conserves_mass_and_momentum_and_damps_odd_even_noise():
    rng = np.random.default_rng(5)
    n, h = 16, 1 / 16
    x = node_positions((n, n), h) + 0.2 * h * rng.uniform(-1, 1, (2, n * n))
    ij = np.indices((n, n)).reshape(2, -1).sum(axis=0)
    m = (1 + 0.01 * (-1.0) ** ij) * h * h
    u = rng.normal(size=(2, n * n))
    _, m0, u0 = remesh(x, m, u, (n, n), h)
    _, m1, u1 = remesh(x, m, u, (n, n), h, filter_strength=1.0)
    assert m1.sum() == pytest.approx(m0.sum(), rel=1e-14)
    np.testing.assert_allclose(u1 @ m1, u0 @ m0, rtol=0, atol=1e-14)
    checker = (-1.0) ** ij
    assert abs(checker @ m1) < 0.01 * abs(checker @ m0)  # the odd-even mass mode is gone


@pytest.mark.parametrize("shape", [(3, 9, 12), (4, 7, 10, 9), (2, 4, 6), (1, 6, 3, 2)])
@pytest.mark.parametrize("order", [4, 6, 8])
def test_fused_numba_filter_agrees_with_numpy_rolls(shape, order):
    """The fused pass (stacks of meshes along their mesh axes) against the rolls, on odd and
    even, unequal sizes (the wrap at both ends of every axis); and a 3-D mode's factor."""
    f = np.random.default_rng(3).normal(size=shape)
    axes = tuple(range(1, f.ndim))
    np.testing.assert_allclose(high_order_filter(f, 0.3, order, axes),
                               high_order_filter(f, 0.3, order, axes, backend="numpy"),
                               rtol=0, atol=1e-14)
    n = 16
    i = np.indices((n, n, n))
    mode = np.cos(2 * math.pi * (3 * i[0] + 5 * i[1] + 8 * i[2]) / n)[None]
    factor = 1 - 0.3 * sum(math.sin(math.pi * k / n) ** order for k in (3, 5, 8))
    np.testing.assert_allclose(high_order_filter(mode, 0.3, order, (1, 2, 3)), factor * mode,
                               atol=1e-13)


def test_bad_filter_order_is_refused():
    with pytest.raises(ValueError, match="filter_order = 10 is not allowed; allowed: 4, 6, 8"):
        high_order_filter(np.zeros(8), 0.5, 10)


def test_remesh_strength_scales_with_the_interval_in_time_scaling():
    from hrsph_ref.filters import REFERENCE_NUMBER, remesh_strength

    h, c = 0.01, 10.0
    t_ref = REFERENCE_NUMBER * h / c
    assert remesh_strength(0.6, t_ref, h, c, "time") == pytest.approx(0.6)
    assert remesh_strength(0.6, 0.25 * t_ref, h, c, "time") == pytest.approx(0.15)
    assert remesh_strength(0.6, 3 * t_ref, h, c, "time") == 1.0  # never past the odd-even zero
    assert remesh_strength(0.6, 0.25 * t_ref, h, c, "step") == 0.6
    assert remesh_strength(0.6, 0.25 * t_ref, h, c, "step", step_scale=0.5) == 0.3


def test_filter_damping_per_unit_time_does_not_grow_with_the_steps(tmp_path):
    """2-D Taylor-Green 16^2 to t = 0.5 at a fifth of the default step. Per remesh the filter
    multiplies the flow's mode by 1 - sin^6(pi/16) (strength 1, split over the two axes, the
    mode's kh = 2 pi / 16 on both): with the step scaling 500 remeshes take 2.8 % off the
    amplitude, the measured error; with the time scaling the error stays that of the default
    step's order (100 full-strength remeshes: 0.56 %)."""
    from hrsph_ref import solver
    from hrsph_ref.cases import get_case
    from hrsph_ref.params import SolverParams

    case = get_case("taylor-green-2d")
    cp = case.params(n=16, t_end=0.5)
    out = {}
    for scaling in ("time", "step"):
        s = solver.run(case, cp, SolverParams(dt=1e-3, filter_scaling=scaling),
                       tmp_path / scaling, progress=False)
        out[scaling] = s["l2_end"]
    predicted = 1 - (1 - math.sin(math.pi / 16) ** 6) ** 500
    assert out["step"] == pytest.approx(predicted, rel=0.25)  # measured 0.0230
    assert out["time"] < 0.2 * predicted  # measured 0.0014

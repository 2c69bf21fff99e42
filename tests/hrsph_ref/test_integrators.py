"""Runge-Kutta: observed order 3 on linear and nonlinear problems, stability limits."""

import numpy as np
import pytest

from hrsph_ref.integrators import (
    RK3_IMAGINARY_LIMIT,
    RK3_REAL_LIMIT,
    get_integrator,
)


def integrate(name: str, rhs, y0, t_end: float, steps: int):
    step = get_integrator(name)
    y, dt = [np.array(y0, dtype=float)], t_end / steps
    for i in range(steps):
        y = step(y, i * dt, dt, rhs)
    return y[0]


@pytest.mark.parametrize("name", ["rk3", "rk3-ssp"])
def test_third_order_on_a_nonlinear_non_autonomous_system(name):
    # y' = -y^2 (exact 1 / (1 + t)) and y' = t y (exact exp(t^2 / 2)): nonlinear and
    # time-dependent, where a low-storage scheme can drop to second order.
    def rhs(t, y):
        return [np.array([-y[0][0] ** 2, t * y[0][1]])]

    exact = np.array([1 / (1 + 2.0), np.exp(2.0)])
    errs = [np.abs(integrate(name, rhs, [1.0, 1.0], 2.0, s) - exact).max() for s in (40, 80)]
    assert np.log2(errs[0] / errs[1]) == pytest.approx(3.0, abs=0.15)


def test_stability_polynomial_limits():
    def r(z):
        return 1 + z + z**2 / 2 + z**3 / 6

    assert abs(r(1j * RK3_IMAGINARY_LIMIT)) == pytest.approx(1.0, abs=1e-12)
    assert abs(r(-RK3_REAL_LIMIT)) == pytest.approx(1.0, abs=1e-12)
    # Both schemes have this polynomial: one step of y' = lambda y multiplies y by r(lambda dt).
    lam = -0.7 + 1.3j

    def rhs(t, y):
        return [lam * y[0]]

    for name in ("rk3", "rk3-ssp"):
        y = get_integrator(name)([np.array([1.0 + 0j])], 0.0, 1.0, rhs)
        assert y[0][0] == pytest.approx(r(lam), abs=1e-14)


def test_input_state_is_not_modified():
    y0 = [np.array([1.0, 2.0])]
    get_integrator("rk3")(y0, 0.0, 0.1, lambda t, y: [-y[0]])
    np.testing.assert_array_equal(y0[0], [1.0, 2.0])


def test_unknown_integrator_is_refused():
    with pytest.raises(ValueError, match="integrator = 'euler'.*allowed: rk3, rk3-ssp"):
        get_integrator("euler")

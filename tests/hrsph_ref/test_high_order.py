"""Central differences of order 4 and 6: their order on manufactured periodic fields,
conservation, modified wavenumbers, the compiled kernels and the --fd-order option."""

import math

import numpy as np
import pytest

from hrsph_ref import operators as op
from hrsph_ref import output, timestep
from hrsph_ref.diagnostics import observed_order
from hrsph_ref.equations import acceleration, pressure, viscous_force
from hrsph_ref.params import SolverParams

TWO_PI = 2 * math.pi
GRIDS = (16, 32, 64)


def mesh(n: int, dim: int) -> np.ndarray:
    return np.stack(np.meshgrid(*[np.arange(n) / n] * dim, indexing="ij"))


def spectral_derivative(f: np.ndarray, axis: int) -> np.ndarray:
    n = f.shape[axis]
    k = TWO_PI * np.fft.fftfreq(n, 1.0 / n)
    shape = [1] * f.ndim
    shape[axis] = n
    return np.real(np.fft.ifft(1j * k.reshape(shape) * np.fft.fft(f, axis=axis), axis=axis))


def field(x: np.ndarray, d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """f = exp(s g) with g a sum of modes along every axis (f is not a trigonometric
    polynomial: every wavenumber is present), its exact gradient and Laplacian."""
    a, s = TWO_PI, 0.3
    sx, cx, s2y, c2y = np.sin(a * x[0]), np.cos(a * x[0]), np.sin(2 * a * x[1]), np.cos(
        2 * a * x[1])
    if d == 2:
        ph = a * (x[0] + x[1]) + 0.3
        g = sx * c2y + 0.5 * np.cos(ph)
        dg = [a * cx * c2y - 0.5 * a * np.sin(ph), -2 * a * sx * s2y - 0.5 * a * np.sin(ph)]
        lap_g = -5 * a * a * sx * c2y - a * a * np.cos(ph)
    else:
        ph = a * x[2] + 0.3
        g = sx * c2y + 0.5 * np.cos(ph)
        dg = [a * cx * c2y, -2 * a * sx * s2y, -0.5 * a * np.sin(ph)]
        lap_g = -5 * a * a * sx * c2y - 0.5 * a * a * np.cos(ph)
    f = np.exp(s * g)
    grad = np.stack([s * f * gi for gi in dg])
    lap = s * f * (lap_g + s * sum(gi * gi for gi in dg))
    return f, grad, lap


@pytest.mark.parametrize("order", [4, 6])
@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_divergence_laplacian_converge_at_their_order(order, dim):
    grids = (32, 64, 128) if dim == 2 else (24, 48, 96)
    eg, ed, el = [], [], []
    for n in grids:
        h = 1.0 / n
        f, grad, lap = field(mesh(n, dim), dim)
        v = np.stack([f * (a + 1) for a in range(dim)])  # a flux with divergence
        div = sum((a + 1) * grad[a] for a in range(dim))
        eg.append(np.abs(op.gradient(f, h, order) - grad).max())
        ed.append(np.abs(op.divergence(v, h, order) - div).max())
        el.append(np.abs(op.laplacian(f, h, order) - lap).max())
    hs = [1.0 / n for n in grids]
    for e in (eg, ed, el):
        o = observed_order(hs, e)
        # the coarse pair is not yet asymptotic at order 6 (5.6-5.7); the fine pair is
        assert abs(o[-1] - order) < 0.15 and abs(o[0] - order) < 0.5, o


@pytest.mark.parametrize("order", [2, 4, 6])
def test_viscous_force_converges_at_its_order_to_div_tau(order):
    mu = 0.37
    errs = []
    for n in GRIDS:
        x, y = mesh(n, 2)
        u = np.stack([np.sin(TWO_PI * x) + 0.3 * np.sin(TWO_PI * y),
                      np.cos(TWO_PI * x) + 0.2 * np.sin(TWO_PI * (x + y))])
        g = np.stack([np.stack([spectral_derivative(u[i], j) for j in range(2)])
                      for i in range(2)])
        div = g[0, 0] + g[1, 1]
        tau = mu * (g + np.swapaxes(g, 0, 1) - (2 / 3) * div * np.eye(2)[:, :, None, None])
        exact = np.stack([sum(spectral_derivative(tau[i, j], j) for j in range(2))
                          for i in range(2)])
        errs.append(np.abs(viscous_force(u, mu, 1.0 / n, order) - exact).max())
    np.testing.assert_allclose(observed_order([1.0 / n for n in GRIDS], errs), order, atol=0.1)


@pytest.mark.parametrize("order", [2, 4, 6])
@pytest.mark.parametrize("dim", [2, 3])
def test_discrete_divergence_of_a_periodic_flux_sums_to_zero(order, dim):
    rng = np.random.default_rng(7)
    n = 10
    v = rng.normal(size=(dim, *(n,) * dim))
    h = 0.1
    div = op.divergence(v, h, order)
    assert abs(div.sum()) < 1e-12 * np.abs(div).sum()
    # and the whole momentum of the mesh force: -grad p + div tau sums to zero too
    p = pressure(1.0 + 0.01 * rng.normal(size=(n,) * dim), 3.0)
    for backend in ("numpy", "numba"):
        a, _ = acceleration(np.ones_like(p), v, p, h, 0.2, backend=backend, fd_order=order)
        np.testing.assert_allclose(a.reshape(dim, -1).sum(axis=1), 0.0,
                                   atol=1e-12 * np.abs(a).sum())
    const = np.full((n,) * dim, 2.7)
    assert np.array_equal(op.gradient(const, h, order), np.zeros((dim, *const.shape)))
    np.testing.assert_allclose(op.laplacian(const, h, order), 0.0, atol=1e-12)


@pytest.mark.parametrize("order", [2, 4, 6])
def test_modified_wavenumbers_are_the_stencils_action_on_a_fourier_mode(order):
    n, h = 24, 1.0 / 24
    x = np.arange(n) * h
    for k in (1, 5, 9, 12):
        kh = TWO_PI * k * h
        f = np.cos(TWO_PI * k * x)
        np.testing.assert_allclose(op.ddx(f, 0, h, order),
                                   -op.modified_wavenumber(kh, order) / h
                                   * np.sin(TWO_PI * k * x), atol=1e-11)
        np.testing.assert_allclose(op.d2dx2(f, 0, h, order),
                                   -op.modified_wavenumber_2(kh, order) / h**2 * f, atol=1e-9)
    # Taylor: k* h = kh - O(kh^(order+1)): the relative error falls by 2^order when kh halves
    e = [abs(op.modified_wavenumber(kh, order) / kh - 1.0) for kh in (0.2, 0.1)]
    assert e[0] / e[1] == pytest.approx(2.0**order, rel=0.02)


def test_largest_modified_wavenumbers_and_time_step_scales():
    # Order 2: sin(kh), at most 1 (the limits of before); orders 4 and 6 reach further.
    assert op.max_modified_wavenumber(2) == pytest.approx(1.0, abs=1e-8)
    assert op.max_modified_wavenumber(4) == pytest.approx(1.3722, abs=1e-4)
    assert op.max_modified_wavenumber(6) == pytest.approx(1.5860, abs=1e-4)
    assert timestep.order_scales(2, 2) == (1.0, 1.0)
    assert timestep.order_scales(3, 2) == (1.0, 1.0)
    # The viscous bound of order 2 is the one the second-order limit was derived from.
    assert timestep._viscous_bound(2, 2) == pytest.approx(29 / 3)
    assert timestep._viscous_bound(3, 2) == pytest.approx(14.0)
    # A 1-D check of the viscous scale's meaning: the narrow stencil's largest eigenvalue
    # (at kh = pi) grows by sum|D2| / 4, which is what the bound divides by.
    for order in (4, 6):
        assert op.modified_wavenumber_2(math.pi, order) == pytest.approx(
            abs(op.D2[order][0]) + 2 * sum(abs(c) for c in op.D2[order][1:]))


@pytest.mark.parametrize("order", [4, 6])
@pytest.mark.parametrize("dim", [2, 3])
def test_compiled_high_order_acceleration_agrees_with_numpy(order, dim):
    rng = np.random.default_rng(3)
    n = 16 if dim == 2 else 8
    shape = (n,) * dim
    u = rng.normal(size=(dim, *shape))
    rho = 1 + 0.01 * rng.normal(size=shape)
    p = pressure(rho, 10.0)
    a_ref, _ = acceleration(rho, u, p, 1 / n, 0.03, backend="numpy", fd_order=order)
    a_fast, _ = acceleration(rho, u, p, 1 / n, 0.03, backend="numba", fd_order=order)
    np.testing.assert_allclose(a_fast, a_ref, rtol=0, atol=1e-12 * np.abs(a_ref).max())
    a2, _ = acceleration(rho, u, p, 1 / n, 0.03, backend="numpy", fd_order=2)
    assert np.abs(a_ref - a2).max() > 0.01 * np.abs(a2).max()  # a different operator


def test_fd_order_is_validated_and_stored_runs_read_as_order_2():
    with pytest.raises(ValueError, match="fd_order = 3 is not allowed; allowed: 2, 4, 6"):
        SolverParams(fd_order=3)
    with pytest.raises(ValueError, match="filter_scaling = 'dt' is not known"):
        SolverParams(filter_scaling="dt")
    stored = {"case": {"n": 16}, "solver": {"filter": 1.0}}  # a run from before both options
    assert output.stored_value(stored, "solver", "fd_order") == 2
    assert output.stored_value(stored, "solver", "filter_scaling") == "step"
    assert output.first_difference(stored, {"case": {"n": 16}, "solver": {
        "filter": 1.0, "fd_order": 2, "filter_scaling": "step"}}) is None
    assert "fd_order = 6" in output.first_difference(stored, {"case": {"n": 16}, "solver": {
        "filter": 1.0, "fd_order": 6, "filter_scaling": "step"}})

"""Central differences and the mesh right-hand side converge at second order."""

import math

import numpy as np
import pytest

from hrsph_ref import operators as op
from hrsph_ref.diagnostics import observed_order
from hrsph_ref.equations import (
    acceleration,
    check_model,
    pressure,
    sgs_force,
    smagorinsky_viscosity,
    strain_rate,
    viscous_force,
)

TWO_PI = 2 * math.pi


def mesh(n: int, dim: int = 2) -> np.ndarray:
    return np.stack(np.meshgrid(*[np.arange(n) / n] * dim, indexing="ij"))


def spectral_derivative(f: np.ndarray, axis: int) -> np.ndarray:
    """Exact derivative of a trigonometric polynomial on the periodic unit box."""
    n = f.shape[axis]
    k = TWO_PI * np.fft.fftfreq(n, 1.0 / n)
    shape = [1] * f.ndim
    shape[axis] = n
    return np.real(np.fft.ifft(1j * k.reshape(shape) * np.fft.fft(f, axis=axis), axis=axis))


def orders(errors: list[float]) -> np.ndarray:
    return observed_order([1 / 16, 1 / 32, 1 / 64], errors)


def test_first_and_second_derivatives_converge_at_second_order():
    e1, e2, e3 = [], [], []
    for n in (16, 32, 64):
        x, y = mesh(n)
        h = 1.0 / n
        f = np.sin(TWO_PI * x) * np.cos(2 * TWO_PI * y)
        e1.append(np.abs(op.ddx(f, 1, h) + 2 * TWO_PI * np.sin(TWO_PI * x)
                         * np.sin(2 * TWO_PI * y)).max())
        e2.append(np.abs(op.d2dx2(f, 0, h) + TWO_PI**2 * f).max())
        e3.append(np.abs(op.laplacian(f, h) + 5 * TWO_PI**2 * f).max())
    for e in (e1, e2, e3):
        np.testing.assert_allclose(orders(e), 2.0, atol=0.05)


def test_vorticity_and_divergence_converge_at_second_order():
    ew, ed = [], []
    for n in (16, 32, 64):
        x, y, z = mesh(n, 3)
        h = 1.0 / n
        u = np.stack([np.sin(TWO_PI * y), np.sin(TWO_PI * z), np.sin(TWO_PI * x)])
        c = TWO_PI * np.stack([np.cos(TWO_PI * z), np.cos(TWO_PI * x), np.cos(TWO_PI * y)])
        ew.append(np.abs(op.vorticity(u, h) + c).max())  # curl = -(cos z, cos x, cos y) 2 pi
        v = np.stack([np.sin(TWO_PI * x), np.cos(TWO_PI * y), np.sin(TWO_PI * z)])
        exact = TWO_PI * (np.cos(TWO_PI * x) - np.sin(TWO_PI * y) + np.cos(TWO_PI * z))
        ed.append(np.abs(op.divergence(v, h) - exact).max())
    np.testing.assert_allclose(orders(ew), 2.0, atol=0.05)
    np.testing.assert_allclose(orders(ed), 2.0, atol=0.05)


def compressible_field(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A velocity field with divergence and two-dimensional variation, |S| > 0 everywhere."""
    return np.stack([np.sin(TWO_PI * x) + 0.3 * np.sin(TWO_PI * y), np.cos(TWO_PI * x)
                     + 0.2 * np.sin(TWO_PI * (x + y))])


def test_viscous_force_converges_at_second_order_to_div_tau():
    mu = 0.37
    errs = []
    for n in (16, 32, 64):
        x, y = mesh(n)
        u = compressible_field(x, y)
        # tau from spectral derivatives, its divergence spectrally: the exact div tau.
        g = np.stack([np.stack([spectral_derivative(u[i], j) for j in range(2)])
                      for i in range(2)])
        div = g[0, 0] + g[1, 1]
        tau = mu * (g + np.swapaxes(g, 0, 1) - (2 / 3) * div * np.eye(2)[:, :, None, None])
        exact = np.stack([sum(spectral_derivative(tau[i, j], j) for j in range(2))
                          for i in range(2)])
        errs.append(np.abs(viscous_force(u, mu, 1.0 / n) - exact).max())
    np.testing.assert_allclose(orders(errs), 2.0, atol=0.05)


def test_viscous_force_of_taylor_green_is_its_discrete_eigenvalue():
    # The TG field is a Fourier mode: the compact second derivative multiplies it by
    # -sigma = -4 sin^2(pi h) / h^2, the product of two central differences by
    # -s^2 = -sin^2(2 pi h) / h^2. div tau_x = mu (-(4/3) sigma - sigma + s^2 / 3) u_x.
    n, mu = 32, 0.01
    h = 1.0 / n
    x, y = mesh(n)
    u = np.stack([-np.cos(TWO_PI * x) * np.sin(TWO_PI * y),
                  np.sin(TWO_PI * x) * np.cos(TWO_PI * y)])
    sigma = 4 * math.sin(math.pi * h) ** 2 / h**2
    s2 = math.sin(2 * math.pi * h) ** 2 / h**2
    np.testing.assert_allclose(viscous_force(u, mu, h), mu * (-7 / 3 * sigma + s2 / 3) * u,
                               atol=1e-13)


def test_sgs_force_converges_at_second_order():
    cs, fine = 0.17, 512
    xf, yf = mesh(fine)
    uf = compressible_field(xf, yf)
    rhof = 1.0 + 0.1 * np.sin(TWO_PI * yf)
    errs = []
    for n in (32, 64, 128):
        h = 1.0 / n
        x, y = mesh(n)
        # Reference: the same stress (with Delta = this h) from exact derivatives on a fine
        # mesh, differentiated spectrally there, sampled at the coarse nodes.
        g = np.stack([np.stack([spectral_derivative(uf[i], j) for j in range(2)])
                      for i in range(2)])
        s = strain_rate(g)
        nu_t = smagorinsky_viscosity(s, cs, h)
        tr = (s[0, 0] + s[1, 1]) / 3
        tau = 2 * rhof * nu_t * (s - tr * np.eye(2)[:, :, None, None])
        exact = np.stack([sum(spectral_derivative(tau[i, j], j) for j in range(2))
                          for i in range(2)])[:, :: fine // n, :: fine // n]
        f, _ = sgs_force(1.0 + 0.1 * np.sin(TWO_PI * y), compressible_field(x, y), h, cs)
        errs.append(np.abs(f - exact).max() / np.abs(exact).max())
    o = observed_order([1 / 32, 1 / 64, 1 / 128], errs)
    np.testing.assert_allclose(o, 2.0, atol=0.1)


def test_equation_of_state_and_acceleration_of_a_pressure_wave():
    c = 10.0
    rho = np.array([0.9, 1.0, 1.1])
    np.testing.assert_allclose(pressure(rho, c), rho * c**2)  # p0 = rho0 c^2: p = rho c^2
    # Fluid at rest with a density wave: a = -c^2 grad(rho) / rho (central differences).
    n = 64
    x, y = mesh(n)
    rho = 1 + 1e-3 * np.sin(TWO_PI * x)
    a, nu_t = acceleration(rho, np.zeros((2, n, n)), pressure(rho, c), 1 / n, 0.01, "smagorinsky")
    exact = -(c**2) * 1e-3 * TWO_PI * np.cos(TWO_PI * x) / rho
    np.testing.assert_allclose(a[0], exact, rtol=0, atol=2e-3 * np.abs(exact).max())
    np.testing.assert_array_equal(a[1], 0.0)
    assert nu_t == 0.0  # no strain, no eddy viscosity


def test_unknown_model_is_refused():
    with pytest.raises(ValueError, match="model = 'wale'.*allowed: dns, smagorinsky"):
        check_model("wale")


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("model", ["dns", "smagorinsky"])
def test_compiled_acceleration_agrees_with_numpy_reference(dim, model):
    rng = np.random.default_rng(3)
    n = 16 if dim == 2 else 8
    shape = (n,) * dim
    u = rng.normal(size=(dim, *shape))
    rho = 1 + 0.01 * rng.normal(size=shape)
    p = pressure(rho, 10.0)
    a_ref, nu_ref = acceleration(rho, u, p, 1 / n, 0.03, model, backend="numpy")
    a_fast, nu_fast = acceleration(rho, u, p, 1 / n, 0.03, model, backend="numba")
    np.testing.assert_allclose(a_fast, a_ref, rtol=0, atol=1e-11 * np.abs(a_ref).max())
    assert nu_fast == nu_ref

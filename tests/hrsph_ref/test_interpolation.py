"""Particle-mesh interpolation: reproduction, conservation, remeshing, numba against NumPy."""

import numba
import numpy as np
import pytest

from hrsph_ref.interpolation import (
    m2p,
    m2p_numba,
    m2p_numpy,
    node_positions,
    p2m,
    p2m_numba,
    p2m_numpy,
    remesh,
)

rng = np.random.default_rng(42)


def scattered(dim: int, n: int, h: float, spread: float) -> np.ndarray:
    return node_positions((n,) * dim, h) + spread * h * rng.uniform(-1, 1, (dim, n**dim))


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", ["m4", "lambda2", "m6"])
@pytest.mark.parametrize("degree", [0, 1, 2])
def test_m2p_reproduces_polynomials(dim, kernel, degree):
    # A polynomial on a large mesh, sampled by particles well inside it (no periodic wrap).
    n, h = 24, 0.1
    shape = (n,) * dim
    nodes = node_positions(shape, h).reshape((dim, *shape))
    coef = rng.normal(size=dim)

    def poly(x):
        return 0.7 + sum(c * x[a] ** degree for a, c in enumerate(coef)) + (
            x[0] * x[1] if degree == 2 else 0.0)

    f = poly(nodes)[None]
    x = rng.uniform(0.4 * n * h, 0.6 * n * h, (dim, 200))
    np.testing.assert_allclose(m2p(x, f, h, kernel)[0], poly(x), rtol=0, atol=1e-11)


@pytest.mark.parametrize("dim", [2, 3])
def test_p2m_conserves_mass_and_momentum_to_round_off(dim):
    n = 12
    h = 1.0 / n
    x = rng.uniform(-0.3, 1.3, (dim, 3000))  # also outside the box: periodic wrap
    m = rng.uniform(0.5, 1.5, 3000)
    u = rng.normal(size=(dim, 3000))
    q = np.concatenate([m[None], m * u])
    mesh = p2m(x, q, (n,) * dim, h)
    # The first moment: sum over nodes of m(x_m) x_m equals sum_p m_p x_p (unwrapped box).
    x_in = rng.uniform(0.3, 0.7, (dim, 500))
    mesh_in = p2m(x_in, m[None, :500], (n,) * dim, h)[0]
    nodes = node_positions((n,) * dim, h)
    tot = np.abs(q).sum(axis=1)
    np.testing.assert_allclose(mesh.reshape(dim + 1, -1).sum(axis=1), q.sum(axis=1),
                               rtol=0, atol=1e-13 * tot.max())
    np.testing.assert_allclose(nodes @ mesh_in.ravel(), x_in @ m[:500], rtol=1e-13)


@pytest.mark.parametrize("dim", [2, 3])
def test_remeshing_particles_on_the_nodes_at_rest_changes_nothing(dim):
    n = 10
    h = 0.1
    x = node_positions((n,) * dim, h)
    m = rng.uniform(0.9, 1.1, n**dim) * h**dim
    u = np.zeros((dim, n**dim))
    for backend, kernel in (("numba", "m4"), ("numpy", "m4"), ("numba", "m6")):
        x2, m2, u2 = remesh(x, m, u, (n,) * dim, h, backend, kernel=kernel)
        np.testing.assert_array_equal(x2, x)
        # x / h is an integer only to round-off, so the weights are 1 and 0 to a few ulps.
        np.testing.assert_allclose(m2, m, rtol=1e-14, atol=0)
        np.testing.assert_array_equal(u2, 0.0)


@pytest.mark.parametrize("kernel", ["m4", "m6"])
def test_remeshing_conserves_mass_and_momentum(kernel):
    n, h = 32, 1 / 32
    x = scattered(2, n, h, 0.4)
    m = rng.uniform(0.9, 1.1, n * n) * h * h
    u = rng.normal(size=(2, n * n))
    x2, m2, u2 = remesh(x, m, u, (n, n), h, kernel=kernel)
    assert m2.sum() == pytest.approx(m.sum(), rel=1e-14)
    np.testing.assert_allclose(u2 @ m2, u @ m, rtol=0, atol=1e-13 * np.abs(u).sum() * h * h)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", ["m4", "lambda2", "m6"])
@pytest.mark.parametrize("nq", [1, 4, 5])
def test_numba_hot_path_agrees_with_numpy_reference(dim, kernel, nq):
    """nq = 4 fields (mass and impulse) is the 3-D scatter's compiled-in hot path; other
    counts take its generic branch."""
    n = 16 if dim == 2 else 8
    h = 1.0 / n
    x = scattered(dim, n, h, 1.5)
    x[:, :5] += 7.0  # far outside the box: the wrap must still be right
    x[:, 5:9] -= 5.0
    q = rng.normal(size=(nq, n**dim))
    a = p2m_numba(x, q, (n,) * dim, h, kernel)
    b = p2m_numpy(x, q, (n,) * dim, h, kernel)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-13)
    f = rng.normal(size=(nq, *(n,) * dim))
    np.testing.assert_allclose(m2p_numba(x, f, h, kernel), m2p_numpy(x, f, h, kernel),
                               rtol=0, atol=1e-13)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", ["m4", "lambda2", "m6"])
@pytest.mark.parametrize("nt", [2, 3])
def test_parallel_kernels_split_the_particles_and_agree_with_numpy(dim, kernel, nt):
    """The parallel entry points called with nt particle ranges directly (so the split is
    tested whatever the machine's thread count), against the NumPy reference; the ranges'
    ends (N = 7^2 or 7^3, odd: unequal ranges) are where a lost or doubled particle would
    show."""
    from hrsph_ref.interpolation import _FNS, PAD, _fold_3d

    n = 7
    h = 1.0 / n
    x = scattered(dim, n, h, 1.5)
    q = rng.normal(size=(dim + 1, n**dim))
    # 3-D meshes are padded node-major (fields last), 2-D field-major
    mesh = (*(n + PAD,) * dim, dim + 1) if dim == 3 else (dim + 1, *(n,) * dim)
    priv = np.zeros((nt, *mesh))
    _FNS[("p2m", dim, kernel)][1](x, q, priv, 1.0 / h)
    assert np.abs(priv).sum(axis=tuple(range(1, priv.ndim))).min() > 0  # every thread worked
    if dim == 3:
        got = np.zeros((dim + 1, *(n,) * dim))
        _fold_3d(priv, got)
    else:
        got = priv.sum(axis=0)
    np.testing.assert_allclose(got, p2m_numpy(x, q, (n,) * dim, h, kernel), rtol=0, atol=1e-13)
    f = rng.normal(size=(dim, *(n,) * dim))
    out = np.full((dim, n**dim), np.nan)
    _FNS[("m2p", dim, kernel)][1](x, f, out, 1.0 / h, nt)
    np.testing.assert_allclose(out, m2p_numpy(x, f, h, kernel), rtol=0, atol=1e-13)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                    reason="one core: the parallel path is the serial one")
def test_dispatch_uses_the_threads_above_the_threshold():
    """Above PARALLEL_MIN_PARTICLES the public p2m/m2p take the parallel path with every
    thread numba has; the result equals the serial one to round-off."""
    from hrsph_ref import interpolation as it

    n = 48
    h = 1.0 / n
    x = scattered(2, n, h, 1.2)
    x = np.concatenate([x, x + 0.3 * h], axis=1)  # 4608 particles
    q = rng.normal(size=(3, x.shape[1]))
    f = rng.normal(size=(2, n, n))
    old = it.PARALLEL_MIN_PARTICLES
    try:
        it.PARALLEL_MIN_PARTICLES = 1000
        assert it.kernel_threads(x.shape[1]) == numba.get_num_threads()
        a, b = p2m_numba(x, q, (n, n), h), m2p_numba(x, f, h)
        it.PARALLEL_MIN_PARTICLES = 10**9
        assert it.kernel_threads(x.shape[1]) == 1
        np.testing.assert_allclose(a, p2m_numba(x, q, (n, n), h), rtol=0, atol=1e-13)
        np.testing.assert_allclose(b, m2p_numba(x, f, h), rtol=0, atol=1e-13)
    finally:
        it.PARALLEL_MIN_PARTICLES = old


def test_m2p_is_the_transpose_of_p2m():
    # <P2M q, f>_mesh = <q, M2P f>_particles: the two use the same weights.
    n, h = 16, 1 / 16
    x = scattered(2, n, h, 0.5)
    q = rng.normal(size=(1, n * n))
    f = rng.normal(size=(1, n, n))
    lhs = np.sum(p2m(x, q, (n, n), h) * f)
    rhs = np.sum(q * m2p(x, f, h))
    assert lhs == pytest.approx(rhs, rel=1e-12)


def test_unknown_backend_is_refused():
    with pytest.raises(ValueError, match="backend = 'cuda'.*allowed: numba, numpy"):
        p2m(np.zeros((2, 1)), np.ones((1, 1)), (8, 8), 0.1, backend="cuda")


def test_m6_remeshing_transports_a_wave_with_less_error_than_m4():
    """Ten remeshings of a mass wave (8 nodes per wavelength) displaced by 0.3 h each time,
    against the exactly shifted wave: M'4 is off by 9.0 % of the amplitude, M'6 by 1.4 %
    (its transport is of higher order)."""
    n, h, k, d = 32, 1 / 32, 4, 0.3
    x0 = node_positions((n, n), h)
    err = {}
    for kernel in ("m4", "m6"):
        m, u = 1.0 + 0.1 * np.sin(2 * np.pi * k * x0[0]), np.zeros((2, n * n))
        for _ in range(10):
            _, m, u = remesh(x0 + np.array([[d * h], [0.0]]), m, u, (n, n), h, kernel=kernel)
        exact = 1.0 + 0.1 * np.sin(2 * np.pi * k * (x0[0] - 10 * d * h))
        err[kernel] = np.abs(m - exact).max() / 0.1
    assert err["m4"] == pytest.approx(0.0898, abs=0.001)
    assert err["m6"] == pytest.approx(0.0138, abs=0.001)

"""Kernels: closed forms, moment conditions, wall weights."""

import numpy as np
import pytest

from hrsph_ref.kernels import get_kernel, lambda2, m4, m6, stencil, wall_weights


@pytest.mark.parametrize("kernel,fn", [("m4", m4), ("lambda2", lambda2), ("m6", m6)])
def test_stencil_weights_are_the_kernel_at_the_node_distances(kernel, fn):
    xi = np.random.default_rng(0).uniform(-5, 5, 1000)
    base, w = stencil(xi, kernel)
    for j in range(w.shape[0]):
        np.testing.assert_allclose(w[j], fn(xi - (base + j)), atol=1e-14)
    # Nodes outside the stencil get nothing: the support is exactly `support` nodes.
    assert np.all(fn(xi - (base - 1)) == 0.0)
    assert np.all(fn(xi - (base + w.shape[0])) == 0.0)


@pytest.mark.parametrize("kernel", ["m4", "lambda2"])
@pytest.mark.parametrize("power", [0, 1, 2])
def test_stencil_reproduces_polynomials_up_to_degree_two(kernel, power):
    # sum_j w_j (x_j - xi)^k = delta_k0 for k = 0, 1, 2 (third-order kernels).
    xi = np.random.default_rng(1).uniform(-3, 3, 500)
    base, w = stencil(xi, kernel)
    nodes = base[None, :] + np.arange(w.shape[0])[:, None]
    moment = np.sum(w * (nodes - xi) ** power, axis=0)
    np.testing.assert_allclose(moment, 1.0 if power == 0 else 0.0, atol=1e-13)


def test_m4_third_moment_is_not_reproduced():
    # M'4 is third order, not fourth: the cubic moment is non-zero off the nodes. This guards
    # against a test above that would pass for any kernel.
    base, w = stencil(np.array([0.3]), "m4")
    nodes = base[None, :] + np.arange(4)[:, None]
    assert abs(np.sum(w * (nodes - 0.3) ** 3)) > 1e-3


def test_m4_values_and_continuity():
    assert m4(0.0) == 1.0 and m4(1.0) == 0.0 and m4(2.0) == 0.0 and m4(2.5) == 0.0
    assert m4(1.5) == pytest.approx(-1.0 / 16.0)
    s = np.array([1.0 - 1e-12, 1.0 + 1e-12])
    assert abs(np.diff(m4(s))[0]) < 1e-10  # continuous at s = 1


def test_lambda2_values():
    assert lambda2(0.0) == 1.0 and lambda2(1.0) == 0.0
    # Discontinuous at s = 1/2: 3/4 from the inside, 3/8 from the outside.
    assert lambda2(0.5 - 1e-12) == pytest.approx(0.75)
    assert lambda2(0.5) == pytest.approx(0.375)


def test_wall_weights_conserve_three_moments():
    s = np.linspace(0, 1, 11)
    w = wall_weights(s)
    nodes = np.arange(3)[:, None]
    for k in range(3):
        np.testing.assert_allclose(np.sum(w * nodes**k, axis=0), s**k, atol=1e-14)
    # The source's printed third weight s(s - 2)/2 fails the first condition.
    printed = np.stack([w[0], w[1], 0.5 * s * (s - 2)])
    assert not np.allclose(printed.sum(axis=0), 1.0)


def test_m6_conserves_moments_up_to_the_fourth_and_not_the_fifth():
    xi = np.random.default_rng(2).uniform(-3, 3, 500)
    base, w = stencil(xi, "m6")
    nodes = base[None, :] + np.arange(6)[:, None]
    for k in range(5):
        np.testing.assert_allclose(np.sum(w * (nodes - xi) ** k, axis=0), 1.0 if k == 0 else 0.0,
                                   atol=1e-12)
    assert np.abs(np.sum(w * (nodes - xi) ** 5, axis=0)).max() > 0.1


def test_m6_values_and_smoothness():
    assert m6(0.0) == 1.0 and m6(1.0) == 0.0 and m6(2.0) == 0.0 and m6(3.0) == 0.0
    for b in (1.0, 2.0, 3.0):  # continuous, with a continuous slope, at the breakpoints
        e = 1e-6
        assert abs(m6(b - e) - m6(b + e)) < 1e-5
        slope_in = (m6(b - e) - m6(b - 2 * e)) / e
        slope_out = (m6(b + 2 * e) - m6(b + e)) / e
        assert abs(slope_in - slope_out) < 1e-4


def test_unknown_kernel_is_refused():
    with pytest.raises(ValueError, match="kernel = 'm8'.*allowed: m4, lambda2, m6"):
        get_kernel("m8")


def test_the_kernel_table_is_what_the_stencils_the_options_and_the_ghosts_read():
    """kernels.KERNELS is the one definition: each stencil is `support` nodes wide, the
    remeshing options are its continuous kernels and the MPI ghosts its reaches, with the
    values they had when each was written out by hand."""
    from hrsph_ref.kernels import KERNELS
    from hrsph_ref.parallel.decomposition import KERNEL_REACH
    from hrsph_ref.params import REMESH_KERNELS

    assert list(KERNELS) == ["m4", "lambda2", "m6"]
    for name, k in KERNELS.items():
        assert k.name == name
        assert stencil(np.linspace(-3, 3, 61), name)[1].shape[0] == k.support
    assert [k.support for k in KERNELS.values()] == [4, 3, 6]
    assert [k.index for k in KERNELS.values()] == [0, 1, 2]
    assert REMESH_KERNELS == ("m4", "m6")
    assert KERNEL_REACH == {"m4": 3, "lambda2": 3, "m6": 4}

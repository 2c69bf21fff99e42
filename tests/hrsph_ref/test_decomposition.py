"""The slab decomposition without MPI: each rank's extended slab, scattered into as a periodic
mesh of its own by the unchanged kernels and folded into the owners, is the serial mesh; with
its ghosts filled from the owners, the serial acceleration on the planes the gather reads."""

import numpy as np
import pytest

from hrsph_ref.equations import acceleration, pressure
from hrsph_ref.interpolation import node_positions, p2m
from hrsph_ref.parallel.decomposition import (
    KERNEL_REACH,
    Slab,
    check_ranks,
    ghost_width,
    slab_bounds,
)

N, H = 32, 1.0 / 32


def test_slabs_cover_the_axis_unevenly():
    assert slab_bounds(32, 3) == [(0, 11), (11, 22), (22, 32)]
    for ranks in range(1, 9):
        b = slab_bounds(30, ranks)
        sizes = [k1 - k0 for k0, k1 in b]
        assert b[0][0] == 0 and b[-1][1] == 30
        assert all(b[r][1] == b[r + 1][0] for r in range(ranks - 1))
        assert max(sizes) - min(sizes) <= 1


def test_ghost_width_and_refusal():
    # M'4: 3 planes of reach; order 2 nests two half-width-1 stencils, order 6 two of 3
    assert ghost_width("m4", "m4", 2, 6) == 5
    assert ghost_width("m6", "m6", 6, 8) == 10
    check_ranks(32, 3, 10)
    with pytest.raises(ValueError, match="allowed at most 3 ranks"):
        check_ranks(32, 4, 10)


def _particles(rng, dim):
    """Particles up to half a cell from the nodes at the start of a step (not remeshed), and
    where they are after moving less than a cell along each axis, some across the periodic
    boundary."""
    x0 = node_positions((N,) * dim, H) + rng.uniform(-0.5, 0.5, (dim, N**dim)) * H
    return x0, x0 + rng.uniform(-0.99, 0.99, x0.shape) * H


def _folded(slabs, x0, x, q, kernel, dim):
    """The global mesh from every rank's extended-slab scatter, each plane added where it is
    (modulo N): the fold of the halo exchange, written out. Ranks own the particles by their
    nearest node at the start."""
    total = np.zeros((q.shape[0],) + (N,) * dim)
    owner = slabs[0].nearest_owner(x0[-1], H)
    for s in slabs:
        mine = owner == s.rank
        xl = s.local_positions(x[:, mine], s.shifts(x0[-1, mine], H))
        assert s.inside(xl, H)
        ext = p2m(xl, q[:, mine], s.ext_shape, H, kernel)
        for e in range(ext.shape[-1]):
            total[..., (s.origin() + e) % N] += ext[..., e]
    return total


@pytest.mark.parametrize("dim,ranks,kernel", [(2, 1, "m4"), (2, 3, "m6"), (3, 2, "m4"),
                                              (3, 3, "lambda2")])
def test_scatter_on_extended_slabs_folds_to_the_serial_mesh(dim, ranks, kernel):
    rng = np.random.default_rng(dim * 10 + ranks)
    x0, x = _particles(rng, dim)
    q = rng.uniform(0.5, 1.5, (dim + 1, x.shape[1]))
    g = ghost_width(kernel, "m4", 2, 6)
    slabs = [Slab((N,) * dim, r, ranks, g) for r in range(ranks)]
    serial = p2m(x, q, (N,) * dim, H, kernel)
    assert np.max(np.abs(_folded(slabs, x0, x, q, kernel, dim) - serial)) < 1e-13 * serial.max()


def test_too_few_ghosts_wrap_round_the_extended_slab():
    # The same scatter with one ghost plane less than the kernel's reach: a particle's
    # contribution lands on the wrong side of its slab, and the fold is not the serial mesh.
    rng = np.random.default_rng(7)
    x0, x = _particles(rng, 2)
    q = rng.uniform(0.5, 1.5, (1, x.shape[1]))
    slabs = [Slab((N, N), r, 3, KERNEL_REACH["m4"] - 1) for r in range(3)]
    serial = p2m(x, q, (N, N), H, "m4")
    assert np.max(np.abs(_folded(slabs, x0, x, q, "m4", 2) - serial)) > 1e-3


@pytest.mark.parametrize("fd_order,kernel", [(2, "m4"), (6, "m6")])
def test_acceleration_on_filled_slab_is_serial_where_the_gather_reads(fd_order, kernel):
    rng = np.random.default_rng(fd_order)
    dim, ranks = 3, 3
    shape = (N,) * dim
    k = 2 * np.pi * np.arange(N) / N
    xx = np.meshgrid(k, k, k, indexing="ij")
    rho = 1.0 + 0.01 * np.sin(xx[0]) * np.cos(2 * xx[2]) + 1e-3 * rng.standard_normal(shape)
    u = np.stack([np.sin(xx[0] + xx[2]), np.cos(xx[1]) * np.sin(xx[2]), np.cos(xx[2])])
    a_serial, _ = acceleration(rho, u, pressure(rho, 10.0), H, 0.01, "smagorinsky",
                               backend="numba", fd_order=fd_order)
    g = ghost_width(kernel, kernel, fd_order, 6)
    reach = KERNEL_REACH[kernel]
    for r in range(ranks):
        s = Slab(shape, r, ranks, g)
        planes = (s.origin() + np.arange(s.ext_shape[-1])) % N  # the filled ghosts' values
        a, _ = acceleration(rho[..., planes], u[..., planes], pressure(rho[..., planes], 10.0),
                            H, 0.01, "smagorinsky", backend="numba", fd_order=fd_order)
        read = slice(g - reach, g + s.planes + reach)
        want = a_serial[..., planes[read]]
        assert np.max(np.abs(a[..., read] - want)) < 1e-12 * np.abs(a_serial).max()
        # one plane further out the periodic wrap of the extended slab shows
        out = g - reach - 2 * fd_order // 2 - 1
        assert np.max(np.abs(a[..., out] - a_serial[..., planes[out]])) > 1e-6


def test_extended_slab_of_a_mesh_field_wraps_round_the_periodic_axis():
    # what each rank holds of a penalised case's solids: its planes and both ghost layers
    from hrsph_ref.parallel.step import slab_penalty
    from hrsph_ref.penalisation import Penalty

    n, g = 16, 5
    chi = np.broadcast_to(np.arange(n) / n, (n, n)).copy()
    pen = Penalty(chi, np.stack([chi, 1 - chi]), 1e-3, 0.5, True, "exact", np.stack([chi, chi]))
    for r, (k0, k1) in enumerate(slab_bounds(n, 3)):
        s = Slab((n, n), r, 3, g)
        planes = (np.arange(k0 - g, k1 + g) % n) / n
        local = slab_penalty(pen, s)
        assert local.chi.shape == s.ext_shape and np.array_equal(local.chi[0], planes)
        assert np.array_equal(local.u_o[1, 3], 1 - planes)
        assert np.array_equal(s.owned(local.force)[0], chi[:, k0:k1])
        assert (local.eta, local.phi, local.porosity, local.scheme) == (1e-3, 0.5, True, "exact")
    # one rank: the whole axis and its ghosts round it
    assert np.array_equal(Slab((n,), 0, 1, g).extended(np.arange(n)),
                          np.arange(-g, n + g) % n)

"""Slabs of the periodic mesh along its last axis, their ghost planes and halo exchanges.

Rank r owns the node planes [k0, k1) of the last axis (uneven slabs: the first n % P ranks
get one plane more) and the particles whose nearest node is on them. Its mesh is the
*extended slab*: G ghost planes, then its own planes, then G ghost planes, and the numba
kernels treat the extended slab as a periodic mesh of its own. The ghosts are wide enough
that nothing a rank's particles scatter or gather wraps round the extended slab; the
periodic coupling between ranks is the halo exchange (mpi4py Sendrecv with the two
neighbours, which are the same rank on two ranks and the rank itself on one):

- ``fold``: the scatter's contributions to the ghost planes are added to their owners;
- ``fill``: the ghost planes get the owners' values, before operators, filters and gathers.

Ghost width G = K + 2 r (``ghost_width``): a particle is at most half a cell from its
nearest node at the start of a step and moves less than a cell in the step (checked every
stage), so it lies within 1.5 cells of its slab and an interpolation kernel of half-support
s reaches K = floor(s + 1.5) planes beyond the slab (3 for M'4 and Lambda_2, 4 for M'6); the
acceleration nests two central differences of half-width r (the viscous grad div, the
sub-grid stress's divergence of the velocity gradient), so the mesh fields must be right 2 r
planes further out for the acceleration to be right on the K planes the gather reads. The
remeshing filter needs order / 2 <= 4 <= G planes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..kernels import KERNELS, reach
from ..operators import D1

Array = NDArray[np.float64]
# Largest distance, in cells, of a particle from its slab during a step (half a cell to its
# nearest node at the start, less than one cell of motion in the step).
MAX_OFFSET = 1.5
# Planes beyond the slab that each kernel reaches from a particle within 1.5 cells of it
# (m4 3, lambda2 3, m6 4).
KERNEL_REACH = {name: reach(name, MAX_OFFSET) for name in KERNELS}


def ghost_width(kernel: str, remesh_kernel: str, fd_order: int, filter_order: int) -> int:
    planes = max(KERNEL_REACH[kernel], KERNEL_REACH[remesh_kernel])
    return max(planes + 2 * len(D1[fd_order]), filter_order // 2)


def slab_bounds(n: int, ranks: int) -> list[tuple[int, int]]:
    """[k0, k1) of every rank: contiguous, the first n % ranks one plane longer."""
    sizes = [n // ranks + (r < n % ranks) for r in range(ranks)]
    starts = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    return [(int(starts[r]), int(starts[r + 1])) for r in range(ranks)]


def check_ranks(n: int, ranks: int, ghosts: int) -> None:
    """Each ghost layer must lie within one neighbour's slab (the exchange is with neighbours)."""
    smallest = n // ranks
    if smallest < ghosts:
        raise ValueError(
            f"{ranks} MPI ranks are too many for n = {n}: a slab of {smallest} planes is "
            f"thinner than the {ghosts} ghost planes these numerics need; allowed at most "
            f"{max(n // ghosts, 1)} ranks"
        )


@dataclass(frozen=True)
class Slab:
    """Rank ``rank``'s part of a periodic mesh of ``shape`` (the last axis is split)."""

    shape: tuple[int, ...]
    rank: int
    ranks: int
    ghosts: int

    @property
    def bounds(self) -> tuple[int, int]:
        return slab_bounds(self.shape[-1], self.ranks)[self.rank]

    @property
    def planes(self) -> int:
        k0, k1 = self.bounds
        return k1 - k0

    @property
    def owned_shape(self) -> tuple[int, ...]:
        return (*self.shape[:-1], self.planes)

    @property
    def ext_shape(self) -> tuple[int, ...]:
        return (*self.shape[:-1], self.planes + 2 * self.ghosts)

    @property
    def left(self) -> int:
        return (self.rank - 1) % self.ranks

    @property
    def right(self) -> int:
        return (self.rank + 1) % self.ranks

    def owned(self, f: Array) -> Array:
        """The owned planes of an extended-slab field (..., planes + 2 G)."""
        g = self.ghosts
        return f[..., g:g + self.planes]

    def origin(self) -> int:
        """Global plane index of the extended slab's first plane."""
        return self.bounds[0] - self.ghosts

    def extended(self, f: Array) -> Array:
        """The extended slab (..., planes + 2 G) of a global mesh field (..., n): its own
        planes and the ghosts' values, taken round the periodic boundary."""
        n = self.shape[-1]
        return np.take(f, (self.origin() + np.arange(self.ext_shape[-1])) % n, axis=-1)

    def shifts(self, z: Array, h: float) -> Array:
        """Per particle of this slab (at the start of a step): the amount to subtract from
        its last coordinate so that it sits in the extended slab, within half a cell of its
        nearest node (a particle across the periodic boundary is brought round by the
        domain's length)."""
        wraps = np.floor(np.rint(z / h) / self.shape[-1])
        return (self.origin() + self.shape[-1] * wraps) * h

    def local_positions(self, x: Array, shift: Array) -> Array:
        xl = x.copy()
        xl[-1] -= shift
        return xl

    def inside(self, xl: Array, h: float) -> bool:
        """Whether every particle is within MAX_OFFSET cells of the slab (so nothing it
        scatters or gathers wraps round the extended slab)."""
        if xl.shape[1] == 0:
            return True
        xi = xl[-1] / h
        g = self.ghosts
        return bool(xi.min() > g - MAX_OFFSET and xi.max() < g + self.planes - 1 + MAX_OFFSET)

    def owned_nodes(self, h: float) -> Array:
        """Positions (d, N_local) of the owned nodes, in C order of the owned mesh (the
        serial node_positions' values: the same products i h)."""
        k0, k1 = self.bounds
        axes = [np.arange(n) * h for n in self.shape[:-1]] + [np.arange(k0, k1) * h]
        grids = np.meshgrid(*axes, indexing="ij")
        return np.stack([g.ravel() for g in grids])

    def owned_indices(self) -> Array:
        """Global particle indices (C order of the mesh) of the owned nodes."""
        k0, k1 = self.bounds
        lead = np.arange(int(np.prod(self.shape[:-1])), dtype=np.int64)[:, None]
        return (lead * self.shape[-1] + np.arange(k0, k1)[None, :]).ravel()

    def nearest_owner(self, z: Array, h: float) -> Array:
        """The rank owning each particle's nearest node plane."""
        n = self.shape[-1]
        k = np.rint(z / h).astype(np.int64) % n
        owner = np.empty(n, dtype=np.int64)
        for r, (a, b) in enumerate(slab_bounds(n, self.ranks)):
            owner[a:b] = r
        return owner[k]

    def halo_bytes(self, fields: int) -> int:
        """Bytes this rank sends (and receives) per exchange, fold or fill, of ``fields``
        float64 fields: G planes to each neighbour."""
        return 2 * self.ghosts * int(np.prod(self.shape[:-1])) * fields * 8

    def step_halo_bytes(self, stages: int = 3, on_nodes: bool = True,
                        remesh: bool = True) -> int:
        """Bytes this rank sends (and receives) in the halo exchanges of one step of mass and
        impulse (d + 1 fields): a fold and a fill per stage (only the fill where the
        particles sit on the nodes: the first stage of a step after a remesh), and a fold
        and a fill for the remesh."""
        exchanges = 2 * stages - (1 if on_nodes else 0) + (2 if remesh else 0)
        return exchanges * self.halo_bytes(len(self.shape) + 1)


# ----------------------------------------------------------------------------- the exchanges


def _sendrecv(comm: Any, send: Array, dest: int, source: int, tag: int) -> Array:
    recv = np.empty_like(send)
    comm.Sendrecv(np.ascontiguousarray(send), dest=dest, sendtag=tag, recvbuf=recv,
                  source=source, recvtag=tag)
    return recv


def fold(comm: Any, slab: Slab, f: Array) -> None:
    """Add the ghost planes of f (nq, *ext_shape) to the planes they are, on their owners;
    the ghosts are zeroed (in place)."""
    g, p = slab.ghosts, slab.planes
    # low ghosts are the left neighbour's last g planes; high ghosts the right one's first g
    from_right = _sendrecv(comm, f[..., :g], slab.left, slab.right, 11)
    from_left = _sendrecv(comm, f[..., g + p:], slab.right, slab.left, 12)
    f[..., p:p + g] += from_right
    f[..., g:2 * g] += from_left
    f[..., :g] = 0.0
    f[..., g + p:] = 0.0


def fill(comm: Any, slab: Slab, f: Array) -> None:
    """Set the ghost planes of f (..., *ext_shape) to their owners' values (in place)."""
    g, p = slab.ghosts, slab.planes
    f[..., g + p:] = _sendrecv(comm, f[..., g:2 * g], slab.left, slab.right, 13)
    f[..., :g] = _sendrecv(comm, f[..., p:p + g], slab.right, slab.left, 14)

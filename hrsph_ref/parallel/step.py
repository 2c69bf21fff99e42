"""One time step of a rank's slab: the serial step (solver.stage_rhs and solver.advance, with
or without a penalty) with the scatter folded into the owners and the ghosts filled before
the operators and the gathers.

A penalised case's solids (chi, U_o, the body force) do not move: each rank holds them on its
extended slab, ghosts included (slab_penalty), so the penalty needs no exchange; the momentum
it removes, the drag, is a sum over the ranks (Allreduce).

The arithmetic on every node is the serial code's; only the order in which a node's
contributions from two ranks are summed differs (round-off). Every check that can stop the
run is a reduction over the ranks, so all ranks stop at the same point with the same reason.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import operators as op
from .. import timestep as ts
from ..equations import acceleration, pressure, smagorinsky_viscosity, strain_rate
from ..filters import high_order_filter
from ..integrators import get_integrator
from ..interpolation import m2p, p2m
from ..params import Physics, SolverParams
from ..state import Instability
from .decomposition import MAX_OFFSET, Slab, fill, fold

Array = NDArray[np.float64]


@dataclass
class Particles:
    """A rank's particles, in global coordinates; ``shift`` brings each into the extended
    slab (Slab.shifts). ``on_nodes``: they are the owned nodes, in C order. ``idx``: their
    global indices (the serial order), ascending; None if they sat on the owned nodes at the
    start of the step (Slab.owned_indices)."""

    x: Array
    u: Array
    m: Array
    shift: Array
    on_nodes: bool
    idx: Array | None = None

    def take(self, keep: Array) -> tuple[Array, Array, Array, Array]:
        assert self.idx is not None
        return self.x[:, keep], self.u[:, keep], self.m[keep], self.idx[keep]


def owners(slab: Slab, x: Array, h: float) -> list[Array]:
    """Per rank: the ascending indices of the particles x (d, N) whose nearest node is on
    its slab, the particles it steps from there."""
    owner = slab.nearest_owner(x[-1], h)
    return [np.flatnonzero(owner == r) for r in range(slab.ranks)]


def migrate(comm: Any, slab: Slab, part: Particles, h: float) -> Particles:
    """Particles off the nodes after a step, each to the rank owning its nearest node (this
    one or a neighbour: a particle moves less than a cell in a step), in ascending global
    index, with their shifts: what owners() hands each rank, without rank 0."""
    if part.idx is None:
        part = dataclasses.replace(part, idx=slab.owned_indices())
    owner = slab.nearest_owner(part.x[-1], h)
    stay = owner == slab.rank
    left = ~stay & (owner == slab.left)
    right = ~stay & ~left & (owner == slab.right)
    # within 1.5 cells of the slab (checked in the step), thinner than a slab: a neighbour's
    assert (stay | left | right).all()
    pieces = [part.take(stay),
              comm.sendrecv(part.take(left), dest=slab.left, sendtag=21, source=slab.right,
                            recvtag=21),
              comm.sendrecv(part.take(right), dest=slab.right, sendtag=22, source=slab.left,
                            recvtag=22)]
    x, u, m, idx = (np.concatenate([p[i] for p in pieces], axis=-1) for i in range(4))
    order = np.argsort(idx, kind="stable")
    x = x[:, order]
    return Particles(x, u[:, order], m[order], slab.shifts(x[-1], h), False, idx[order])


def _flags(comm: Any, *values: float) -> Array:
    """Elementwise maximum over the ranks (one reduction for several checks)."""
    from mpi4py import MPI

    out = np.empty(len(values))
    comm.Allreduce(np.array(values, dtype=np.float64), out, op=MPI.MAX)
    return out


def _left_slab(comm: Any, slab: Slab, xl: Array, h: float) -> None:
    if _flags(comm, 0.0 if slab.inside(xl, h) else 1.0)[0] > 0.0:
        raise Instability(f"a particle moved more than {MAX_OFFSET - 0.5:g} cell in one step, "
                           "beyond the ghost planes of its MPI rank's slab")


def scatter(comm: Any, slab: Slab, xl: Array, q: Array, h: float, kernel: str,
            backend: str) -> Array:
    """Particle to mesh on the extended slab: each owned node gets every rank's
    contributions, each ghost plane its owner's values."""
    mesh = p2m(xl, q, slab.ext_shape, h, kernel, backend)
    fold(comm, slab, mesh)
    fill(comm, slab, mesh)
    return mesh


def from_nodes(comm: Any, slab: Slab, q: Array) -> Array:
    """The mesh of particles that sit on the owned nodes (M'4 is the identity there)."""
    mesh = np.zeros((q.shape[0], *slab.ext_shape))
    slab.owned(mesh)[...] = q.reshape((q.shape[0], *slab.owned_shape))
    fill(comm, slab, mesh)
    return mesh


def _check_mass(comm: Any, slab: Slab, mass: Array) -> None:
    """The mesh mass's checks of solver.stage_rhs over every rank's owned nodes."""
    mmin = float(slab.owned(mass).min()) if slab.planes else math.inf
    bad, neg = _flags(comm, 0.0 if math.isfinite(mmin) else 1.0,
                      -mmin if math.isfinite(mmin) else 0.0)
    if bad > 0.0:
        raise Instability("NaN or infinite mass on the mesh")
    if -neg <= 0.0:
        raise Instability(f"density went negative on the mesh (min mass {-neg:.3g})")


def _at_particles(slab: Slab, xl: Array | None, f: Array, h: float, sp: SolverParams) -> Array:
    """Extended-slab fields at the particles (local positions xl); None: the particles are
    the owned nodes, where the interpolation is the identity."""
    if xl is None:
        return np.ascontiguousarray(slab.owned(f)).reshape(f.shape[0], -1)
    return m2p(xl, f, h, sp.kernel, sp.backend)


def _stage_mesh(comm: Any, slab: Slab, part: Particles, x: Array, q: Array, identity: bool,
                h: float, sp: SolverParams) -> tuple[Array | None, Array]:
    """(local positions, None on the nodes; the checked mesh of q) of a stage."""
    if identity:
        mesh, xl = from_nodes(comm, slab, q), None
    else:
        xl = slab.local_positions(x, part.shift)
        _left_slab(comm, slab, xl, h)
        mesh = scatter(comm, slab, xl, q, h, sp.kernel, sp.backend)
    _check_mass(comm, slab, mesh[0])
    return xl, mesh


def stage_rhs(comm: Any, slab: Slab, phys: Physics, sp: SolverParams, part: Particles,
              pen: Any = None):
    """solver.stage_rhs on the slab: d(x, u)/dt, or with ``pen`` (the solids on the extended
    slab) d(x, u, m)/dt."""
    from .. import penalisation

    h, dim = phys.h, phys.dim
    cell = h**dim
    calls = [0]

    def rhs(t: float, y: list[Array]) -> list[Array]:
        x, u = y[:2]
        m = part.m if pen is None else y[2]
        identity = part.on_nodes and calls[0] == 0
        calls[0] += 1
        q = np.concatenate([m[None], m[None] * u])
        xl, mesh = _stage_mesh(comm, slab, part, x, q, identity, h, sp)
        rho = mesh[0] / cell
        um = mesh[1:] / mesh[0]
        a, _ = acceleration(
            rho, um, pressure(rho, phys.c, phys.rho0, phys.p0), h, phys.mu,
            sp.model, sp.cs, sp.backend, sp.fd_order,
        )
        if pen is None:
            return [u, _at_particles(slab, xl, a, h, sp)]
        f = _at_particles(slab, xl, penalisation.mesh_rhs_fields(pen, a, um, h, sp), h, sp)
        return [u, *penalisation.particle_rhs(f, u, m, pen, dim, cell)]

    return rhs


def slab_penalty(pen: Any, slab: Slab) -> Any:
    """A Penalty of the whole mesh restricted to the extended slab: chi, U_o and the body
    force on the slab's planes and its ghosts (the solids do not move: no exchange needed)."""
    from ..penalisation import Penalty

    force = None if pen.force is None else slab.extended(pen.force)
    return Penalty(slab.extended(pen.chi), slab.extended(pen.u_o), pen.eta, pen.phi,
                   pen.porosity, pen.scheme, force)


def _relax(slab: Slab, part: Particles, pen: Any, phys: Physics, sp: SolverParams,
           dt: float) -> tuple[Particles, Array]:
    """penalisation.penalise on the slab: (particles, the momentum they lost (d,))."""
    from ..penalisation import penalty_fields, relax_at

    xl = None if part.on_nodes else slab.local_positions(part.x, part.shift)
    f = _at_particles(slab, xl, penalty_fields(pen), phys.h, sp)
    u, removed = relax_at(f, part.u, part.m, pen, phys, dt)
    return dataclasses.replace(part, u=u), removed


def remesh(comm: Any, slab: Slab, part: Particles, h: float, sp: SolverParams,
           strength: float) -> Particles:
    """interpolation.remesh on the slab: new particles on the owned nodes."""
    xl = slab.local_positions(part.x, part.shift)
    q = np.concatenate([part.m[None, :], part.m[None, :] * part.u])
    mesh = scatter(comm, slab, xl, q, h, sp.remesh_kernel, sp.backend)
    if strength > 0.0:
        # the filter's stencil reaches filter_order / 2 <= ghosts planes: right on the slab
        mesh = high_order_filter(mesh, strength / len(slab.shape), sp.filter_order,
                                 axes=tuple(range(1, mesh.ndim)), backend=sp.backend)
    own = np.ascontiguousarray(slab.owned(mesh)).reshape(q.shape[0], -1)
    m_new = own[0]
    return Particles(slab.owned_nodes(h), own[1:] / m_new, m_new,
                     np.full(m_new.size, slab.origin() * h), True)


def advance(comm: Any, slab: Slab, phys: Physics, sp: SolverParams, part: Particles, t: float,
            dt: float, strain: float, since: int, strength: float, pen: Any = None
            ) -> tuple[Particles, float, int, Array | None]:
    """solver.advance on the slab, with ``pen`` (slab_penalty) or without:
    (particles, strain, steps since the last remesh, the drag: the momentum the penalty
    removed per unit time, summed over the ranks; None without pen). ``strain`` is the
    accumulated strain with this step's included; ``strength`` the filter's if the step
    remeshes."""
    from mpi4py import MPI

    split = pen is not None and pen.scheme == "exact"
    removed = np.zeros(phys.dim)
    if split:  # Strang: half the penalty before the step, half after
        part, removed = _relax(slab, part, pen, phys, sp, 0.5 * dt)
    rhs = stage_rhs(comm, slab, phys, sp, part, pen)
    with np.errstate(all="ignore"):  # overflow shows up as NaN, checked below
        if pen is None:
            x, u = get_integrator(sp.integrator)([part.x, part.u], t, dt, rhs)
            m = part.m
        else:
            x, u, m = get_integrator(sp.integrator)([part.x, part.u, part.m], t, dt, rhs)
    finite = bool(np.isfinite(x).all() and np.isfinite(u).all())
    if pen is None:
        if _flags(comm, 0.0 if finite else 1.0)[0] > 0.0:
            raise Instability("NaN or infinite particle position or velocity")
    else:
        finite = finite and bool(np.isfinite(m).all())
        mmin = float(m.min()) if m.size else math.inf
        bad, neg = _flags(comm, 0.0 if finite else 1.0, -mmin if finite else math.inf)
        if bad > 0.0:
            raise Instability("NaN or infinite particle position, velocity or mass")
        if not -neg > 0.0:
            raise Instability(f"a particle mass went negative (min {-neg:.3g})")
    part = Particles(x, u, m, part.shift, False, part.idx)
    _left_slab(comm, slab, slab.local_positions(x, part.shift), phys.h)
    since += 1
    due = since >= sp.remesh_every or (
        sp.remesh_distortion is not None and strain >= sp.remesh_distortion
    )
    if due:
        part = remesh(comm, slab, part, phys.h, sp, strength)
        mmin = float(part.m.min()) if part.m.size else math.inf
        neg = _flags(comm, -mmin if not math.isnan(mmin) else math.inf)[0]
        if not -neg > 0.0:
            raise Instability(f"density went negative in remeshing (min mass {-neg:.3g})")
        strain, since = 0.0, 0
    if pen is None:
        return part, strain, since, None
    if split:
        part, more = _relax(slab, part, pen, phys, sp, 0.5 * dt)
        removed = removed + more
    total = np.empty_like(removed)
    comm.Allreduce(removed, total, op=MPI.SUM)
    return part, strain, since, total / dt


def gradient_maxima(comm: Any, slab: Slab, phys: Physics, sp: SolverParams,
                    part: Particles) -> tuple[float, float]:
    """(||grad u||_inf, the largest nu_t, 0 without a sub-grid model) of the mesh velocity,
    as solver.step_limits has them: maxima over the ranks' owned nodes (Allreduce), +inf
    where a rank's are not finite."""
    from mpi4py import MPI

    if part.on_nodes:  # the mesh velocity is the particles' (solver.mesh_fields)
        um = np.zeros((phys.dim, *slab.ext_shape))
        slab.owned(um)[...] = part.u.reshape((phys.dim, *slab.owned_shape))
        fill(comm, slab, um)
    else:
        xl = slab.local_positions(part.x, part.shift)
        q = np.concatenate([part.m[None], part.m[None] * part.u])
        mesh = scatter(comm, slab, xl, q, phys.h, sp.kernel, sp.backend)
        um = mesh[1:] / mesh[0]
    # the stencils reach fd_order / 2 <= ghosts planes: right on the owned ones
    grad = np.ascontiguousarray(slab.owned(op.velocity_gradient(um, phys.h, sp.fd_order)))
    local = [ts.velocity_gradient_norm(grad), 0.0]
    if sp.model == "smagorinsky":
        local[1] = float(smagorinsky_viscosity(strain_rate(grad), sp.cs, phys.h).max())
    local = [v if math.isfinite(v) else math.inf for v in local]
    out = np.empty(2)
    comm.Allreduce(np.array(local), out, op=MPI.MAX)
    return float(out[0]), float(out[1])

"""One time step of a rank's slab: the serial step (solver.stage_rhs, solver.advance) with
the scatter folded into the owners and the ghosts filled before the operators and the gathers.

The arithmetic on every node is the serial code's; only the order in which a node's
contributions from two ranks are summed differs (round-off). Every check that can stop the
run is a reduction over the ranks, so all ranks stop at the same point with the same reason.
"""

from __future__ import annotations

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
from .decomposition import MAX_OFFSET, Slab, fill, fold

Array = NDArray[np.float64]


@dataclass
class Particles:
    """A rank's particles, in global coordinates; ``shift`` brings each into the extended
    slab (Slab.shifts). ``on_nodes``: they are the owned nodes, in C order."""

    x: Array
    u: Array
    m: Array
    shift: Array
    on_nodes: bool


def _flags(comm: Any, *values: float) -> Array:
    """Elementwise maximum over the ranks (one reduction for several checks)."""
    from mpi4py import MPI

    out = np.empty(len(values))
    comm.Allreduce(np.array(values, dtype=np.float64), out, op=MPI.MAX)
    return out


def _instability(reason: str) -> Exception:
    from ..solver import Instability

    return Instability(reason)


def _left_slab(comm: Any, slab: Slab, xl: Array, h: float) -> None:
    if _flags(comm, 0.0 if slab.inside(xl, h) else 1.0)[0] > 0.0:
        raise _instability(f"a particle moved more than {MAX_OFFSET - 0.5:g} cell in one step, "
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


def stage_rhs(comm: Any, slab: Slab, phys: Physics, sp: SolverParams, part: Particles):
    """solver.stage_rhs on the slab."""
    h, dim = phys.h, phys.dim
    cell = h**dim
    m = part.m
    calls = [0]

    def rhs(t: float, y: list[Array]) -> list[Array]:
        x, u = y
        identity = part.on_nodes and calls[0] == 0
        calls[0] += 1
        q = np.concatenate([m[None], m[None] * u])
        if identity:
            mesh = from_nodes(comm, slab, q)
            xl = x
        else:
            xl = slab.local_positions(x, part.shift)
            _left_slab(comm, slab, xl, h)
            mesh = scatter(comm, slab, xl, q, h, sp.kernel, sp.backend)
        mass = mesh[0]
        mmin = float(slab.owned(mass).min()) if slab.planes else math.inf
        bad, neg = _flags(comm, 0.0 if math.isfinite(mmin) else 1.0,
                          -mmin if math.isfinite(mmin) else 0.0)
        if bad > 0.0:
            raise _instability("NaN or infinite mass on the mesh")
        if -neg <= 0.0:
            raise _instability(f"density went negative on the mesh (min mass {-neg:.3g})")
        rho = mass / cell
        a, _ = acceleration(
            rho, mesh[1:] / mass, pressure(rho, phys.c, phys.rho0, phys.p0), h, phys.mu,
            sp.model, sp.cs, sp.backend, sp.fd_order,
        )
        if identity:
            return [u, np.ascontiguousarray(slab.owned(a)).reshape(dim, -1)]
        return [u, m2p(xl, a, h, sp.kernel, sp.backend)]

    return rhs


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
            dt: float, strain: float, since: int, strength: float
            ) -> tuple[Particles, float, int]:
    """solver.advance on the slab: (particles, strain, steps since the last remesh).
    ``strain`` is the accumulated strain with this step's included; ``strength`` the
    filter's if the step remeshes."""
    rhs = stage_rhs(comm, slab, phys, sp, part)
    with np.errstate(all="ignore"):  # overflow shows up as NaN, checked below
        x, u = get_integrator(sp.integrator)([part.x, part.u], t, dt, rhs)
    finite = bool(np.isfinite(x).all() and np.isfinite(u).all())
    if _flags(comm, 0.0 if finite else 1.0)[0] > 0.0:
        raise _instability("NaN or infinite particle position or velocity")
    part = Particles(x, u, part.m, part.shift, False)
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
            raise _instability(f"density went negative in remeshing (min mass {-neg:.3g})")
        strain, since = 0.0, 0
    return part, strain, since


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

"""The particle solver under ``mpirun -np N python -m hrsph_ref run CASE ...``.

Rank 0 runs the serial run loop unchanged (options, checks, the lock, the time step, the
records, checkpoints and files: solver.run); its steps go through ``Decomposed.advance``,
which has every rank, rank 0 included, step its slab (step.py) and gathers the new particles
to rank 0. So the time step, the records and the files are the serial code's on the same
arrays, a checkpoint is the serial one (a run resumes on any rank count, serial included),
and every rank keeps its particles from one step to the next: after a remesh every particle
sits on a node of its own slab, and particles that were not remeshed (``remesh_every`` > 1)
move to the neighbour owning their nearest node (step.migrate), as rank 0 reckons from the
gathered state (step.owners) to put them back in order. Rank 0 hands particles out only to
ranks that do not hold them (the first step, a resumed run). The gather itself is for the
records, which rank 0 takes after every step. A penalised case's step (solver.advance
with pen) comes here with its Penalty: at the first step rank 0 sends every rank
its extended slab of the solids, which the ranks keep for the run, and the drag, summed over
the ranks, is set on rank 0's Penalty for the records.

mpi4py is imported only under an MPI launcher, so a serial run needs neither mpi4py nor MPI.
"""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Iterator
from typing import Any

import numpy as np

from outdirs import interrupts

from .. import process
from ..interpolation import node_positions
from ..params import Physics, SolverParams
from ..state import Instability, State
from .decomposition import Slab, check_ranks, ghost_width
from .step import Particles, advance, gradient_maxima, migrate, owners, slab_penalty

# Set by the launchers for each rank: Open MPI's mpirun, PMI(x) of srun and MPICH.
LAUNCHER_VARS = ("OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE")

_active: Decomposed | None = None


def under_mpi() -> bool:
    """True when an MPI launcher started this process (even on one rank)."""
    return any(v in os.environ for v in LAUNCHER_VARS)


def _comm() -> Any:
    from mpi4py import MPI  # here only: a serial run does not need it

    return MPI.COMM_WORLD


def worker() -> bool:
    """A rank other than 0 under an MPI launcher."""
    return under_mpi() and _comm().Get_rank() > 0


def active() -> Decomposed | None:
    """The decomposition of rank 0's run under MPI; None in a serial run."""
    return _active


def check_run(case: Any, cp: Any, sp: SolverParams, ranks: int) -> int:
    """The ghost width of the run on ``ranks`` ranks; ValueError if the decomposition cannot
    take it: slabs thinner than the ghosts (check_ranks)."""
    g = ghost_width(sp.kernel, sp.remesh_kernel, sp.fd_order, sp.filter_order)
    check_ranks(case.physics(cp).n, ranks, g)
    return g


def make_slab(comm: Any, phys: Physics, sp: SolverParams) -> Slab:
    g = ghost_width(sp.kernel, sp.remesh_kernel, sp.fd_order, sp.filter_order)
    check_ranks(phys.n, comm.Get_size(), g)
    return Slab(phys.shape, comm.Get_rank(), comm.Get_size(), g)


class _Engine:
    """A rank's slab and particles between steps."""

    def __init__(self, comm: Any) -> None:
        self.comm = comm
        self.part: Particles | None = None
        self.pen: Any = None  # a penalised run's solids on this rank's extended slab

    def step(self, arg: tuple, handed: Particles | None, penalised: bool
             ) -> tuple[Particles, float, int, Any]:
        phys, sp, t, dt, strain, since, strength = arg
        slab = make_slab(self.comm, phys, sp)
        if handed is not None:
            self.part = handed
        assert self.part is not None and (self.pen is not None or not penalised)
        if handed is None and not self.part.on_nodes:  # kept from the last step
            self.part = migrate(self.comm, slab, self.part, phys.h)
        out = advance(self.comm, slab, phys, sp, self.part, t, dt, strain, since, strength,
                      self.pen if penalised else None)
        self.part = out[0]
        return out

    def maxima(self, arg: tuple, handed: Particles | None) -> tuple[float, float]:
        phys, sp = arg
        if handed is not None:
            self.part = handed
        assert self.part is not None
        return gradient_maxima(self.comm, make_slab(self.comm, phys, sp), phys, sp, self.part)


def _hand_out(slab: Slab, x: np.ndarray, u: np.ndarray, m: np.ndarray, h: float,
              on_nodes: bool) -> list[tuple]:
    """Per rank: (indices, Particles) of the particles it owns (the owned nodes in C order
    when they sit on the nodes, else those whose nearest node is on its slab)."""
    out = []
    owned = None if on_nodes else owners(slab, x, h)
    for r in range(slab.ranks):
        s = Slab(slab.shape, r, slab.ranks, slab.ghosts)
        idx = s.owned_indices() if owned is None else owned[r]
        xr = x[:, idx]
        out.append((idx, Particles(xr, u[:, idx], m[idx], s.shifts(xr[-1], h), on_nodes,
                                   None if on_nodes else idx)))
    return out


class Decomposed:
    """Rank 0's side: solver.advance on every rank's slab."""

    def __init__(self, comm: Any) -> None:
        self.comm = comm
        self.engine = _Engine(comm)
        self.last: Any = None  # the State this object returned last: the ranks hold it
        self.indices: list[np.ndarray] = []
        self.pen: Any = None  # the Penalty whose slabs the ranks hold

    def _hand_out(self, state: Any, slab: Slab, h: float) -> Particles:
        """Rank 0's share of ``state``, the other ranks' sent (after the command)."""
        parts = _hand_out(slab, state.x, state.u, state.m, h, state.since_remesh == 0)
        self.indices = [idx for idx, _ in parts]
        return self.comm.scatter([p for _, p in parts], root=0)

    def gradient_maxima(self, state: Any, phys: Physics, sp: SolverParams
                        ) -> tuple[float, float]:
        """(||grad u||_inf, the largest nu_t) of ``state`` over every rank's slab."""
        slab = make_slab(self.comm, phys, sp)
        held = state is self.last
        with interrupts.deferred():  # the other ranks wait in the collective calls
            _bcast(self.comm, "maxima", ((phys, sp), held, None))
            handed = None if held else self._hand_out(state, slab, phys.h)
            self.last = state  # the ranks hold it now
            return self.engine.maxima((phys, sp), handed)

    def _send_penalty(self, pen: Any, slab: Slab) -> None:
        """Every rank's extended slab of the solids (rank 0's its own)."""
        slabs = [Slab(slab.shape, r, slab.ranks, slab.ghosts) for r in range(slab.ranks)]
        self.engine.pen = self.comm.scatter([slab_penalty(pen, s) for s in slabs], root=0)
        self.pen = pen

    def advance(self, state: Any, phys: Physics, sp: SolverParams, dt: float, gnorm: float,
                filter_scale: float = 1.0, pen: Any = None) -> Any:
        """solver.advance of ``state`` over every rank's slab; with ``pen`` the drag, summed
        over the ranks, is set on pen."""
        from ..solver import filter_strength  # the solver imports this module

        comm = self.comm
        slab = make_slab(comm, phys, sp)  # a refusal here is rank 0's ValueError
        strain = state.strain + dt * gnorm
        since = state.since_remesh
        strength = filter_strength(sp, phys, dt * (since + 1), filter_scale)
        held = state is self.last  # the ranks keep it; off the nodes they migrate it
        if held and since > 0:  # which rank steps which particle: as they migrate them
            self.indices = owners(slab, state.x, phys.h)
        arg = (phys, sp, state.t, dt, strain, since, strength)
        # None: no solids; True: the ranks get pen's slabs first; False: they hold them
        solids = None if pen is None else pen is not self.pen
        with interrupts.deferred():  # the other ranks wait in the collective calls
            _bcast(comm, "step", (arg, held, solids))
            if solids:
                self._send_penalty(pen, slab)
            handed = None if held else self._hand_out(state, slab, phys.h)
            part, strain, since, drag = self.engine.step(arg, handed, pen is not None)
            pieces = comm.gather((part.x, part.u, part.m) if since > 0 else (part.u, part.m),
                                 root=0)
        if pen is not None:
            pen.drag = drag
        x, u, m = _assemble(slab, pieces, self.indices, state, since == 0, phys.h)
        new = State(state.t + dt, state.step + 1, x, u, m, strain, since)
        self.last = new
        return new


def _assemble(slab: Slab, pieces: list, indices: list[np.ndarray], state: Any,
              remeshed: bool, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The global (x, u, m) in the serial order from every rank's particles."""
    shape, dim = slab.shape, len(slab.shape)
    if remeshed:
        u = np.empty((dim, *shape))
        m = np.empty(shape)
        for r, (ur, mr) in enumerate(pieces):
            s = Slab(shape, r, slab.ranks, slab.ghosts)
            k0, k1 = s.bounds
            u[..., k0:k1] = ur.reshape((dim, *s.owned_shape))
            m[..., k0:k1] = mr.reshape(s.owned_shape)
        return node_positions(shape, h), u.reshape(dim, -1), m.reshape(-1)
    x, u, m = np.empty_like(state.x), np.empty_like(state.u), np.empty_like(state.m)
    for idx, (xr, ur, mr) in zip(indices, pieces, strict=True):
        x[:, idx], u[:, idx], m[idx] = xr, ur, mr
    return x, u, m


def _bcast(comm: Any, cmd: str, arg: Any = None) -> None:
    comm.bcast((cmd, arg), root=0)


def serve() -> int:
    """The loop of a rank other than 0: rank 0's steps until it ends (exit code 0).

    A stop signal is rank 0's to handle (it writes the checkpoint and the summary after the
    step under way, which needs these ranks), so it is ignored here."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    comm = _comm()
    engine = _Engine(comm)
    try:
        while True:
            cmd, arg = comm.bcast(None, root=0)
            if cmd == "exit":
                return 0
            step_arg, held, solids = arg
            if solids:
                engine.pen = comm.scatter(None, root=0)
            handed = None if held else comm.scatter(None, root=0)
            if cmd == "maxima":
                engine.maxima(step_arg, handed)
                continue
            try:
                part, _, since, _ = engine.step(step_arg, handed, solids is not None)
            except Instability:  # every rank saw it (the checks are reductions): rank 0 stops
                continue
            comm.gather((part.x, part.u, part.m) if since > 0 else (part.u, part.m), root=0)
    except Exception:  # a rank that failed would leave the others waiting: end them all
        import traceback

        traceback.print_exc()
        comm.Abort(1)
        return 1


@contextlib.contextmanager
def session(case: Any = None, cp: Any = None, sp: SolverParams | None = None
            ) -> Iterator[None]:
    """Rank 0's run under MPI: its steps shared by every rank, which are released at its
    end, whatever the end. Given the run, refuses (ValueError) before it starts too many
    ranks for its mesh (check_run). Outside MPI: nothing."""
    global _active
    if not under_mpi():
        yield
        return
    comm = _comm()
    try:
        if case is not None and sp is not None:
            check_run(case, cp, sp, comm.Get_size())
        _active = Decomposed(comm)
        yield
    finally:
        _active = None
        if comm.Get_size() > 1:
            with process.deferred():
                _bcast(comm, "exit")

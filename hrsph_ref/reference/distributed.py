"""The spectral reference on MPI ranks: pencil-decomposed transforms (mpi4py-fft's pencils).

Under ``mpirun -np N python -m hrsph_ref reference CASE ...`` rank 0 runs the reference's run
loop unchanged (options, checks, locks, checkpoints, records, files: run.py) and every rank,
rank 0 included, holds one pencil of the spectral state and does its share of the transforms.
Rank 0 drives the others by broadcast commands (``serve`` is their loop). The state and the
velocity are gathered to rank 0 after each step, so the records, the time step and the files
are the serial code's on the same arrays, and a checkpoint is the serial one: a run resumes
on any rank count, serial included. Energy, enstrophy and the divergence are sums or maxima
over the pencils (allreduce).

The transforms are scipy's 1-D transforms along the axis a pencil holds whole, the pencil
transposes mpi4py-fft's (``Pencil.transfer``: one Alltoallw per pair of axes): so the octant's
sine axes keep their wavenumber shift and the 2/3 truncation local, as in mirror.py, and the
arithmetic is the serial code's up to the order of the axes (round-off).

mpi4py is imported only under an MPI launcher (its environment), so that a serial run needs
neither mpi4py nor an MPI library.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
from collections.abc import Callable, Iterator
from types import SimpleNamespace
from typing import Any

import numpy as np
import scipy.fft

from outdirs import interrupts

from .. import process
from . import mirror as mr
from . import spectral as sp

# Set by the launchers for each rank: Open MPI's mpirun, PMI(x) of srun and MPICH.
LAUNCHER_VARS = ("OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE")

Axis1D = Callable[[np.ndarray, int], np.ndarray]


def under_mpi() -> bool:
    """True when an MPI launcher started this process (even on one rank)."""
    return any(v in os.environ for v in LAUNCHER_VARS)


def _comm() -> Any:
    try:
        from mpi4py import MPI  # here only: a serial run does not need it
    except ImportError as err:
        found = next(v for v in LAUNCHER_VARS if v in os.environ)
        raise ValueError(f"this process runs under an MPI launcher ({found} is set) but "
                         f"mpi4py is not installed: pip install -e '.[mpi]'") from err
    return MPI.COMM_WORLD


def worker() -> bool:
    """A rank other than 0 under an MPI launcher."""
    return under_mpi() and _comm().Get_rank() > 0


# ---------------------------------------------------------------------------------------------
# Pencil transforms


def _pencil_chain(comm: Any, shapes: list[tuple[int, ...]], dtypes: list[Any]) -> tuple:
    """Pencils and transposes for transforms along the last axis first, the first last.

    shapes[s] is the global shape after s axes are transformed, dtypes[s] its element type.
    Returns (pencils aligned before each axis's transform, pencils after it, transfers from
    the pencil after axis a's transform to the one before axis a-1's)."""
    from mpi4py_fft.pencil import Pencil, Subcomm

    d = len(shapes[0])
    sub = Subcomm(comm, [0] * (d - 1) + [1])  # the last axis whole: the physical pencil
    before, after, transfers = [], [], []
    pen = Pencil(sub, shapes[0], d - 1)
    for s, ax in enumerate(range(d - 1, -1, -1)):
        if s > 0:
            nxt = pen.pencil(ax)
            transfers.append(pen.transfer(nxt, dtypes[s]))
            pen = nxt
        before.append(pen)
        pen = Pencil(list(pen.subcomm), shapes[s + 1], ax)
        after.append(pen)
    return before, after, transfers


def _block(p: Any) -> tuple[slice, ...]:
    return tuple(slice(s, s + n) for s, n in zip(p.substart, p.subshape, strict=True))


class PencilFFT:
    """Separable transforms of a d-dimensional field on the ranks of ``comm``.

    Physical fields are the pencil ``physical`` (the last axis whole), spectral ones the pencil
    ``spectral`` (the first axis whole). ``forward(f, fw)`` applies fw[ax] along each axis ax
    (the last first); ``backward(a, bw)`` applies bw[ax] (the first first)."""

    def __init__(self, comm: Any, shapes: list[tuple[int, ...]], dtypes: list[Any]) -> None:
        self.dtypes = [np.dtype(t) for t in dtypes]
        self.before, self.after, self.transfers = _pencil_chain(comm, shapes, self.dtypes)
        self.physical, self.spectral = self.before[0], self.after[-1]
        self.d = len(shapes[0])

    def forward(self, f: np.ndarray, fw: list[Axis1D]) -> np.ndarray:
        a = f
        for s, ax in enumerate(range(self.d - 1, -1, -1)):
            if s > 0:
                b = np.empty(self.before[s].subshape, dtype=self.dtypes[s])
                self.transfers[s - 1].forward(np.ascontiguousarray(a, self.dtypes[s]), b)
                a = b
            a = fw[ax](a, ax)
        return a

    def backward(self, a: np.ndarray, bw: list[Axis1D]) -> np.ndarray:
        f = a
        for s in range(self.d - 1, -1, -1):
            ax = self.d - 1 - s
            f = np.ascontiguousarray(bw[ax](f, ax), self.dtypes[s])
            if s > 0:
                b = np.empty(self.after[s - 1].subshape, dtype=self.dtypes[s])
                self.transfers[s - 1].backward(f, b)
                f = b
        return f

    def transposed_bytes(self) -> int:
        """Bytes this rank sends to other ranks in one transform (either way) of one field."""
        from mpi4py_fft.pencil import _blockdist

        total = 0
        for t in self.transfers:
            p, r = t.comm.Get_size(), t.comm.Get_rank()
            whole = int(np.prod(t.subshapeA)) * t.dtype.itemsize
            # the block holds axis A whole; the part of it this rank holds in B stays here
            kept = whole // t.subshapeA[t.axisA] * _blockdist(t.shape[t.axisA], p, r)[0]
            total += whole - kept
        return total


def _local(vectors: list[np.ndarray], p: Any) -> list[np.ndarray]:
    """The pencil's part of per-axis wavenumber vectors, broadcastable (sparse meshgrid)."""
    parts = [v[s:s + n] for v, s, n in zip(vectors, p.substart, p.subshape, strict=True)]
    return np.meshgrid(*parts, indexing="ij", sparse=True)


# ---------------------------------------------------------------------------------------------
# Every rank's numerics on its pencil (the same arithmetic as spectral.py and mirror.py)


class PeriodicPencils:
    """spectral.py's Fourier-Galerkin method on pencils; state: the pencil of the
    half-spectrum (dim, ...)."""

    def __init__(self, comm: Any, dim: int, n: int, length: float, nu: float) -> None:
        self.comm, self.dim, self.n, self.nu = comm, dim, n, nu
        shapes = [(n,) * dim]
        for ax in range(dim - 1, -1, -1):
            s = list(shapes[-1])
            s[ax] = n // 2 + 1 if ax == dim - 1 else n
            shapes.append(tuple(s))
        self.fft = PencilFFT(comm, shapes, [float] + [complex] * dim)
        k0 = 2.0 * math.pi / length
        vec = [np.fft.fftfreq(n, 1.0 / n) * k0] * (dim - 1) + [np.fft.rfftfreq(n, 1.0 / n) * k0]
        self.k = _local(vec, self.fft.spectral)
        self.k2 = sum(ki * ki for ki in self.k)
        keep = np.ones(self.k2.shape, dtype=bool)
        for ki in self.k:
            keep &= np.abs(ki) / k0 < n / 3.0
        self.mask = keep
        half = np.full(n // 2 + 1, 2.0)
        half[0] = half[-1] = 1.0  # n even: the Nyquist column counts once
        w = [np.ones(n)] * (dim - 1) + [half]
        self.weights = math.prod(_local(w, self.fft.spectral))
        self.fw = [lambda a, ax: scipy.fft.fft(a, axis=ax)] * (dim - 1) + [
            lambda a, ax: scipy.fft.rfft(a, axis=ax)]
        self.bw = [lambda a, ax: scipy.fft.ifft(a, axis=ax)] * (dim - 1) + [
            lambda a, ax: scipy.fft.irfft(a, n=n, axis=ax)]

    def state_block(self) -> tuple[slice, ...]:
        return (slice(None), *_block(self.fft.spectral))

    def physical_block(self) -> tuple[slice, ...]:
        return (slice(None), *_block(self.fft.physical))

    def to_spectral(self, f: np.ndarray) -> np.ndarray:
        return np.stack([self.fft.forward(fi, self.fw) for fi in f])

    def to_physical(self, a: np.ndarray) -> np.ndarray:
        return np.stack([self.fft.backward(ai, self.bw) for ai in a])

    def nonlinear(self, uh: np.ndarray) -> np.ndarray:
        u = self.to_physical(uh)
        w = self.to_physical(sp.vorticity_hat(uh, self.k))
        if self.dim == 2:
            c = np.stack([u[1] * w[0], -u[0] * w[0]])
        else:
            c = np.stack([u[1] * w[2] - u[2] * w[1],
                          u[2] * w[0] - u[0] * w[2],
                          u[0] * w[1] - u[1] * w[0]])
        return sp.project(self.to_spectral(c) * self.mask, self.k, self.k2)

    def step(self, uh: np.ndarray, dt: float) -> np.ndarray:
        return _ifrk4(uh, dt, self.nu, self.k2, self.nonlinear)

    def velocity(self, uh: np.ndarray) -> np.ndarray:
        return self.to_physical(uh)

    def _sum(self, x: float) -> float:
        from mpi4py import MPI

        return float(self.comm.allreduce(x, op=MPI.SUM))

    def _max(self, x: float) -> float:
        from mpi4py import MPI

        return float(self.comm.allreduce(x, op=MPI.MAX))

    def energy_mean(self, uh: np.ndarray) -> float:
        return 0.5 * self._sum(float(np.sum(self.weights * np.abs(uh) ** 2))) / self.n ** (
            2 * self.dim)

    def enstrophy_mean(self, uh: np.ndarray) -> float:
        return self.energy_mean(sp.vorticity_hat(uh, self.k))

    def divergence_max(self, uh: np.ndarray) -> float:
        dh = sum(1j * ki * ui for ki, ui in zip(self.k, uh, strict=True))
        return self._max(float(np.abs(self.fft.backward(dh, self.bw)).max(initial=0.0)))


class MirrorPencils(PeriodicPencils):
    """mirror.py's sine/cosine Galerkin method on pencils; state: the pencil of the kept
    amplitudes (3, kept, kept, kept)."""

    def __init__(self, comm: Any, dim: int, n: int, length: float, nu: float) -> None:
        self.comm, self.dim, self.n, self.nu = comm, 3, n, nu
        self.g = mr.MirrorGrid(n, length)
        m, kept = self.g.m, self.g.kept
        shapes = [(m, m, m), (m, m, kept), (m, kept, kept), (kept, kept, kept)]
        self.fft = PencilFFT(comm, shapes, [float] * 4)
        k0 = 2.0 * math.pi / length
        vec = [np.arange(kept) * k0] * 3
        self.k = _local(vec, self.fft.spectral)
        self.k2 = sum(ki * ki for ki in self.k)
        self.local = SimpleNamespace(k=self.k, k2=self.k2)  # what mirror.py's products read
        w1 = np.where(np.arange(kept) == 0, 1.0, 0.5)
        self.weights = math.prod(_local([w1] * 3, self.fft.spectral))
        self._w: dict[tuple, np.ndarray] = {}

    def _weights(self, parity: tuple[bool, bool, bool], forward: bool) -> np.ndarray:
        key = (parity, forward)
        if key not in self._w:
            w = [mr._axis_weights(self.g.kept, odd, self.g.m, forward) for odd in parity]
            self._w[key] = math.prod(_local(w, self.fft.spectral))
        return self._w[key]

    def _fw(self, parity: tuple[bool, bool, bool]) -> list[Axis1D]:
        kept = self.g.kept

        def axis(odd: bool) -> Axis1D:
            def f(a: np.ndarray, ax: int) -> np.ndarray:
                if odd:  # DST coefficient j is wavenumber j + 1; a sine has no wavenumber 0
                    y = scipy.fft.dst(a, type=2, axis=ax)[mr._along(ax, slice(0, kept - 1))]
                    zero = np.zeros([1 if i == ax else y.shape[i] for i in range(3)])
                    return np.concatenate([zero, y], axis=ax)
                return scipy.fft.dct(a, type=2, axis=ax)[mr._along(ax, slice(0, kept))]
            return f

        return [axis(odd) for odd in parity]

    def _bw(self, parity: tuple[bool, bool, bool]) -> list[Axis1D]:
        m = self.g.m

        def axis(odd: bool) -> Axis1D:
            def f(a: np.ndarray, ax: int) -> np.ndarray:
                if odd:
                    return scipy.fft.dst(a[mr._along(ax, slice(1, None))], type=3, n=m, axis=ax)
                return scipy.fft.dct(a, type=3, n=m, axis=ax)
            return f

        return [axis(odd) for odd in parity]

    def amplitudes(self, f: np.ndarray, parity: tuple[bool, bool, bool]) -> np.ndarray:
        return self.fft.forward(f, self._fw(parity)) * self._weights(parity, True)

    def values(self, a: np.ndarray, parity: tuple[bool, bool, bool]) -> np.ndarray:
        return self.fft.backward(a * self._weights(parity, False), self._bw(parity))

    def nonlinear(self, c: np.ndarray) -> np.ndarray:
        u = self.velocity(c)
        wa = mr.vorticity(c, self.local)
        w = np.stack([self.values(wa[i], mr.VORTICITY[i]) for i in range(3)])
        prod = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        return mr.project(np.stack([self.amplitudes(prod[i], mr.VELOCITY[i]) for i in range(3)]),
                          self.local)

    def velocity(self, c: np.ndarray) -> np.ndarray:
        return np.stack([self.values(c[i], mr.VELOCITY[i]) for i in range(3)])

    def energy_mean(self, c: np.ndarray) -> float:
        return 0.5 * self._sum(float(np.sum(self.weights * c * c)))

    def enstrophy_mean(self, c: np.ndarray) -> float:
        return self.energy_mean(mr.vorticity(c, self.local))

    def divergence_max(self, c: np.ndarray) -> float:
        kc = self.k[0] * c[0] + self.k[1] * c[1] + self.k[2] * c[2]
        return self._max(float(np.abs(self.values(kc, mr.SCALAR)).max(initial=0.0)))


def _ifrk4(c: np.ndarray, dt: float, nu: float, k2: np.ndarray,
           n: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """spectral.ifrk4_step's Lawson RK4 with the nonlinear term n."""
    e1 = np.exp(-nu * k2 * dt)
    e2 = np.exp(-nu * k2 * dt / 2.0)
    a = n(c)
    b = n(e2 * (c + 0.5 * dt * a))
    cc = n(e2 * c + 0.5 * dt * b)
    d = n(e1 * c + dt * e2 * cc)
    return e1 * c + dt / 6.0 * (e1 * a + 2.0 * e2 * (b + cc) + d)


KINDS = {"none": PeriodicPencils, "mirror": MirrorPencils}


# ---------------------------------------------------------------------------------------------
# Rank 0's numerics (run.py's interface) and the other ranks' loop


def _gather(comm: Any, block: tuple[slice, ...], local: np.ndarray,
            shape: tuple[int, ...]) -> np.ndarray | None:
    """The whole array on rank 0 from every rank's block (None elsewhere)."""
    parts = comm.gather((block, local), root=0)
    if parts is None:
        return None
    full = np.empty(shape, dtype=local.dtype)
    for b, x in parts:
        full[b] = x
    return full


class _Engine:
    """One rank's pencils and state, and what a command does with them (on every rank)."""

    def __init__(self, comm: Any, kind: str, dim: int, n: int, length: float,
                 nu: float) -> None:
        self.comm = comm
        self.p = KINDS[kind](comm, dim, n, length, nu)
        self.state: np.ndarray | None = None

    def run(self, cmd: str, arg: Any) -> Any:
        p = self.p
        if cmd == "load":  # rank 0's whole state, each rank sent its own block only
            blocks = self.comm.gather(p.state_block(), root=0)
            parts = None if blocks is None else [np.ascontiguousarray(arg[b]) for b in blocks]
            self.state = self.comm.scatter(parts, root=0)
            return None
        assert self.state is not None
        if cmd == "step":
            self.state = p.step(self.state, arg)
            return _gather(self.comm, p.state_block(), self.state, arg_shape(self, "state"))
        if cmd == "velocity":
            return _gather(self.comm, p.physical_block(), p.velocity(self.state),
                           arg_shape(self, "physical"))
        if cmd == "energy":
            return p.energy_mean(self.state)
        if cmd == "enstrophy":
            return p.enstrophy_mean(self.state)
        if cmd == "divergence":
            return p.divergence_max(self.state)
        raise ValueError(f"unknown command {cmd!r}")


def arg_shape(e: _Engine, which: str) -> tuple[int, ...]:
    pen = e.p.fft.spectral if which == "state" else e.p.fft.physical
    return (e.p.dim, *pen.shape)


def _bcast_command(comm: Any, cmd: str, arg: Any = None) -> None:
    comm.bcast((cmd, arg), root=0)


class Distributed:
    """Rank 0's numerics with the interface of run.py's serial ones: the set-up (``start``) is
    the serial object's, the rest is done on every rank's pencils."""

    def __init__(self, serial: Any, kind: str) -> None:
        self.serial = serial
        self.comm = _comm()
        self.phys, self.grid, self.x = serial.phys, serial.grid, serial.x
        self.mass, self.shape = serial.mass, serial.shape
        ranks = self.comm.Get_size()
        self.name = f"{serial.name}, on {ranks} MPI rank{'s' * (ranks > 1)} (pencils)"
        phys = serial.phys
        args = (kind, phys.dim, phys.n, phys.length, phys.nu)
        with interrupts.deferred():  # the other ranks wait in the collective calls
            _bcast_command(self.comm, "init", args)
            self.engine = _Engine(self.comm, *args)
        self._current: np.ndarray | None = None

    def _call(self, cmd: str, state: np.ndarray, arg: Any = None) -> Any:
        with interrupts.deferred():  # the other ranks wait in the collective calls
            _busy.append(cmd)
            if state is not self._current:  # a new state (start, resume): scattered first
                _bcast_command(self.comm, "load")
                self.engine.run("load", state)
                self._current = state
            _bcast_command(self.comm, cmd, arg)
            out = self.engine.run(cmd, arg)
            _busy.pop()
            return out

    def start(self, u0: np.ndarray) -> np.ndarray:
        return self.serial.start(u0)

    def step(self, uh: np.ndarray, dt: float) -> np.ndarray:
        new = self._call("step", uh, dt)
        self._current = new
        return new

    def velocity(self, uh: np.ndarray) -> np.ndarray:
        return self._call("velocity", uh)

    def energy_mean(self, uh: np.ndarray) -> float:
        return self._call("energy", uh)

    def enstrophy_mean(self, uh: np.ndarray) -> float:
        return self._call("enstrophy", uh)

    def divergence_max(self, uh: np.ndarray) -> float:
        return self._call("divergence", uh)


def wrap(serial: Any, kind: str) -> Any:
    """run.py's numerics: the serial object, or on rank 0 under MPI the distributed one."""
    return Distributed(serial, kind) if under_mpi() else serial


def serve() -> int:
    """The loop of a rank other than 0: rank 0's commands until it ends (exit code 0).

    A stop signal is rank 0's to handle (it writes the checkpoint and the summary, which
    needs these ranks), so it is ignored here."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    comm = _comm()
    engine: _Engine | None = None
    try:
        while True:
            cmd, arg = comm.bcast(None, root=0)
            if cmd == "exit":
                return 0
            if cmd == "init":
                engine = _Engine(comm, *arg)
            else:
                assert engine is not None
                engine.run(cmd, arg)
    except Exception:  # a rank that failed would leave the others waiting: end them all
        import traceback

        traceback.print_exc()
        comm.Abort(1)
        return 1


# The command rank 0 is in the middle of: an error there leaves the others inside a collective
# call, where only MPI_Abort reaches them.
_busy: list[str] = []


@contextlib.contextmanager
def session() -> Iterator[None]:
    """Rank 0's run: the other ranks are released at its end, whatever the end."""
    try:
        yield
    finally:
        if under_mpi() and _comm().Get_size() > 1:
            if _busy:
                import traceback

                traceback.print_exc()
                _comm().Abort(1)
            with process.deferred():
                _bcast_command(_comm(), "exit")

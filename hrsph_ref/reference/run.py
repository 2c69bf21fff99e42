"""Run a hrSPH case with the pseudo-spectral reference; the same files as `run` writes.

The case supplies its initial particles on the mesh nodes (their velocity is the initial
field), its recorded columns, measures and files; only the flow solver differs. The reference
is incompressible: density is rho0 everywhere and the case's initial pressure is not used.
Columns named ``enstrophy`` are replaced by the spectral value (the case's own is from central
differences, a second-order approximation of it).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.fft

from outdirs import interrupts

from .. import output, process, rundir
from ..cases.base import Case, Snapshot, run_verdict
from ..params import MIN_N, check_positive, check_range
from ..progress import bar as progress_bar
from ..resources import check_memory
from . import distributed
from . import mirror as mr
from . import spectral as sp

MAX_CFL = 0.9
SYMMETRIES = ("none", "mirror")


@dataclass
class ReferenceParams:
    """Numerics of the spectral reference (command-line options of `reference`)."""

    cfl: float = field(default=0.5, metadata={
        "help": f"advective number dt sum_i max|u_i| / h, in (0, {MAX_CFL}]"})
    dt: float | None = field(default=None, metadata={
        "help": "force a fixed time step (refused above the advective limit)"})
    record_every: int = field(default=1, metadata={
        "help": "record the case's columns every this many steps (>= 1)"})
    symmetry: str = field(default="none", metadata={
        "help": "none, or mirror: solve in one octant, an eighth of the work, for a case "
        "with the Taylor-Green mirror symmetry (taylor-green-3d); the same result (to "
        "round-off at a fixed --dt)"})

    def __post_init__(self) -> None:
        check_range("cfl", self.cfl, 0.0, MAX_CFL)
        check_positive("dt", self.dt)
        if (isinstance(self.record_every, bool) or not isinstance(self.record_every, int)
                or self.record_every < 1):
            raise ValueError(f"record_every = {self.record_every!r} is out of range: an "
                             "integer >= 1")
        if self.symmetry not in SYMMETRIES:
            raise ValueError(f"symmetry = {self.symmetry!r} is out of range: allowed "
                             f"{', '.join(SYMMETRIES)}")


class _Periodic:
    """The full box's numerics (spectral.py); state: the half-spectrum of the velocity."""

    name = "pseudo-spectral (Fourier-Galerkin, 2/3 dealiasing, integrating-factor RK4)"

    def __init__(self, phys: Any, x: np.ndarray) -> None:
        self.phys, self.grid = phys, sp.Grid(phys.dim, phys.n, phys.length)
        self.k, self.k2, self.mask = self.grid.k(), self.grid.k2(), self.grid.dealias_mask()
        self.x = x
        self.mass = np.full(phys.particles, phys.rho0 * phys.h**phys.dim)
        self.shape = phys.shape

    def start(self, u0: np.ndarray) -> np.ndarray:
        # Truncated to the dealiased modes from the start, so that the products of the kept
        # modes are exact (Galerkin); the projection removes any divergence of the field.
        uh = sp.forward(u0.reshape((self.phys.dim, *self.phys.shape)), self.phys.dim)
        return sp.project(uh * self.mask, self.k, self.k2)

    def step(self, uh: np.ndarray, dt: float) -> np.ndarray:
        return sp.ifrk4_step(uh, dt, self.phys.nu, self.grid, self.k, self.k2, self.mask)

    def velocity(self, uh: np.ndarray) -> np.ndarray:
        return sp.inverse(uh, self.grid)

    def energy_mean(self, uh: np.ndarray) -> float:
        return sp.kinetic_energy_mean(uh, self.grid)

    def enstrophy_mean(self, uh: np.ndarray) -> float:
        return sp.enstrophy_mean(uh, self.grid)

    def divergence_max(self, uh: np.ndarray) -> float:
        return sp.divergence_max(uh, self.grid)


class _Mirror:
    """One octant's numerics (mirror.py); state: the sine/cosine amplitudes. The records see
    the octant's points, each with the mass of its eight mirror images, so that the case's
    volume sums are the box's."""

    name = ("pseudo-spectral in one octant (sine/cosine Galerkin of the Taylor-Green mirror "
            "symmetry, 2/3 dealiasing, integrating-factor RK4)")

    def __init__(self, phys: Any, x: np.ndarray) -> None:
        self.phys, self.grid = phys, mr.MirrorGrid(phys.n, phys.length)
        self.x = self.grid.points().reshape(3, -1)
        self.mass = np.full(self.grid.m**3, 8.0 * phys.rho0 * phys.h**3)
        self.shape = (self.grid.m,) * 3

    def start(self, u0: np.ndarray) -> np.ndarray:
        c, off = mr.from_periodic(u0.reshape((3, *self.phys.shape)), self.grid)
        if off > 1e-10:
            raise ValueError(f"symmetry = 'mirror': the initial field is not mirror-symmetric "
                             f"(it differs from the symmetric field unfolded from its octant by "
                             f"{off:.2g} of max |u|); use symmetry none")
        return c

    def step(self, c: np.ndarray, dt: float) -> np.ndarray:
        return mr.ifrk4_step(c, dt, self.phys.nu, self.grid)

    def velocity(self, c: np.ndarray) -> np.ndarray:
        return mr.velocity(c, self.grid)

    def energy_mean(self, c: np.ndarray) -> float:
        return mr.kinetic_energy_mean(c, self.grid)

    def enstrophy_mean(self, c: np.ndarray) -> float:
        return mr.enstrophy_mean(c, self.grid)

    def divergence_max(self, c: np.ndarray) -> float:
        return mr.divergence_max(c, self.grid)


def _params(cp: Any, rp: ReferenceParams) -> dict[str, Any]:
    return {"case": dataclasses.asdict(cp), "reference": dataclasses.asdict(rp)}


def _check_resume(path: Path, case: Case, cp: Any, rp: ReferenceParams) -> None:
    """Refuse a checkpoint that is not this reference run's (its header alone is read)."""
    if not path.exists():
        raise ValueError(f"resume: there is no checkpoint {path}")
    meta = output.load_meta(path)
    if meta.get("solver") != "pseudo-spectral":
        raise ValueError(f"resume: {path} is a particle run's checkpoint, not a spectral "
                         f"reference's: continue it with `python -m hrsph_ref run "
                         f"{meta.get('case', 'CASE')} --resume --out {path.parent}`")
    if meta.get("case") != case.name:
        raise ValueError(f"resume: {path} is not a spectral checkpoint of case {case.name!r}")
    diff = output.first_difference(meta["parameters"], _params(cp, rp))
    if diff:
        raise ValueError(f"resume: {diff}; a resumed reference changes nothing")


def _load_resume(path: Path, case: Case, cp: Any, rp: ReferenceParams) -> tuple[dict, dict]:
    """The checkpoint of an interrupted reference run, if it is this run's."""
    _check_resume(path, case, cp, rp)
    arrays, meta = output.load_checkpoint(path)
    if "uh" not in arrays:
        raise ValueError(f"resume: {path} is not a spectral checkpoint of case {case.name!r}")
    return arrays, meta


def run_reference(case: Case, cp: Any, rp: ReferenceParams, out: Path | str,
                  progress: bool = True, resume: bool = False,
                  checkpoint_every: float = 300.0, force: bool = False) -> dict[str, Any]:
    """Integrate the case's initial field to its end time; returns summary.json's content.

    Every checkpoint_every wall seconds the spectral state (uh, t, step, the recorded
    columns) goes to checkpoint.npz, so a run killed part-way loses at most that much; with
    resume it continues from there, with the same parameters. ``out``, ``force``, the lock,
    signals and a failed write as in solver.run."""
    check_positive("checkpoint_every", checkpoint_every)
    if getattr(case, "penalty", None) is not None:
        raise ValueError(f"case = {case.name!r} has penalised solids; the spectral reference "
                         "is for fully periodic flows without solids")
    phys = case.physics(cp)
    if phys.n % 2:
        raise ValueError(f"n = {phys.n} is out of range: the reference needs an even n")
    if rp.symmetry == "mirror" and not case.mirror_symmetric:
        raise ValueError(f"symmetry = 'mirror' is out of range for case {case.name!r}: its "
                         "flow has no mirror symmetry (allowed: none)")
    check_memory(phys.n, phys.dim, MIN_N)
    t_end = case.t_end(cp)
    out = rundir.check(out, resume, force)
    if resume:  # before the initial field: a wrong checkpoint is refused at once
        _check_resume(out / output.CHECKPOINT, case, cp, rp)
    # Set-up and final writes keep a signal for later; the step loop is where it stops.
    with process.deferred(), rundir.locked(out):
        return _integrate(case, cp, rp, phys, t_end, out, progress, resume, checkpoint_every,
                          force)


def _write_failure(err: OSError) -> str:
    where = f" {err.filename}" if err.filename else ""
    return f"cannot write{where}: {err.strerror or err}"


def _integrate(case: Case, cp: Any, rp: ReferenceParams, phys: Any, t_end: float, out: Path,
               progress: bool, resume: bool, checkpoint_every: float, force: bool
               ) -> dict[str, Any]:
    x, u0, _ = case.initial(cp, phys)
    num = distributed.wrap((_Mirror if rp.symmetry == "mirror" else _Periodic)(phys, x),
                           rp.symmetry)  # under mpirun: every rank's pencils
    uh = num.start(u0)
    truncated = 1.0 - num.energy_mean(uh) / max(
        0.5 * float(np.mean(np.sum(u0 * u0, axis=0))), 1e-300)
    del x, u0  # the full box's particles: 0.4 GB each at 256^3, not needed by the octant
    m, x = num.mass, num.x
    rho = np.full(num.shape, phys.rho0)
    u = num.velocity(uh)
    if rp.dt is not None and rp.dt > sp.stable_dt(u, num.grid, MAX_CFL):
        raise ValueError(f"dt = {rp.dt:.6g} is above the stable limit: allowed (0, "
                         f"{sp.stable_dt(u, num.grid, MAX_CFL):.6g}] (advective limit)")
    if not resume:
        out = rundir.fresh(out, force)

    history: dict[str, list] = {}

    def record(t: float, step: int, dt: float, u: np.ndarray) -> dict[str, Any]:
        snap = Snapshot(t, x, u.reshape(phys.dim, -1), m, u, rho)
        row: dict[str, Any] = {"t": t, "step": step, "dt": dt,
                               "kinetic_energy": num.energy_mean(uh) * phys.volume}
        row.update(case.record(cp, phys, snap))
        if "enstrophy" in row:
            row["enstrophy"] = num.enstrophy_mean(uh)
        with interrupts.deferred():  # whole or not at all: the columns stay of equal length
            n0 = len(history.get("t", []))
            for key, v in row.items():
                history.setdefault(key, [math.nan] * n0).append(v)
        return row

    t, step, status, reason = 0.0, 0, "completed", ""
    dts: list[float] = []
    wall_before = 0.0
    if resume:
        arrays, meta = _load_resume(out / output.CHECKPOINT, case, cp, rp)
        uh = arrays["uh"]
        u = num.velocity(uh)
        history = {k.split("/", 1)[1]: list(v.tolist()) for k, v in arrays.items()
                   if k.startswith("history/")}
        dts = list(arrays["dts"].tolist())
        t, step, wall_before = meta["t"], meta["step"], meta["wall_seconds"]
        e_min = meta["e_min"]
    else:
        record(0.0, 0, math.nan, u)
        e_min = history["kinetic_energy"][0]
    rundir.write_running(out, case.name, _params(cp, rp), t, t_end)

    def checkpoint(wall: float) -> None:
        cols = {f"history/{key}": np.asarray(v) for key, v in history.items()}
        output.save_checkpoint(out / output.CHECKPOINT,
                               {"u": u, "uh": uh, "dts": np.asarray(dts, dtype=float), **cols},
                               {"case": case.name, "solver": "pseudo-spectral", "t": t,
                                "step": step, "wall_seconds": wall, "e_min": e_min,
                                "parameters": _params(cp, rp)})

    start = time.perf_counter()
    last_ckpt = start
    bar = progress_bar(t_end, t, case.name + " (spectral)", progress)
    try:
        with process.interruptible():
            while t < t_end * (1.0 - 1e-12):
                dt = rp.dt if rp.dt is not None else sp.stable_dt(u, num.grid, rp.cfl)
                dt = min(dt, t_end - t)
                uh = num.step(uh, dt)
                t, step = t + dt, step + 1
                dts.append(dt)
                u = num.velocity(uh)
                if not np.isfinite(u).all():
                    raise FloatingPointError("NaN or infinite velocity")
                bar.update(dt)
                if step % rp.record_every == 0 or t >= t_end * (1.0 - 1e-12):
                    row = record(t, step, dt, u)
                    lim = case.energy_rise_limit
                    if lim is not None and row["kinetic_energy"] > e_min * (1.0 + lim):
                        raise FloatingPointError(
                            f"kinetic energy grew to {row['kinetic_energy'] / e_min:.3f} times its "
                            f"minimum so far (allowed {1 + lim:g})")
                    e_min = min(e_min, row["kinetic_energy"])
                if time.perf_counter() - last_ckpt > checkpoint_every:
                    checkpoint(wall_before + time.perf_counter() - start)
                    last_ckpt = time.perf_counter()
    except FloatingPointError as err:
        status, reason = "unstable", str(err)
    except KeyboardInterrupt as err:
        status, reason = "interrupted", process.reason(err)
    except OSError as err:  # a checkpoint could not be written (a full disk)
        status, reason = "failed", _write_failure(err)
    finally:
        bar.close()
    wall = wall_before + time.perf_counter() - start
    cols = {key: np.asarray(v) for key, v in history.items()}
    if status != "failed":  # else keep the last good checkpoint
        try:
            checkpoint(wall)
        except OSError as err:
            status, reason = "failed", _write_failure(err)
    summary: dict[str, Any] = {
        "tool": rundir.TOOL,
        "case": case.name,
        "solver": num.name,
        "status": status,
        "reason": reason,
        "parameters": _params(cp, rp),
        "dim": phys.dim,
        "mesh": list(phys.shape),
        "kept_modes_per_axis": int(2 * math.ceil(phys.n / 3.0) - 1),
        "initial_energy_truncated": truncated,
        "nu": phys.nu,
        "t_end": t_end,
        "t": t,
        "steps": step,
        "wall_seconds": wall,
        "threads": scipy.fft.get_workers(),  # FFT workers of this invocation
        "dt_min": min(dts) if dts else None,
        "dt_max": max(dts) if dts else None,
        "divergence_max_end": num.divergence_max(uh),
    }
    summary.update(case.measures(cp, phys, cols))
    if (v := run_verdict(case, summary)) is not None:
        summary["verdict"] = v
    common = ["t", "step", "dt", "kinetic_energy"]
    try:
        output.write_csv(out / "timeseries.csv", cols,
                         common + [c for c in cols if c not in common])
        snap = Snapshot(t, x, u.reshape(phys.dim, -1), m, u, rho)
        summary["files"] = ["summary.json", "timeseries.csv", output.CHECKPOINT] + case.write(
            cp, phys, cols, snap, out)
        output.write_json(out / output.SUMMARY, summary)
    except OSError as err:
        # the small summary may still fit where the series did not: it says what happened
        summary.update(status="failed", reason=_write_failure(err), files=[])
        with contextlib.suppress(OSError):
            output.write_json(out / output.SUMMARY, summary)
        raise
    return summary

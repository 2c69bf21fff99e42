"""The hrSPH step and the step loop: time-step choice, stability checks,
checkpoints, progress, and the run directory's files.

One stage: particle to mesh (mass, impulse), mesh velocity, density and pressure, the mesh
acceleration, mesh to particle, and the integrator's update of positions and velocities.
After the step the particles are remeshed with M'4 (every step by default). A penalised
case's solids (hrsph_ref/penalisation.py) are terms of the same stage and step: the explicit
penalty, the body force and the porosity factor's mass rate in the stage, the exact penalty
as half steps around it (Strang splitting).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from outdirs import interrupts

from . import diagnostics, output, penalisation, process, rundir
from . import operators as op
from . import timestep as ts
from .cases.base import Case, Snapshot, run_verdict
from .equations import acceleration, pressure, smagorinsky_viscosity, strain_rate
from .filters import remesh_strength
from .integrators import get_integrator
from .interpolation import kernel_threads, node_positions, p2m, remesh
from .parallel import session as parallel_session
from .params import MIN_N, Physics, SolverParams
from .penalisation import Penalty
from .progress import bar as progress_bar
from .resources import check_memory
from .state import Instability, State

Array = NDArray[np.float64]
# Parameters a resumed run may change; everything else must match the checkpoint.
RESUMABLE_CHANGES = frozenset({"t_end", "checkpoint_every", "backend"})


# ----------------------------------------------------------------------------- one step


def mesh_fields(state: State, phys: Physics, sp: SolverParams) -> tuple[Array, Array]:
    """Mesh mass (shape) and velocity (d, *shape) of the particles."""
    if state.since_remesh == 0:
        # On the nodes M'4 is the identity (W(0) = 1, W(1) = W(2) = 0): no interpolation.
        return state.m.reshape(phys.shape), state.u.reshape((phys.dim, *phys.shape))
    q = np.concatenate([state.m[None], state.m[None] * state.u])
    mesh = p2m(state.x, q, phys.shape, phys.h, sp.kernel, sp.backend)
    return mesh[0], mesh[1:] / mesh[0]


def stage_rhs(phys: Physics, sp: SolverParams, m: Array, on_nodes: bool = False,
              pen: Penalty | None = None):
    """The right-hand side of the integrator: d(x, u)/dt for particles of masses m, or with
    ``pen`` d(x, u, m)/dt (the masses in the integrated state; m unused), the body force,
    the porosity factor's mass rate and the explicit penalty added (penalisation.
    mesh_rhs_fields, particle_rhs); the exact penalty is split off, in advance.

    ``on_nodes``: the first call is at the start of the step and the particles sit on the
    nodes, where both interpolations are the identity (every RK3 scheme here evaluates its
    first stage at the initial state); skipping them saves a quarter of the work.
    """
    h, dim, shape = phys.h, phys.dim, phys.shape
    cell = h**dim
    calls = [0]

    def rhs(t: float, y: list[Array]) -> list[Array]:
        x, u = y[:2]
        mp = m if pen is None else y[2]
        identity = on_nodes and calls[0] == 0
        calls[0] += 1
        q = np.concatenate([mp[None], mp[None] * u])
        if identity:
            mesh = q.reshape((dim + 1, *shape))
        else:
            mesh = p2m(x, q, shape, h, sp.kernel, sp.backend)
        mass = mesh[0]
        mmin = float(mass.min())
        if not math.isfinite(mmin):
            raise Instability("NaN or infinite mass on the mesh")
        if mmin <= 0.0:
            raise Instability(f"density went negative on the mesh (min mass {mmin:.3g})")
        rho = mass / cell
        um = mesh[1:] / mass
        # (the largest nu_t is not needed here: step_limits computes it for the time step)
        a, _ = acceleration(
            rho, um, pressure(rho, phys.c, phys.rho0, phys.p0), h, phys.mu,
            sp.model, sp.cs, sp.backend, sp.fd_order,
        )
        fields = a if pen is None else penalisation.mesh_rhs_fields(pen, a, um, h, sp)
        f = penalisation.at_particles(None if identity else x, fields, h, sp)
        if pen is None:
            return [u, f]
        return [u, *penalisation.particle_rhs(f, u, mp, pen, dim, cell)]

    return rhs


def step_limits(
    state: State, phys: Physics, sp: SolverParams
) -> tuple[dict[str, float], dict[str, float], float]:
    """Safety and stability limits of the next step, and ||grad u||_inf."""
    if (slabs := parallel_session.active()) is not None:  # maxima over the ranks' slabs
        gnorm, nu_t = slabs.gradient_maxima(state, phys, sp)
        nu = phys.nu + nu_t
    else:
        _, um = mesh_fields(state, phys, sp)
        grad = op.velocity_gradient(um, phys.h, sp.fd_order)
        gnorm = ts.velocity_gradient_norm(grad)
        nu = phys.nu
        if sp.model == "smagorinsky":
            nu += float(smagorinsky_viscosity(strain_rate(grad), sp.cs, phys.h).max())
    safe = ts.limits(gnorm, phys.h, phys.c, nu, sp.cfl, sp.acoustic_cfl, sp.viscous_cfl,
                     phys.dim, sp.fd_order)
    stable = ts.stable_limits(gnorm, phys.h, phys.c, nu, phys.dim, sp.fd_order)
    return safe, stable, gnorm


def choose_dt(state: State, phys: Physics, sp: SolverParams,
              extra: dict[str, float] | None = None) -> tuple[float, str, float]:
    """(dt, binding limit, ||grad u||). A forced dt above a stable limit stops the run.
    ``extra``: more limits by name (the penalised case's porous-solid sound speed)."""
    safe, stable, gnorm = step_limits(state, phys, sp)
    if extra:
        safe, stable = {**safe, **extra}, {**stable, **extra}
    if not math.isfinite(gnorm):
        raise Instability("NaN or infinite velocity gradient")
    if sp.dt is not None:
        worst = min(stable, key=lambda k: stable[k] / sp.dt)
        if sp.dt > stable[worst]:
            raise Instability(
                f"CFL limit exceeded: forced dt = {sp.dt:.4g} > {worst} stability limit "
                f"{stable[worst]:.4g}"
            )
        dt, name = sp.dt, "forced"
    else:
        dt, name = ts.binding(safe)
    return dt, name, gnorm


def advance(
    state: State, phys: Physics, sp: SolverParams, dt: float, gnorm: float,
    filter_scale: float = 1.0, pen: Penalty | None = None,
) -> State:
    """One time step of the integrator, then remeshing if it is due.

    ``filter_scale`` < 1 for a step shortened to land on the end time: with
    ``filter_scaling = "step"`` the filter acts per remesh, so a short step gets a
    proportionally weaker one (else -dE/dt spikes there); the time scaling has it already.
    ``pen``: the solids of a penalised case. The exact scheme is Strang splitting, P(dt/2)
    before the integrator and P(dt/2) after the remeshing; the explicit one and the porosity
    factor are terms of stage_rhs, which then integrates the masses too. The momentum the
    penalty removed per unit time is left in ``pen.drag``.
    Under mpirun the ranks step their slabs of the mesh (hrsph_ref/parallel), each with its
    slab of the solids, and the drag is the sum over the ranks.
    """
    if (slabs := parallel_session.active()) is not None:
        return slabs.advance(state, phys, sp, dt, gnorm, filter_scale, pen)
    on_nodes = state.since_remesh == 0
    split = pen is not None and pen.scheme == "exact"
    u, m = state.u, state.m
    removed = np.zeros(phys.dim)
    if split:
        u, removed = penalisation.penalise(None if on_nodes else state.x, u, m, pen, phys,
                                           sp, 0.5 * dt)
    rhs = stage_rhs(phys, sp, m, on_nodes, pen)
    with np.errstate(all="ignore"):  # overflow shows up as NaN, checked below
        if pen is None:
            x, u = get_integrator(sp.integrator)([state.x, u], state.t, dt, rhs)
        else:
            x, u, m = get_integrator(sp.integrator)([state.x, u, m], state.t, dt, rhs)
    if pen is None:
        if not (np.isfinite(x).all() and np.isfinite(u).all()):
            raise Instability("NaN or infinite particle position or velocity")
    else:
        if not (np.isfinite(x).all() and np.isfinite(u).all() and np.isfinite(m).all()):
            raise Instability("NaN or infinite particle position, velocity or mass")
        if not m.min() > 0.0:
            raise Instability(f"a particle mass went negative (min {m.min():.3g})")
    strain = state.strain + dt * gnorm
    since = state.since_remesh + 1
    due = since >= sp.remesh_every or (
        sp.remesh_distortion is not None and strain >= sp.remesh_distortion
    )
    if due:
        x, m, u = remesh(x, m, u, phys.shape, phys.h, sp.backend,
                         filter_strength(sp, phys, dt * since, filter_scale),
                         sp.filter_order, sp.remesh_kernel)
        if not m.min() > 0.0:
            raise Instability(f"density went negative in remeshing (min mass {m.min():.3g})")
        strain, since = 0.0, 0
    if split:
        u, more = penalisation.penalise(None if since == 0 else x, u, m, pen, phys, sp,
                                        0.5 * dt)
        removed = removed + more
    if pen is not None:
        pen.drag = removed / dt
    return State(state.t + dt, state.step + 1, x, u, m, strain, since)


def filter_strength(sp: SolverParams, phys: Physics, interval: float,
                    filter_scale: float = 1.0) -> float:
    """The filter's strength at a remesh ``interval`` of simulated time after the last one
    (the steps since then times this step's dt: the steps of an interval are alike)."""
    return remesh_strength(sp.filter, interval, phys.h, phys.c, sp.filter_scaling,
                           filter_scale)


def snapshot(state: State, phys: Physics, sp: SolverParams) -> Snapshot:
    mass, um = mesh_fields(state, phys, sp)
    return Snapshot(state.t, state.x, state.u, state.m, um, mass / phys.h**phys.dim)


# ----------------------------------------------------------------------------- the run


@dataclass
class Run:
    """Everything the loop carries besides the particles."""

    history: dict[str, list] = field(default_factory=dict)
    binding: Counter = field(default_factory=Counter)
    wall_before: float = 0.0  # wall seconds of earlier (resumed) invocations
    steps_before: int = 0
    last_checkpoint_t: float | None = None
    remeshes: int = 0

    def record(self, row: dict[str, Any]) -> None:
        # whole or not at all: a signal between two appends left columns of unequal length
        with interrupts.deferred():
            n = len(next(iter(self.history.values()), []))
            for k, v in row.items():
                self.history.setdefault(k, [math.nan] * n).append(v)

    def columns(self) -> dict[str, Array]:
        return {k: np.asarray(v) for k, v in self.history.items()}


def _row(case: Case, cp: Any, phys: Physics, sp: SolverParams, state: State, dt: float,
         binding: str, pen: Penalty | None = None) -> dict[str, Any]:
    snap = snapshot(state, phys, sp)
    row: dict[str, Any] = {
        "t": state.t,
        "step": state.step,
        "dt": dt,
        "binding": binding,
        "mass": float(state.m.sum()),
        "kinetic_energy": diagnostics.kinetic_energy(state.m, state.u),
    }
    for a, mom in enumerate(diagnostics.momentum(state.m, state.u)):
        row[f"momentum_{'xyz'[a]}"] = mom
    if pen is not None:
        row.update(pen.record())
    row.update(case.record(cp, phys, snap))
    return row


def _params_dict(cp: Any, sp: SolverParams) -> dict[str, dict[str, Any]]:
    return {"case": dataclasses.asdict(cp), "solver": dataclasses.asdict(sp)}


def _checkpoint(out: Path, case: Case, cp: Any, sp: SolverParams, state: State, run: Run,
                wall: float) -> None:
    arrays = {"x": state.x, "u": state.u, "m": state.m}
    for k, v in run.history.items():
        arrays[f"history/{k}"] = np.asarray(v)
    meta = {
        "case": case.name,
        "parameters": _params_dict(cp, sp),
        "t": state.t,
        "step": state.step,
        "strain": state.strain,
        "since_remesh": state.since_remesh,
        "wall_seconds": wall,
        "binding": dict(run.binding),
        "remeshes": run.remeshes,
    }
    output.save_checkpoint(out / output.CHECKPOINT, arrays, meta)
    run.last_checkpoint_t = state.t


def stored_run(out: Path | str, case: Case) -> dict[str, Any]:
    """The header of the checkpoint in out, if it is a particle run's of this case;
    ValueError naming the checkpoint otherwise (missing, unreadable, another solver's)."""
    path = Path(out) / output.CHECKPOINT
    if not path.exists():
        raise ValueError(f"resume: there is no checkpoint {path}")
    meta = output.load_meta(path)
    if meta.get("solver") == "pseudo-spectral" or "solver" not in meta.get("parameters", {}):
        raise ValueError(f"resume: {path} is a spectral reference's checkpoint, not a particle "
                         f"run's: continue it with `python -m hrsph_ref reference "
                         f"{meta.get('case', 'CASE')} --resume --out {out}`")
    if meta.get("case") != case.name:
        raise ValueError(f"resume: the checkpoint {path} is of case {meta.get('case')!r}, not "
                         f"{case.name!r}")
    return meta


def _resume(out: Path, case: Case, cp: Any, sp: SolverParams, t_end: float
            ) -> tuple[State, Run]:
    stored_run(out, case)
    arrays, meta = output.load_checkpoint(out / output.CHECKPOINT)
    diff = output.first_difference(meta["parameters"], _params_dict(cp, sp),
                                   RESUMABLE_CHANGES)
    if diff:
        raise ValueError(f"resume: {diff}; only {', '.join(sorted(RESUMABLE_CHANGES))} may "
                         "change")
    if t_end < meta["t"] * (1.0 - 1e-12):
        raise ValueError(f"resume: t_end = {t_end:.6g} is before the checkpoint's t = "
                         f"{meta['t']:.6g}: allowed t_end >= {meta['t']:.6g}")
    state = State(meta["t"], meta["step"], arrays["x"], arrays["u"], arrays["m"],
                  meta["strain"], meta["since_remesh"])
    history = {k.split("/", 1)[1]: list(v.tolist()) for k, v in arrays.items()
               if k.startswith("history/")}
    run = Run(history, Counter(meta["binding"]), meta["wall_seconds"], meta["step"], meta["t"],
              meta["remeshes"])
    return state, run


def check_forced_dt(phys: Physics, sp: SolverParams, state: State) -> None:
    """Refuse, before any step, a forced dt above the stability limit of the initial state."""
    if sp.dt is None:
        return
    _, stable, _ = step_limits(state, phys, sp)
    dt_max, name = ts.binding(stable)
    if sp.dt > dt_max:
        raise ValueError(
            f"dt = {sp.dt:.6g} is above the stable limit: allowed (0, {dt_max:.6g}] "
            f"(binding: {name} limit)"
        )


def run(
    case: Case,
    cp: Any,
    sp: SolverParams,
    out: Path | str,
    resume: bool = False,
    progress: bool = True,
    force: bool = False,
) -> dict[str, Any]:
    """Run a case into directory ``out``; returns the summary (also in out/summary.json).

    Bad parameters, and an ``out`` the run may not write (rundir.check: an earlier run
    needs ``force`` to be replaced, ``resume`` to be continued; another live run holds its
    lock), raise ValueError or rundir.LockError before anything is written. An unstable run
    stops with ``status = "unstable"`` and its reason in the summary; the last good
    checkpoint stays. A run stopped by a signal (process.long_run) or Ctrl-C ends
    "interrupted" with a checkpoint of its last step; one that cannot write its files ends
    "failed", the last good checkpoint kept.
    """
    phys = case.physics(cp)
    sp.check_dimension(phys.dim)
    check_memory(phys.n, phys.dim, MIN_N)
    t_end = case.t_end(cp)
    out = rundir.check(out, resume, force)
    # Set-up and final writes keep a signal for later; the step loop is where it stops.
    with process.deferred(), rundir.locked(out):
        return _run(case, cp, sp, phys, t_end, out, resume, progress, force)


def _write_failure(err: OSError) -> str:
    where = f" {err.filename}" if err.filename else ""
    return f"cannot write{where}: {err.strerror or err}"


def _run(case: Case, cp: Any, sp: SolverParams, phys: Physics, t_end: float, out: Path,
         resume: bool, progress: bool, force: bool) -> dict[str, Any]:
    if resume:
        state, rn = _resume(out, case, cp, sp, t_end)
    else:
        x, u, m = case.initial(cp, phys)
        # A case may start its particles off the nodes: then they are not "just remeshed".
        off = not np.allclose(x, node_positions(phys.shape, phys.h), rtol=0, atol=1e-9 * phys.h)
        state, rn = State(0.0, 0, x, u, m, since_remesh=int(off)), Run()
    check_forced_dt(phys, sp, state)
    pen = case.penalty(cp, phys) if case.penalty is not None else None
    extra = pen.limits(phys, sp) if pen is not None else None
    if not resume:
        out = rundir.fresh(out, force)
    rundir.write_running(out, case.name, _params_dict(cp, sp), state.t, t_end)
    if not resume:
        rn.record(_row(case, cp, phys, sp, state, math.nan, "", pen))
        _checkpoint(out, case, cp, sp, state, rn, 0.0)

    status, reason = "completed", ""
    start = time.perf_counter()
    last_ckpt = start
    bar = progress_bar(t_end, state.t, case.name, progress)
    step0 = state.step
    next_ckpt_t = (math.floor(state.t / (0.1 * t_end) + 1e-9) + 1) * 0.1 * t_end
    e_min = float(np.nanmin(rn.history["kinetic_energy"]))  # running minimum
    try:
        with process.interruptible():
            while state.t < t_end * (1.0 - 1e-12):
                dt_full, name, gnorm = choose_dt(state, phys, sp, extra)
                if dt_full < 1e-9 * t_end:
                    raise Instability(f"time step collapsed to {dt_full:.3g} (binding: {name} "
                                      "limit)")
                dt = min(dt_full, t_end - state.t)
                state = advance(state, phys, sp, dt, gnorm, dt / dt_full, pen)
                rn.binding[name] += 1
                rn.remeshes += state.since_remesh == 0
                row = _row(case, cp, phys, sp, state, dt, name, pen)
                rn.record(row)
                bar.update(dt)
                if case.energy_rise_limit is not None:
                    if row["kinetic_energy"] > e_min * (1.0 + case.energy_rise_limit):
                        raise Instability(
                            f"kinetic energy grew to {row['kinetic_energy'] / e_min:.3f} times its "
                            f"minimum so far, in a flow without an energy source (allowed "
                            f"{1 + case.energy_rise_limit:g})"
                        )
                    e_min = min(e_min, row["kinetic_energy"])
                if (state.step - step0) % 20 == 0:
                    el = time.perf_counter() - start
                    bar.set_postfix_str(f"{(state.step - step0) / el:.0f} steps/s, dt={dt:.3g}",
                                        refresh=False)
                # Checkpoints every tenth of the run in simulated time and every
                # checkpoint_every wall seconds, so an unstable run keeps a recent good state.
                if (time.perf_counter() - last_ckpt > sp.checkpoint_every
                        or state.t >= next_ckpt_t):
                    _checkpoint(out, case, cp, sp, state, rn,
                                rn.wall_before + time.perf_counter() - start)
                    last_ckpt = time.perf_counter()
                    next_ckpt_t = (math.floor(state.t / (0.1 * t_end) + 1e-9) + 1) * 0.1 * t_end
    except Instability as err:
        status, reason = "unstable", err.reason
    except KeyboardInterrupt as err:
        status, reason = "interrupted", process.reason(err)
    except OSError as err:  # a checkpoint could not be written (a full disk)
        status, reason = "failed", _write_failure(err)
    finally:
        bar.close()
    wall = time.perf_counter() - start
    if status not in ("unstable", "failed"):  # else keep the last good checkpoint
        try:
            _checkpoint(out, case, cp, sp, state, rn, rn.wall_before + wall)
        except OSError as err:
            status, reason = "failed", _write_failure(err)

    cols = rn.columns()
    steps_now = state.step - step0
    summary: dict[str, Any] = {
        "tool": rundir.TOOL,
        "case": case.name,
        "status": status,
        "reason": reason,
        "parameters": _params_dict(cp, sp),
        "dim": phys.dim,
        "particles": phys.particles,
        "mesh": list(phys.shape),
        "h": phys.h,
        "speed_of_sound": phys.c,
        "nu": phys.nu,
        "t_end": t_end,
        "t": state.t,
        "steps": state.step,
        "wall_seconds": rn.wall_before + wall,
        "wall_seconds_this_invocation": wall,
        "particle_steps_per_second": phys.particles * steps_now / wall if steps_now else None,
        # the kernels' threads in this invocation (not a parameter; small runs stay serial)
        "threads": kernel_threads(phys.particles),
        "binding_limit": rn.binding.most_common(1)[0][0] if rn.binding else None,
        "binding_counts": dict(rn.binding),
        "dt_min": float(np.nanmin(cols["dt"])) if state.step else None,
        "dt_max": float(np.nanmax(cols["dt"])) if state.step else None,
        "remeshes": rn.remeshes,
        "mass_relative_change": float(abs(cols["mass"][-1] / cols["mass"][0] - 1.0)),
        "last_checkpoint_t": rn.last_checkpoint_t,
    }
    summary.update(case.measures(cp, phys, cols))
    if (v := run_verdict(case, summary)) is not None:
        summary["verdict"] = v
    common = ["t", "step", "dt", "binding", "mass", "kinetic_energy"]
    try:
        output.write_csv(out / "timeseries.csv", cols,
                         common + [k for k in cols if k not in common])
        summary["files"] = ["summary.json", "timeseries.csv", output.CHECKPOINT] + case.write(
            cp, phys, cols, snapshot(state, phys, sp), out
        )
        output.write_json(out / output.SUMMARY, summary)
    except OSError as err:
        # the small summary may still fit where the series did not: it says what happened
        summary.update(status="failed", reason=_write_failure(err), files=[])
        with contextlib.suppress(OSError):
            output.write_json(out / output.SUMMARY, summary)
        raise
    return summary

"""SLURM job scripts for hrsph_ref runs on MPI ranks.

    python -m hrsph_ref job run CASE [options of `run`] --ranks N [--threads T] --out DIR
    python -m hrsph_ref job reference CASE [options of `reference`] --ranks N --out DIR

write DIR/job.slurm and DIR/job.json. The script starts N tasks with ``mpirun -np
"$SLURM_NTASKS"`` (``srun --mpi=pmix`` with LAUNCHER=srun), exports Open MPI's root variables
when the job runs as root, runs the particle solver or the spectral reference into DIR/run,
and continues that run with --resume when its checkpoint is there (a requeued or resubmitted
job). Its header states the estimated cost: the steps (t_end / dt) times the single-core cost
per step measured by the benchmarks, in core hours, and for the particle solver the memory of
rank 0 and of the other ranks. The wall limit is SAFETY times the estimate over the cores.

job.json is the job directory's marker (what wrote it, the command, the estimate): an
existing non-empty DIR is refused without --force, and with --force unless it carries the
marker; its run directory is then replaced only if it is an hrsph_ref run that no live process
is writing (rundir.check).

Every refusal is a ValueError (rundir's LockError for a run being written) naming the
parameter and its allowed range, raised before anything is written.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import json
import math
import os
import shlex
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import outdirs

# Single-core wall seconds per step per N log2 N (N the transformed points: n^3 periodic,
# (n/2)^3 octant), benchmarks/results/reference_scaling.json (1 rank, 1 thread; the test
# tests/jobs/test_reference_job.py checks the two agree).
COST_S_PER_POINT_LOG2 = {"none": 9.74e-08, "mirror": 1.01e-07}
# Particle-steps per core second of a full hrSPH step (RK3 and a remesh, default numerics,
# numba), benchmarks/results/hrsph_throughput.json: the slowest row of each dimension, its
# rate divided by the benchmark's threads where the kernels ran threaded (from
# interpolation.PARALLEL_MIN_PARTICLES particles), so an upper bound of the cost (the test
# tests/jobs/test_run_job.py checks the two agree).
PARTICLE_STEPS_PER_CORE_SECOND = {2: 1.10e6, 3: 3.09e5}
SAFETY = 1.5  # the wall limit over the estimate: halos, transposes, gather, a slower node
MARKER = outdirs.JOB_MARKER
TOOL = outdirs.JOB_TOOL
RUN_DIR = "run"
GB = 1e9
# Parameters that name a file: made absolute, since the job runs in its directory.
PATH_PARAMETERS = ("stl",)


# ----------------------------------------------------------------------------- estimates


def transformed_points(symmetry: str, n: int, dim: int = 3) -> int:
    return (n // 2) ** 3 if symmetry == "mirror" else n**dim


def core_seconds_per_step(symmetry: str, n: int, dim: int = 3) -> float:
    pts = transformed_points(symmetry, n, dim)
    return COST_S_PER_POINT_LOG2[symmetry] * pts * math.log2(pts)


def estimated_steps(case: Any, cp: Any, rp: Any) -> int:
    """The spectral reference's t_end / dt: the fixed --dt, else the advective limit of the
    initial field (taken on a 32-point grid of the same flow: its maxima, not its
    resolution, set the limit)."""
    t_end = case.t_end(cp)
    phys = case.physics(cp)
    if rp.dt is not None:
        return math.ceil(t_end / rp.dt - 1e-9)
    small = dataclasses.replace(cp, n=min(cp.n, 32))
    sphys = case.physics(small)
    _, u0, _ = case.initial(small, sphys)
    smax = float(sum(np.abs(ui).max() for ui in u0))
    dt = rp.cfl * phys.length / phys.n / smax
    return math.ceil(t_end / dt)


def _small(cp: Any) -> Any:
    """The case's parameters on a grid of at most 32 points a side (the initial flow's maxima
    do not depend on the resolution), or cp itself where the case refuses that grid."""
    try:
        return dataclasses.replace(cp, n=min(cp.n, 32))
    except ValueError:
        return cp


def run_time_step(case: Any, cp: Any, sp: Any) -> tuple[float, str]:
    """The particle solver's first time step and its binding limit (solver.choose_dt's
    limits): the velocity gradient's maximum (and Smagorinsky's nu_t) of the initial state
    on the small grid of _small, the acoustic and viscous limits at the run's h, and the
    penalised case's porous limit."""
    from . import operators as op
    from . import timestep as ts
    from .equations import smagorinsky_viscosity, strain_rate
    from .interpolation import node_positions
    from .solver import mesh_fields
    from .state import State

    phys = case.physics(cp)
    small = _small(cp)
    sphys = case.physics(small)
    x, u, m = case.initial(small, sphys)
    off = not np.allclose(x, node_positions(sphys.shape, sphys.h), rtol=0,
                          atol=1e-9 * sphys.h)
    _, um = mesh_fields(State(0.0, 0, x, u, m, since_remesh=int(off)), sphys, sp)
    grad = op.velocity_gradient(um, sphys.h, sp.fd_order)
    nu = phys.nu
    if sp.model == "smagorinsky":  # (C_s h)^2 |S|, at the run's h
        nu += float(smagorinsky_viscosity(strain_rate(grad), sp.cs, phys.h).max())
    lims = ts.limits(ts.velocity_gradient_norm(grad), phys.h, phys.c, nu, sp.cfl,
                     sp.acoustic_cfl, sp.viscous_cfl, phys.dim, sp.fd_order)
    if case.penalty is not None:
        lims.update(case.penalty(small, sphys).limits(phys, sp))
    dt, name = ts.binding(lims)
    return dt, name


def run_steps(case: Any, cp: Any, sp: Any) -> tuple[int, str]:
    """The particle solver's t_end / dt and how dt was found."""
    t_end = case.t_end(cp)
    if sp.dt is not None:
        return math.ceil(t_end / sp.dt - 1e-9), f"--dt {sp.dt:g}"
    dt, name = run_time_step(case, cp, sp)
    return math.ceil(t_end / dt - 1e-9), f"dt = {dt:.3g}, the {name} limit of the initial state"


def run_core_seconds_per_step(dim: int, n: int) -> float:
    return n**dim / PARTICLE_STEPS_PER_CORE_SECOND[dim]


def run_memory(n: int, dim: int, ranks: int, ghosts: int) -> tuple[float, float]:
    """Bytes of rank 0 (the whole particle set, as a serial run, and its slab) and of each
    other rank (its extended slab: the largest slab's planes and 2 x ghosts), at
    resources.BYTES_PER_PARTICLE."""
    from .resources import BYTES_PER_PARTICLE

    slab = n ** (dim - 1) * (math.ceil(n / ranks) + 2 * ghosts)
    return BYTES_PER_PARTICLE * (n**dim + slab), BYTES_PER_PARTICLE * slab


# ----------------------------------------------------------------------------- the script


@dataclass(frozen=True)
class Job:
    """What the script runs and what it costs (the kind's part; the rest is shared)."""

    kind: str  # the hrsph_ref command: run or reference
    case: str
    title: str  # "run of CASE: 64^3 particles"
    args: list[str]  # the command's options (before --quiet --threads --out)
    steps: int
    how: str  # how the time step was found
    per_step: float  # core seconds per step
    basis: str  # where per_step comes from
    overhead: str  # what the estimate leaves out
    memory: tuple[float, float] | None = None  # bytes: rank 0, each other rank

    @property
    def core_hours(self) -> float:
        return self.steps * self.per_step / 3600.0


def _hms(seconds: float) -> str:
    s = max(600, math.ceil(seconds))
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


def header(job: Job, ranks: int, threads: int) -> str:
    cores = ranks * threads
    paragraphs = [
        f"hrsph_ref {job.title}, {ranks} MPI ranks x {threads} threads.",
        f"Estimated cost: {job.core_hours:.3g} core hours: {job.steps} steps ({job.how}) at "
        f"{job.per_step:.3g} core seconds per step ({job.basis}); {job.overhead} "
        f"(docs/scaling.md). The wall limit is {SAFETY:g} x the estimate on {cores} cores.",
    ]
    if job.memory is not None:
        m0, m1 = job.memory
        paragraphs.append(
            f"Estimated memory: {m0 / GB:.3g} GB on rank 0 (the whole particle set, as a "
            f"serial run, and its slab), {m1 / GB:.3g} GB on each other rank (its slab and "
            "ghost planes), at 500 bytes a particle (hrsph_ref/resources.py). The script asks "
            "for no memory: add --mem to sbatch where the site's default is less.")
    return "\n".join(textwrap.fill(par, 96, initial_indent="# ", subsequent_indent="# ")
                     for par in paragraphs)


def run_command(job: Job, threads: int) -> list[str]:
    """What the script runs after ``python -m hrsph_ref`` (in the job directory)."""
    return [job.kind, job.case, *job.args, "--quiet", "--threads", str(threads), "--out",
            RUN_DIR]


def script(job: Job, ranks: int, threads: int, job_dir: Path, python: str) -> str:
    """The job script's text."""
    wall = SAFETY * job.steps * job.per_step / (ranks * threads)
    run = run_command(job, threads)
    bind = " --bind-to none" if threads > 1 else ""  # else each rank's threads share a core
    prefix = "ref" if job.kind == "reference" else "sph"
    return f"""#!/bin/bash
{header(job, ranks, threads)}
#SBATCH --job-name={prefix}-{job.case}
#SBATCH --ntasks={ranks}
#SBATCH --cpus-per-task={threads}
#SBATCH --time={_hms(wall)}
#SBATCH --output=slurm-%j.out
#
# Ranks start with mpirun, which works with any Open MPI inside an allocation (Debian's has no
# Slurm PMI support, so srun cannot start them). Where the site's MPI has PMIx:
#   sbatch --export=ALL,LAUNCHER=srun job.slurm
# A requeued or resubmitted job continues the run from its checkpoint (any rank count).
if [ "$(id -u)" = 0 ]; then  # Open MPI refuses root without these
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
# After a stop signal (scancel, the time limit) rank 0 writes the checkpoint and the summary;
# mpirun would kill the ranks 1 s after forwarding it (its default), Slurm after KillWait.
export OMPI_MCA_odls_base_sigkill_timeout="${{OMPI_MCA_odls_base_sigkill_timeout:-60}}"
PYTHON="${{PYTHON:-{shlex.quote(python)}}}"
cd "${{JOB_DIR:-{shlex.quote(str(job_dir))}}}" || exit 1
NTASKS="${{SLURM_NTASKS:-{ranks}}}"
ARGS=({shlex.join(run)})
if [ -f {RUN_DIR}/checkpoint.npz ]; then
    ARGS+=(--resume)
fi
case "${{LAUNCHER:-mpirun}}" in
    mpirun) exec mpirun -np "$NTASKS"{bind} "$PYTHON" -m hrsph_ref "${{ARGS[@]}}" ;;
    srun) exec srun --mpi=pmix -n "$NTASKS" "$PYTHON" -m hrsph_ref "${{ARGS[@]}}" ;;
    *) echo "LAUNCHER must be mpirun or srun, got $LAUNCHER" >&2; exit 2 ;;
esac
"""


# ----------------------------------------------------------------------------- the kinds


def reference_job(case: Any, given: dict[str, Any], options: list[str], ranks: int) -> Job:
    from .reference.run import ReferenceParams

    names = {f.name for f in dataclasses.fields(case.params)}
    cp = case.params(**{k: v for k, v in given.items() if k in names})
    rp = ReferenceParams(**{k: v for k, v in given.items() if k not in names})
    if getattr(case, "penalty", None) is not None:
        raise ValueError(f"case = {case.name!r} has penalised solids; the spectral reference "
                         "is for fully periodic flows without solids")
    if rp.symmetry == "mirror" and not case.mirror_symmetric:
        raise ValueError(f"symmetry = 'mirror' is out of range for case {case.name!r}: its "
                         "flow has no mirror symmetry (allowed: none)")
    phys = case.physics(cp)
    grid = (f"{phys.n}^{phys.dim}" + (f", in its {phys.n // 2}^3 octant"
                                      if rp.symmetry == "mirror" else ""))
    how = f"--dt {rp.dt:g}" if rp.dt is not None else \
        f"the initial field's advective limit at cfl {rp.cfl:g}"
    return Job("reference", case.name, f"spectral reference of {case.name}: {grid}", options,
               estimated_steps(case, cp, rp), how,
               core_seconds_per_step(rp.symmetry, phys.n, phys.dim),
               "the single-core cost measured by benchmarks/reference_scaling.py, "
               f"{COST_S_PER_POINT_LOG2[rp.symmetry]:.3g} s x N log2 N",
               "the transposes and the gather to rank 0 add to it")


def run_job(case: Any, given: dict[str, Any], options: list[str], ranks: int) -> Job:
    from .parallel.session import check_run
    from .params import SolverParams

    names = {f.name for f in dataclasses.fields(case.params)}
    cp = case.params(**{k: v for k, v in given.items() if k in names})
    sp = SolverParams(**{k: v for k, v in given.items() if k not in names})
    phys = case.physics(cp)
    sp.check_dimension(phys.dim)
    ghosts = check_run(case, cp, sp, ranks)
    steps, how = run_steps(case, cp, sp)
    rate = PARTICLE_STEPS_PER_CORE_SECOND[phys.dim]
    return Job("run", case.name, f"run of {case.name}: {phys.n}^{phys.dim} particles",
               options, steps, how, run_core_seconds_per_step(phys.dim, phys.n),
               f"{rate:.3g} particle-steps per core second, the slowest full step of "
               f"benchmarks/hrsph_speed_error.py in {phys.dim}-D at the default numerics; "
               "others (M'6, a higher --fd-order, solids) cost more",
               "the halo exchanges and the gather to rank 0 add to it",
               run_memory(phys.n, phys.dim, ranks, ghosts))


KINDS = {"reference": reference_job, "run": run_job}


# ----------------------------------------------------------------------------- the directory


def is_job_dir(d: Path) -> bool:
    """d carries the marker this command writes (outdirs knows it as a job directory)."""
    return outdirs.made_by(Path(d)) == TOOL


def check_job_dir(out: Path, force: bool) -> Path:
    """The resolved --out if a job may be written there (nothing is written): absent or
    empty, or with force a job directory whose run no live process is writing."""
    from . import rundir

    p = outdirs.check_replaceable(out, "--out", TOOL, force)
    if (p / RUN_DIR).exists():  # the job's run: an hrsph_ref run, and not being written
        rundir.check(p / RUN_DIR, resume=False, force=True)
    return p


def write_job(p: Path, job: Job, text: str, ranks: int, threads: int, force: bool) -> None:
    """job.json, then job.slurm (each through a temporary file); with force the earlier
    job's run directory and Slurm logs are removed first."""
    from . import rundir

    p.mkdir(parents=True, exist_ok=True)
    if force:
        if (p / RUN_DIR).exists():
            rundir.fresh(p / RUN_DIR, force=True)
            (p / RUN_DIR).rmdir()
        for log in p.glob("slurm-*.out"):
            log.unlink()
    meta = {"tool": TOOL, "kind": job.kind, "case": job.case,
            "written": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "runs": ["python", "-m", "hrsph_ref", *run_command(job, threads)],
            "ranks": ranks, "threads": threads, "steps": job.steps,
            "core_hours": job.core_hours,
            "memory_bytes": list(job.memory) if job.memory is not None else None}
    for name, body, mode in ((MARKER, json.dumps(meta, indent=1) + "\n", 0o644),
                             ("job.slurm", text, 0o755)):
        tmp = p / f".{name}.new-{os.getpid()}"
        tmp.write_text(body)
        tmp.chmod(mode)
        os.replace(tmp, p / name)


# ----------------------------------------------------------------------------- command line


def add_parser(sub: Any, add_fields: Any, cases: dict[str, Any]) -> None:
    """`job run CASE` and `job reference CASE`: the options of `run` or `reference` and the
    job's own."""
    from .params import SolverParams
    from .reference.run import ReferenceParams

    job = sub.add_parser("job", help="write a SLURM job script for a run",
                         description="Write DIR/job.slurm, a SLURM job of a run on MPI ranks.")
    kinds = job.add_subparsers(dest="job_kind", required=True, metavar="{run,reference}")
    for kind, numerics, title, helptext in (
            ("run", SolverParams, "numerics", "the particle solver on MPI ranks"),
            ("reference", ReferenceParams, "numerics of the reference",
             "the spectral reference on MPI ranks")):
        k = kinds.add_parser(kind, help=helptext, description=f"A SLURM job of {helptext}.")
        kcases = k.add_subparsers(dest="case", required=True, metavar="CASE",
                                  help=", ".join(cases))
        for case in cases.values():
            c = kcases.add_parser(case.name, help=case.summary, description=case.summary)
            add_fields(c, case.params, "case parameters")
            add_fields(c, numerics, title)
            c.add_argument("--ranks", type=int, required=True, help="MPI ranks (SLURM tasks)")
            c.add_argument("--threads", type=int, default=1,
                           help="threads per rank (SLURM cpus per task; default 1)")
            c.add_argument("--out", type=Path, required=True,
                           help="job directory (created); the run goes to DIR/run")
            c.add_argument("--force", action="store_true", dest="replace",
                           help="replace --out if it is a job directory this command wrote "
                           "(its run too, unless the run is being written)")


JOB_OPTIONS = ("command", "job_kind", "case", "ranks", "threads", "out", "replace")


def main(args: argparse.Namespace, cases: dict[str, Any], option: Any) -> int:
    case = cases[args.case]
    if isinstance(args.ranks, bool) or args.ranks < 1:
        raise ValueError(f"ranks = {args.ranks!r} is out of range: an integer >= 1")
    if args.threads < 1:
        raise ValueError(f"threads = {args.threads!r} is out of range: an integer >= 1")
    given = {k: (str(Path(v).expanduser().resolve()) if k in PATH_PARAMETERS and v else v)
             for k, v in vars(args).items() if k not in JOB_OPTIONS}
    options = [x for k, v in given.items() for x in (option(k), str(v))]
    job = KINDS[args.job_kind](case, given, options, args.ranks)
    out = check_job_dir(args.out, args.replace)
    text = script(job, args.ranks, args.threads, out, sys.executable)
    write_job(out, job, text, args.ranks, args.threads, args.replace)
    what = "reference" if job.kind == "reference" else "run"
    memory = (f", {job.memory[0] / GB:.3g} GB on rank 0 and {job.memory[1] / GB:.3g} GB on "
              "each other rank" if job.memory is not None else "")
    print(f"{case.name} {what} on {args.ranks} ranks: estimated {job.core_hours:.3g} core "
          f"hours{memory}")
    print(f"wrote {args.out / 'job.slurm'}: submit with `sbatch {args.out / 'job.slurm'}`")
    return 0

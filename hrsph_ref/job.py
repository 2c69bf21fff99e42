"""SLURM job scripts for the spectral reference on MPI ranks.

    python -m hrsph_ref job reference CASE [options of `reference`] --ranks N --out DIR

writes DIR/job.slurm: N tasks started by ``mpirun -np "$SLURM_NTASKS"`` (``srun --mpi=pmix``
with LAUNCHER=srun), the run in DIR/run, continued with --resume when a checkpoint is there
(a requeued job), Open MPI's root variables exported when the job runs as root, and in its
header the estimated cost from the measured single-core cost per step.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import shlex
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

# Single-core wall seconds per step per N log2 N (N the transformed points: n^3 periodic,
# (n/2)^3 octant), benchmarks/results/reference_scaling.json (1 rank, 1 thread; the test
# tests/jobs/test_reference_job.py checks the two agree).
COST_S_PER_POINT_LOG2 = {"none": 9.74e-08, "mirror": 1.01e-07}
SAFETY = 1.5  # the wall limit over the estimate: transposes, gather, a slower node


def transformed_points(symmetry: str, n: int, dim: int = 3) -> int:
    return (n // 2) ** 3 if symmetry == "mirror" else n**dim


def core_seconds_per_step(symmetry: str, n: int, dim: int = 3) -> float:
    pts = transformed_points(symmetry, n, dim)
    return COST_S_PER_POINT_LOG2[symmetry] * pts * math.log2(pts)


def estimated_steps(case: Any, cp: Any, rp: Any) -> int:
    """t_end / dt: the fixed --dt, else the advective limit of the initial field (taken on a
    32-point grid of the same flow: its maxima, not its resolution, set the limit)."""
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


def _hms(seconds: float) -> str:
    s = max(600, math.ceil(seconds))
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


def script(case: Any, cp: Any, rp: Any, options: list[str], ranks: int, threads: int,
           job_dir: Path, python: str) -> str:
    """The job script's text."""
    phys = case.physics(cp)
    steps = estimated_steps(case, cp, rp)
    per_step = core_seconds_per_step(rp.symmetry, phys.n, phys.dim)
    core_h = steps * per_step / 3600.0
    wall = SAFETY * steps * per_step / (ranks * threads)
    grid = (f"{phys.n}^{phys.dim}" + (f", in its {phys.n // 2}^3 octant"
                                      if rp.symmetry == "mirror" else ""))
    how = f"--dt {rp.dt:g}" if rp.dt is not None else \
        f"the initial field's advective limit at cfl {rp.cfl:g}"
    run = ["reference", case.name, *options, "--quiet", "--threads", str(threads),
           "--out", "run"]
    bind = " --bind-to none" if threads > 1 else ""  # else each rank's threads share a core
    head = (f"hrsph_ref spectral reference of {case.name}: {grid}, {ranks} MPI ranks x "
            f"{threads} threads.\nEstimated cost: {core_h:.3g} core hours: {steps} steps ({how}) "
            f"at {per_step:.3g} core seconds per step (the single-core cost measured by "
            f"benchmarks/reference_scaling.py, {COST_S_PER_POINT_LOG2[rp.symmetry]:.3g} s x N "
            f"log2 N); the transposes and the gather to rank 0 add to it (docs/scaling.md). "
            f"The wall limit is {SAFETY:g} x the estimate on {ranks * threads} cores.")
    header = "\n".join(textwrap.fill(par, 96, initial_indent="# ", subsequent_indent="# ")
                       for par in head.split("\n"))
    return f"""#!/bin/bash
{header}
#SBATCH --job-name=ref-{case.name}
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
if [ -f run/checkpoint.npz ]; then
    ARGS+=(--resume)
fi
case "${{LAUNCHER:-mpirun}}" in
    mpirun) exec mpirun -np "$NTASKS"{bind} "$PYTHON" -m hrsph_ref "${{ARGS[@]}}" ;;
    srun) exec srun --mpi=pmix -n "$NTASKS" "$PYTHON" -m hrsph_ref "${{ARGS[@]}}" ;;
    *) echo "LAUNCHER must be mpirun or srun, got $LAUNCHER" >&2; exit 2 ;;
esac
"""


def add_parser(sub: Any, add_fields: Any, cases: dict[str, Any]) -> None:
    """`job reference CASE`: the options of `reference` and the job's own."""
    from .reference.run import ReferenceParams

    job = sub.add_parser("job", help="write a SLURM job script for a run",
                         description="Write DIR/job.slurm, a SLURM job of a run on MPI ranks.")
    kinds = job.add_subparsers(dest="job_kind", required=True, metavar="{reference}")
    ref = kinds.add_parser("reference", help="the spectral reference on MPI ranks")
    rcases = ref.add_subparsers(dest="case", required=True, metavar="CASE",
                                help=", ".join(cases))
    for case in cases.values():
        c = rcases.add_parser(case.name, help=case.summary, description=case.summary)
        add_fields(c, case.params, "case parameters")
        add_fields(c, ReferenceParams, "numerics of the reference")
        c.add_argument("--ranks", type=int, required=True, help="MPI ranks (SLURM tasks)")
        c.add_argument("--threads", type=int, default=1,
                       help="FFT threads per rank (SLURM cpus per task; default 1)")
        c.add_argument("--out", type=Path, required=True,
                       help="job directory (created); the run goes to DIR/run")


JOB_OPTIONS = ("command", "job_kind", "case", "ranks", "threads", "out")


def main(args: argparse.Namespace, cases: dict[str, Any], option: Any) -> int:
    from .reference.run import ReferenceParams

    case = cases[args.case]
    given = {k: v for k, v in vars(args).items() if k not in JOB_OPTIONS}
    names = {f.name for f in dataclasses.fields(case.params)}
    cp = case.params(**{k: v for k, v in given.items() if k in names})
    rp = ReferenceParams(**{k: v for k, v in given.items() if k not in names})
    if getattr(case, "penalty", None) is not None:
        raise ValueError(f"case = {case.name!r} has penalised solids; the spectral reference "
                         "is for fully periodic flows without solids")
    if rp.symmetry == "mirror" and not case.mirror_symmetric:
        raise ValueError(f"symmetry = 'mirror' is out of range for case {case.name!r}: its "
                         "flow has no mirror symmetry (allowed: none)")
    if isinstance(args.ranks, bool) or args.ranks < 1:
        raise ValueError(f"ranks = {args.ranks!r} is out of range: an integer >= 1")
    if args.threads < 1:
        raise ValueError(f"threads = {args.threads!r} is out of range: an integer >= 1")
    out: Path = args.out
    if (out / "job.slurm").exists():
        raise ValueError(f"{out / 'job.slurm'} exists; remove it to write a new job")
    options = [x for k, v in given.items() for x in (option(k), str(v))]
    text = script(case, cp, rp, options, args.ranks, args.threads, out.resolve(),
                  sys.executable)
    out.mkdir(parents=True, exist_ok=True)
    (out / "job.slurm").write_text(text)
    (out / "job.slurm").chmod(0o755)
    phys = case.physics(cp)
    hours = estimated_steps(case, cp, rp) * core_seconds_per_step(rp.symmetry, phys.n,
                                                                   phys.dim) / 3600.0
    print(f"{case.name} reference on {args.ranks} ranks: estimated {hours:.3g} core hours")
    print(f"wrote {out / 'job.slurm'}: submit with `sbatch {out / 'job.slurm'}`")
    return 0

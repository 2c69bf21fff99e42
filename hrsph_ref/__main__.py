"""Command line of hrSPH: `python -m hrsph_ref run CASE [options] --out DIR`, `... list`.

Options come from the fields of the case's Params dataclass and of SolverParams, so a new
parameter needs no change here. New subcommands (`reference`) add one parser in ``_parser``.

Exit codes: 0 completed, 1 the run could not write its files (a full disk), 2 bad input or
an --out it may not write (refused before anything is written), 3 unstable, 128 + the signal
when SIGINT (130) or SIGTERM (143) stopped it.
"""

from __future__ import annotations

import argparse
import dataclasses
import signal
import sys
from pathlib import Path
from typing import Any

from . import output, process, rundir, threads
from .cases import CASES, Case
from .params import SolverParams

EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
# Results of the penalised cases printed after a run (summary.json has them all).
PENALISED_KEYS = ("linf_end", "wall_shift_cells_end", "drag_x", "drag_coefficient",
                  "u_rms_diff", "u_max_diff", "v_rms_diff", "v_max_diff", "steady",
                  "err_90_direct", "err_90_reflected", "err_135_direct", "err_180_all",
                  "drag_x_end", "curvature_ratio_end", "drag_over_body_force",
                  "ke_range_last_span")
EXIT_UNSTABLE = 3


def _field_type(f: dataclasses.Field):
    ann = str(f.type)
    for name, typ in (("int", int), ("float", float), ("str", str)):
        if ann.startswith(name):
            return typ
    raise TypeError(f"no command-line type for field {f.name}: {ann}")


# Parameters whose option would take a name of the command's own (--force replaces --out):
# the option is renamed, the parameter (and so a stored run's) keeps its name.
OPTION_NAMES = {"force": "body-force"}


def _option(name: str) -> str:
    return "--" + OPTION_NAMES.get(name, name.replace("_", "-"))


def _add_fields(parser: argparse.ArgumentParser, cls: type, title: str) -> None:
    group = parser.add_argument_group(title)
    for f in dataclasses.fields(cls):
        default = f.default
        group.add_argument(
            _option(f.name),
            dest=f.name,
            type=_field_type(f),
            default=argparse.SUPPRESS,  # so that --resume knows what was given
            help=f"{f.metadata.get('help', '')} (default: {default})",
        )


def _add_out(c: argparse.ArgumentParser, resume_help: str) -> None:
    c.add_argument("--out", type=Path, required=True,
                   help="run directory (created; an existing one needs --force or --resume)")
    how = c.add_mutually_exclusive_group()
    how.add_argument("--resume", action="store_true", help=resume_help)
    how.add_argument("--force", action="store_true", dest="replace",
                     help="replace --out if it is an earlier hrsph_ref run (nothing else)")


def _add_threads(c: argparse.ArgumentParser) -> None:
    c.add_argument("--threads", type=int, default=None,
                   help="threads for the kernels and FFTs, from 1 to the cores (default: all; "
                   "results agree to round-off whatever the count)")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m hrsph_ref",
        description="Hybrid remeshed SPH (hrSPH): particles carry the flow, a mesh carries "
        "the right-hand side; M'4 remeshing, RK3, weakly compressible Navier-Stokes.",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="{run,reference,job,list}")
    run = sub.add_parser("run", help="run a case", description="Run a case into a directory.")
    cases = run.add_subparsers(dest="case", required=True, metavar="CASE",
                               help=", ".join(CASES))
    for case in CASES.values():
        c = cases.add_parser(case.name, help=case.summary, description=case.summary)
        _add_fields(c, case.params, "case parameters")
        _add_fields(c, SolverParams, "numerics")
        _add_out(c, "continue from RUN_DIR/checkpoint.npz (may change --t-end, not to before "
                 "the checkpoint)")
        c.add_argument("--quiet", action="store_true", help="no progress bar")
        _add_threads(c)
    # The spectral reference: the same case options and files; its own numerics.
    from .reference.run import ReferenceParams

    ref = sub.add_parser("reference", help="run a case with the pseudo-spectral reference",
                         description="Pseudo-spectral incompressible reference (periodic, "
                         "2/3 dealiased, integrating-factor RK4) of a case.")
    rcases = ref.add_subparsers(dest="case", required=True, metavar="CASE",
                                help=", ".join(CASES))
    for case in CASES.values():
        c = rcases.add_parser(case.name, help=case.summary, description=case.summary)
        _add_fields(c, case.params, "case parameters")
        _add_fields(c, ReferenceParams, "numerics of the reference")
        _add_out(c, "continue an interrupted run from RUN_DIR/checkpoint.npz (written every "
                 "5 min; the same options)")
        c.add_argument("--quiet", action="store_true", help="no progress bar")
        _add_threads(c)
    from .job import add_parser as add_job

    add_job(sub, _add_fields, CASES)  # `job run|reference CASE ... --ranks N --out DIR`
    sub.add_parser("list", help="cases, their parameters and defaults")
    return p


def _split(case: Case, given: dict[str, Any], base: dict[str, dict[str, Any]] | None):
    """Case and solver parameters from the given options over the defaults (or a checkpoint)."""
    case_names = {f.name for f in dataclasses.fields(case.params)}
    solver_names = {f.name for f in dataclasses.fields(SolverParams)}
    cp = dict(base["case"]) if base else {}
    sp = dict(base["solver"]) if base else {}
    for k, v in given.items():
        if k in case_names:
            cp[k] = v
        elif k in solver_names:
            sp[k] = v
    return case.params(**cp), SolverParams(**sp)


def _list() -> None:
    def show(cls: type) -> None:
        for f in dataclasses.fields(cls):
            print(f"    {_option(f.name):22s} {f.default!s:8s} {f.metadata['help']}")

    print("cases:")
    for case in CASES.values():
        print(f"  {case.name}: {case.summary}")
        show(case.params)
    print("numerics (every case):")
    show(SolverParams)


def _print_measures(s: dict[str, Any]) -> None:
    for key in ("linf_max", "l2_max", "E_k_end", "dissipation_peak", "dissipation_peak_t",
                "mu_eff_ratio_t1", "spurious_vortex", "verdict", *PENALISED_KEYS):
        if key in s and s[key] is not None:
            v = s[key]
            print(f"  {key} = {v:.6g}" if isinstance(v, float) else f"  {key} = {v}")


def _run(args: argparse.Namespace) -> int:
    from .parallel import session as slabs
    from .solver import run, stored_run  # numba compiles or loads its cache on import

    if slabs.worker():  # under mpirun, ranks > 0 step their slabs for rank 0
        with threads.use_threads(args.threads):
            return slabs.serve()
    case = CASES[args.case]
    given = {k: v for k, v in vars(args).items() if k not in OWN_OPTIONS}
    base = None
    if args.resume:
        rundir.check(args.out, resume=True, force=False)
        base = stored_run(args.out, case)["parameters"]
    cp, sp = _split(case, given, base)
    with threads.use_threads(args.threads), slabs.session(case, cp, sp):
        s = run(case, cp, sp, args.out, resume=args.resume, progress=not args.quiet,
                force=args.replace)
    pps = s["particle_steps_per_second"]
    print(f"{s['case']}: {s['status']} at t = {s['t']:.6g} after {s['steps']} steps, "
          f"{s['wall_seconds']:.1f} s wall"
          + (f", {pps:.3g} particle-steps/s" if pps else "")
          + f"; binding time-step limit: {s['binding_limit']}")
    _print_measures(s)
    print(f"  wrote {args.out}/: {', '.join(s['files'])}")
    if s["status"] == "unstable":
        print(f"unstable: {s['reason']}; last good checkpoint at t = {s['last_checkpoint_t']:.6g}"
              f" in {args.out / output.CHECKPOINT}", file=sys.stderr)
        return EXIT_UNSTABLE
    return _stopped(args, s)


# Options of the command itself, not parameters of the run.
OWN_OPTIONS = ("command", "case", "out", "resume", "replace", "quiet", "threads")


def _stopped(args: argparse.Namespace, s: dict[str, Any]) -> int:
    """The exit code of a run that ended completed, interrupted or failed, with a line on
    stderr for the last two."""
    if s["status"] == "failed":
        print(f"failed: {s['reason']}; the last good checkpoint is kept in "
              f"{args.out / output.CHECKPOINT}", file=sys.stderr)
        return EXIT_FAILED
    if s["status"] == "interrupted":
        print(f"{s['reason']} at t = {s['t']:.6g}: checkpoint and summary written; continue "
              f"with `python -m hrsph_ref {args.command} {args.case} --resume --out "
              f"{args.out}`", file=sys.stderr)
        return 128 + (process.stop_signal() or signal.SIGINT)
    return process.exit_code(0)  # a signal during the final writes: they ended first


def _reference(args: argparse.Namespace) -> int:
    from .reference import distributed
    from .reference.run import ReferenceParams, run_reference

    if distributed.worker():  # under mpirun, ranks > 0 do their pencils' work for rank 0
        with threads.use_threads(args.threads):
            return distributed.serve()
    with distributed.session():  # the other ranks are released however this ends
        case = CASES[args.case]
        given = {k: v for k, v in vars(args).items() if k not in OWN_OPTIONS}
        case_names = {f.name for f in dataclasses.fields(case.params)}
        cp = case.params(**{k: v for k, v in given.items() if k in case_names})
        rp = ReferenceParams(**{k: v for k, v in given.items() if k not in case_names})
        with threads.use_threads(args.threads):
            s = run_reference(case, cp, rp, args.out, progress=not args.quiet,
                              resume=args.resume, force=args.replace)
    print(f"{s['case']} (spectral reference): {s['status']} at t = {s['t']:.6g} after "
          f"{s['steps']} steps, {s['wall_seconds']:.1f} s wall")
    _print_measures(s)
    print(f"  wrote {args.out}/: {', '.join(s['files'])}")
    if s["status"] == "unstable":
        print(f"unstable: {s['reason']}", file=sys.stderr)
        return EXIT_UNSTABLE
    return _stopped(args, s)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "list":
        _list()
        return 0
    if args.command == "job":
        from . import job

        try:
            return job.main(args, CASES, _option)
        except (ValueError, rundir.LockError) as err:  # bad input, or its run is being written
            print(f"error: {err}", file=sys.stderr)
            return EXIT_BAD_INPUT
    try:
        with process.long_run():
            return _reference(args) if args.command == "reference" else _run(args)
    except (ValueError, rundir.LockError) as err:  # bad input: a message, not a traceback
        print(f"error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as err:  # a signal outside the step loop
        print(f"error: {process.reason(err)} outside the step loop; {args.out} keeps what "
              "the run wrote", file=sys.stderr)
        return 128 + process.signal_of(err)
    except OSError as err:  # a full disk, say (the run's summary says so if it still fit)
        where = f"{err.filename}: " if err.filename else ""
        print(f"error: {where}{err.strerror or err}", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())

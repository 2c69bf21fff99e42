"""Command line of hrSPH: `python -m hrsph_ref run CASE [options] --out DIR`, `... list`.

Options come from the fields of the case's Params dataclass and of SolverParams, so a new
parameter needs no change here. New subcommands (`reference`) add one parser in ``_parser``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from . import output
from .cases import CASES, Case
from .params import SolverParams

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 3


def _field_type(f: dataclasses.Field):
    ann = str(f.type)
    for name, typ in (("int", int), ("float", float), ("str", str)):
        if ann.startswith(name):
            return typ
    raise TypeError(f"no command-line type for field {f.name}: {ann}")


def _add_fields(parser: argparse.ArgumentParser, cls: type, title: str) -> None:
    group = parser.add_argument_group(title)
    for f in dataclasses.fields(cls):
        default = f.default
        group.add_argument(
            "--" + f.name.replace("_", "-"),
            dest=f.name,
            type=_field_type(f),
            default=argparse.SUPPRESS,  # so that --resume knows what was given
            help=f"{f.metadata.get('help', '')} (default: {default})",
        )


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m hrsph_ref",
        description="Hybrid remeshed SPH (hrSPH): particles carry the flow, a mesh carries "
        "the right-hand side; M'4 remeshing, RK3, weakly compressible Navier-Stokes.",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="{run,list}")
    run = sub.add_parser("run", help="run a case", description="Run a case into a directory.")
    cases = run.add_subparsers(dest="case", required=True, metavar="CASE",
                               help=", ".join(CASES))
    for case in CASES.values():
        c = cases.add_parser(case.name, help=case.summary, description=case.summary)
        _add_fields(c, case.params, "case parameters")
        _add_fields(c, SolverParams, "numerics")
        c.add_argument("--out", type=Path, required=True, help="run directory (created)")
        c.add_argument("--resume", action="store_true",
                       help="continue from RUN_DIR/checkpoint.npz (may change --t-end)")
        c.add_argument("--quiet", action="store_true", help="no progress bar")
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
            print(f"    --{f.name.replace('_', '-'):20s} {f.default!s:8s} {f.metadata['help']}")

    print("cases:")
    for case in CASES.values():
        print(f"  {case.name}: {case.summary}")
        show(case.params)
    print("numerics (every case):")
    show(SolverParams)


def _run(args: argparse.Namespace) -> int:
    from .solver import run  # numba compiles or loads its cache on import: only when running

    case = CASES[args.case]
    given = {k: v for k, v in vars(args).items()
             if k not in ("command", "case", "out", "resume", "quiet")}
    base = None
    if args.resume:
        path = args.out / output.CHECKPOINT
        if not path.exists():
            raise ValueError(f"resume: there is no checkpoint {path}")
        base = output.load_checkpoint(path)[1]["parameters"]
    cp, sp = _split(case, given, base)
    s = run(case, cp, sp, args.out, resume=args.resume, progress=not args.quiet)
    pps = s["particle_steps_per_second"]
    print(f"{s['case']}: {s['status']} at t = {s['t']:.6g} after {s['steps']} steps, "
          f"{s['wall_seconds']:.1f} s wall"
          + (f", {pps:.3g} particle-steps/s" if pps else "")
          + f"; binding time-step limit: {s['binding_limit']}")
    for key in ("linf_max", "l2_max", "E_k_end", "dissipation_peak", "dissipation_peak_t"):
        if key in s:
            print(f"  {key} = {s[key]:.6g}")
    print(f"  wrote {args.out}/: {', '.join(s['files'])}")
    if s["status"] == "unstable":
        print(f"unstable: {s['reason']}; last good checkpoint at t = {s['last_checkpoint_t']:.6g}"
              f" in {args.out / output.CHECKPOINT}", file=sys.stderr)
        return EXIT_UNSTABLE
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "list":
        _list()
        return 0
    try:
        return _run(args)
    except ValueError as err:  # bad input: a message, not a traceback
        print(f"error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())

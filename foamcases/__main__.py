"""Command line: python -m foamcases new | run | info | build-models."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import signal
import sys
from pathlib import Path

from outdirs import OutDirError

from . import process
from .caserecord import CaseRecord
from .dictionaries import CaseExistsError, CaseWriteError, write_case
from .initial import InitError, check_source
from .lock import LockError
from .ranges import RANGES
from .records import RecordError, read_record
from .runner import RunError, has_results, latest_time, run_case
from .spec import ALL_MODELS, PRESETS, CaseSpec, Resolution, SpecError

FIELD_TYPES = {f.name: f.type for f in dataclasses.fields(CaseSpec)}


def _parse_set(items: list[str]) -> dict[str, object]:
    out: dict[str, object] = {}
    for item in items:
        if "=" not in item:
            raise SpecError(f"--set takes NAME=VALUE, got {item!r}")
        key, val = item.split("=", 1)
        if key not in FIELD_TYPES or key == "resolution":
            names = ", ".join(k for k in FIELD_TYPES if k != "resolution")
            raise SpecError(f"--set: unknown parameter {key!r}; known: {names}")
        typ = str(FIELD_TYPES[key])
        if "str" in typ:
            out[key] = val
        elif typ.startswith("int"):
            out[key] = _number(key, val, int)
        else:
            out[key] = None if val.lower() == "none" and "None" in typ else \
                _number(key, val, float)
    return out


def _number(name: str, text: str, kind: type) -> object:
    """text as kind; SpecError naming the parameter and its range when it is not one."""
    try:
        v = kind(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise SpecError(f"{name} must be {what} in {RANGES.get(name, '(see --help)')}, got "
                        f"{text!r}") from None
    if kind is float and not math.isfinite(v):
        raise SpecError(f"{name} must be a finite number in {RANGES.get(name, '')}, got "
                        f"{text!r}")
    return v


def cmd_new(a: argparse.Namespace) -> int:
    kw: dict[str, object] = {
        "opening": a.opening, "model": a.model, "mesh": a.mesh, "np": a.np, "Re": a.re,
        "T_1": a.t1, "T_2": a.t2, "max_co": a.max_co, "dt": a.dt,
        "inlet_intensity": a.intensity, "write_interval_T": a.write_interval,
        "plane_series_T": a.plane_series, "wall_stats": True if a.wall_stats else None,
    }
    kw = {k: v for k, v in kw.items() if v is not None}
    kw.update(_parse_set(a.set or []))
    if a.resolution:
        texts = [x.strip() for x in a.resolution.split(",")]
        names = [f.name for f in dataclasses.fields(Resolution)]
        if len(texts) != len(names):
            raise SpecError(f"--resolution takes {len(names)} integers: {','.join(names)}")
        kw["resolution"] = Resolution(*(_number(f"resolution.{n}", x, int)
                                        for n, x in zip(names, texts, strict=True)))
    spec = CaseSpec(**kw)  # type: ignore[arg-type]
    print(f"Case {a.case_dir}: opening {spec.opening:g}, model {spec.model}, mesh "
          f"{spec.mesh_name}, {spec.cells} cells, {spec.np} rank(s)")
    init = check_source(spec, Path(a.map_from)) if a.map_from else None
    if init and a.force and Path(init.case).is_relative_to(Path(a.case_dir).resolve()):
        raise SpecError(f"--map-from {a.map_from} lies inside {a.case_dir}, which --force "
                        "would delete")
    write_case(spec, a.case_dir, force=a.force, init_from=init)
    if init:
        print(f"  starts from {init.case} at t = {init.time} (T = {init.T:.4g}), "
              "its fields mapped onto this mesh")
    d = spec.derived()
    print(f"  nu = {d['nu']:.4g}, S_d = {d['S_d']:.4g}, h = {d['h']:.4g} R, R_i = {d['R_i']:.4g} R,"
          f" L_c = {d['L_c']:g} R")
    print(f"  endTime t = {spec.end_time:g} (T_2 = {spec.T_2:g}), averaging from t = "
          f"{spec.start_average:g} (T_1 = {spec.T_1:g}), dt0 = {spec.dt_initial:.3g}, "
          f"about {spec.steps_from(float(init.time) if init else 0.0)} steps")
    print(f"  written; run with: python -m foamcases run {a.case_dir}   "
          f"(or: cd {a.case_dir} && ./Allrun)")
    return 0


def cmd_run(a: argparse.Namespace) -> int:
    process.install()  # for the whole command: a late Ctrl-C neither kills nor tracebacks
    info = run_case(Path(a.case_dir), resume=a.resume, force=a.force, progress=not a.quiet)
    print(json.dumps(info, indent=2))
    return 0


def _mesh_cells(case: Path) -> int | None:
    from . import foamio  # foamlib: imported by the command that reads the mesh only

    return foamio.cell_count(foamio.mesh_dir(case))


def cmd_info(a: argparse.Namespace) -> int:
    case = Path(a.case_dir)
    record = CaseRecord.read(case)
    spec = record.spec
    # The numbers the case was written with (a later version may derive them differently).
    d = record.derived.to_dict()
    if a.json:
        out = {"spec": spec.to_dict(), "derived": d, "mesh_cells": _mesh_cells(case),
               "latest_time": latest_time(case)}
        print(json.dumps(out, indent=2))
        return 0
    print(f"Case {case.resolve()} (foamcases {record.foamcases_version}, "
          f"created {record.created})")
    print("Parameters:")
    for k, v in spec.to_dict().items():
        print(f"  {k:18s} {v}")
    print("Derived:")
    for k, v in d.items():
        print(f"  {k:18s} {v:.6g}" if isinstance(v, float) else f"  {k:18s} {v}")
    init = record.init_from
    if init:
        print(f"Started from: {init.case} at t = {init.time} (T = {init.T:.4g})")
    cells = _mesh_cells(case)
    print(f"Mesh: {'not generated yet' if cells is None else f'{cells} cells'}"
          f" (stated {spec.cells})")
    t = latest_time(case)
    frac = t / spec.end_time
    print(f"Progress: latest time t = {t:g} (T = {t / spec.t_scale:.4g}) of {spec.end_time:g}"
          f" ({100 * frac:.1f} %)" + ("" if has_results(case) else ", not run yet"))
    run_json = case / "run.json"
    if run_json.exists():
        r = read_record(run_json)
        tot = r.get("total", r)
        try:
            print(f"Cost so far: {tot['steps']} steps, {tot['wall_s']:.1f} s wall, "
                  f"{tot['cpu_s']:.1f} core s, last status {r['status']}")
        except (KeyError, TypeError, ValueError):
            raise RecordError(f"{run_json} is damaged (no total cost and status in it): "
                              "restore it from a copy, or move it aside") from None
        if r.get("reason"):
            where = f"{r.get('log')}:{r['line']}" if r.get("line") else r.get("log")
            print(f"  {r['reason']} (see {case / where if where else case})")
    return 0


def cmd_build(argv: list[str]) -> int:
    from .build import main as build_main

    return build_main(argv)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m foamcases", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    n = sub.add_parser("new", help="generate a case directory")
    n.add_argument("case_dir")
    n.add_argument("--opening", type=float, help="port opening in (0, 1] (default 1.0)")
    n.add_argument("--model", choices=ALL_MODELS, help="LES model (default LDOEM)")
    n.add_argument("--mesh", choices=PRESETS, help="mesh preset (default coarse)")
    n.add_argument("--resolution", help="explicit cells n_t,n_ra,n_rb,n_rc,n_zl,n_zp,n_zc,n_ze")
    n.add_argument("--np", type=int, help="MPI ranks (default 1)")
    n.add_argument("--re", type=float, help="Reynolds number 2 R V_b / nu (default 1e5)")
    n.add_argument("--t1", type=float, help="start of averaging, T units (default 25)")
    n.add_argument("--t2", type=float, help="end time, T units (default 30)")
    n.add_argument("--max-co", type=float, help="max Courant number (default 0.8)")
    n.add_argument("--dt", type=float, help="time step in t units (default: from --max-co)")
    n.add_argument("--intensity", type=float, help="inlet turbulence intensity (default 0)")
    n.add_argument("--write-interval", type=float, help="write interval in T units (default 1)")
    n.add_argument("--wall-stats", action="store_true",
                   help="wallShearStress and yPlus every step, averaged from T_1")
    n.add_argument("--plane-series", type=float, metavar="T",
                   help="write the planes z_1 and z_3 every T (T units) from T_1")
    n.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="any other CaseSpec parameter, e.g. --set L_e=6")
    n.add_argument("--map-from", metavar="SRC_CASE",
                   help="start from the latest fields of another case of the same geometry "
                        "(mapFields -consistent), e.g. a shared spin-up")
    n.add_argument("--force", action="store_true", help="replace an existing directory")
    n.set_defaults(func=cmd_new)
    r = sub.add_parser("run", help="mesh and run a case (Allrun with progress)")
    r.add_argument("case_dir")
    r.add_argument("--resume", action="store_true", help="continue from the latest time")
    r.add_argument("--force", action="store_true", help="delete earlier results and restart")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=cmd_run)
    i = sub.add_parser("info", help="parameters, derived numbers, cell count, progress")
    i.add_argument("case_dir")
    i.add_argument("--json", action="store_true")
    i.set_defaults(func=cmd_info)
    sub.add_parser("build-models", help="compile the project's DOEM and MSM library",
                   add_help=False)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "build-models":
        return cmd_build(argv[1:])
    a = parser().parse_args(argv)
    try:
        return a.func(a)
    except (SpecError, CaseExistsError, FileNotFoundError, NotImplementedError, InitError,
            OutDirError, RecordError, LockError, CaseWriteError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except RunError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:  # process.Interrupted too (a SIGTERM)
        signum = getattr(exc, "signum", signal.SIGINT)
        what = {"run": "the solver was stopped and run.json records the run; continue with "
                       f"`python -m foamcases run {a.case_dir} --resume`",
                "new": f"{a.case_dir or 'CASE_DIR'} is left as it was"}.get(a.cmd, "stopped")
        print(f"error: interrupted by {signal.Signals(signum).name}: {what}", file=sys.stderr)
        return 128 + signum
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        print(f"error: cannot access{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

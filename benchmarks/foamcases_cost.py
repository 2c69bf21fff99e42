"""pisoFoam cost per time step and per cell-step on each mesh preset, serial and on 2 ranks,
and the core hours of a run from T = 0 to T_2 (measured per-step cost x estimated steps).

    python benchmarks/foamcases_cost.py [--presets tiny,coarse,medium] [--steps 40] [--ranks 1,2]
        [--developed SRC_CASE] [--out NAME] [--decompose 64]

The resolved family (--presets res1,res2,res3 --out foamcases_cost_resolved) is meshed with
its local refinement; --decompose N also splits the finest measured mesh into N ranks with
decomposePar (hierarchical) and tabulates the cells per rank, for a cluster run.

Writes benchmarks/results/foamcases_cost.md and .csv. Each run starts from the generated
initial state, or with --developed from a developed flow (the latest fields of SRC_CASE, a
case of the default geometry, mapped onto each mesh: the pressure solver then works as hard as
in a real run, and the Courant numbers are those of a real run), at the fixed time step of
CaseSpec.dt_initial; the first 5 steps (start-up, first GAMG agglomeration) are left out of the
per-step cost.
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import shutil
import signal
import sys
import tempfile
from pathlib import Path

from foamcases.dictionaries import write_case
from foamcases.errors import RunError
from foamcases.initial import InitError, check_source, map_fields, source_time
from foamcases.runner import _run_simple, build_mesh, run_solver
from foamcases.spec import PRESETS, RESOLVED_PRESETS, CaseSpec

RESULTS = Path(__file__).resolve().parent / "results"
SKIP = 5


def measure(preset: str, ranks: int, steps: int, model: str, workdir: Path,
            developed: Path | None = None) -> dict:
    base = CaseSpec(mesh=preset, model=model)
    dt = base.dt_initial
    t0 = float(source_time(developed)) / base.t_scale if developed else 0.0
    t2 = t0 + (steps * dt) / base.t_scale
    spec = CaseSpec(mesh=preset, model=model, np=ranks, dt=dt, T_1=t0, T_2=t2,
                    write_interval_T=t2 - t0)
    init = check_source(spec, developed) if developed else None
    case = write_case(spec, workdir / f"{preset}_{model}_np{ranks}", force=True, init_from=init)
    quiet = lambda s: None  # noqa: E731
    build_mesh(case, spec, quiet)
    if init:
        map_fields(case, init, _run_simple, quiet)
    if ranks > 1:
        _run_simple(case, "decomposePar", ["decomposePar"], quiet)
    res = run_solver(case, spec, progress=False, log_fn=quiet)
    text = res.log.read_text()
    ex = [float(x) for x in re.findall(r"^ExecutionTime = (\S+) s", text, re.M)]
    ck = [float(x) for x in re.findall(r"ClockTime = (\S+) s", text, re.M)]
    n = len(ex) - SKIP
    per_step = (ex[-1] - ex[SKIP - 1]) / n
    # ClockTime has whole seconds: use it only over a long enough span. MPI ranks busy-wait,
    # so the master's ExecutionTime is close to wall time anyway.
    span = ck[-1] - ck[SKIP - 1]
    wall_step = span / n if span >= 20 else per_step
    where = courant_peak(case, dt)
    shutil.rmtree(case)
    full = CaseSpec(mesh=preset, model=model)
    return {
        "preset": preset, "model": model, "ranks": ranks, "cells": spec.cells,
        "steps_timed": n, "s_per_step": per_step,
        "core_s_per_cell_step": per_step * ranks / spec.cells,
        "wall_s_per_step": wall_step, "dt": dt,
        "steps_T0_T2": full.steps_estimate,
        "core_h_T0_T2": per_step * ranks * full.steps_estimate / 3600,
        "core_h_T25_T30": per_step * ranks * full.steps_estimate * (5 / 30) / 3600,
        "wall_min_T25_T30": wall_step * full.steps_estimate * (5 / 30) / 60,
        "co_max": res.co_max_seen,
        "co_peak_at": where,
        "core_h_per_T": per_step * ranks * (base.t_scale / dt) / 3600,
        "wall_h_per_T": wall_step * (base.t_scale / dt) / 3600,
        "basis": "measured" + (" (developed flow)" if developed else ""),
    }


def courant_peak(case: Path, dt: float) -> str:
    """Where the largest cell Courant number of the last written field is: (r, z) / R."""
    import numpy as np

    from analysis.facelayers import read_internal_field, read_polymesh

    quiet = lambda s: None  # noqa: E731
    if (case / "processor0").exists():
        _run_simple(case, "reconstructPar", ["reconstructPar", "-latestTime"], quiet)
    _run_simple(case, "CourantNo", ["postProcess", "-func", "CourantNo", "-latestTime"], quiet)
    mesh = read_polymesh(case)
    last = max((p for p in case.iterdir() if re.fullmatch(r"[0-9.e+-]+", p.name)),
               key=lambda p: float(p.name))
    co = read_internal_field(last / "Co", len(mesh.cell_centres))
    c = mesh.cell_centres[int(np.argmax(co))]
    return f"Co {co.max():.2f} at r {np.hypot(c[0], c[1]):.2f}, z {c[2]:.2f}"


def decompose(preset: str, ranks: int, workdir: Path) -> list[str]:
    """decomposePar of a preset's mesh into `ranks` (hierarchical): cells per rank."""
    import numpy as np

    spec = CaseSpec(mesh=preset, np=ranks)
    case = write_case(spec, workdir / f"{preset}_decompose{ranks}", force=True)
    quiet = lambda s: None  # noqa: E731
    build_mesh(case, spec, quiet)
    log = _run_simple(case, "decomposePar", ["decomposePar", "-force"], quiet)
    text = log.read_text()
    cells = np.array([int(x) for x in re.findall(r"Number of cells = (\d+)", text)])
    # indented: one line per rank; the unindented one after them is the total
    shared = np.array([int(x) for x in
                       re.findall(r"^[ \t]+Number of processor faces = (\d+)", text, re.M)])
    total = re.search(r"^Number of processor faces = (\d+)", text, re.M)
    method = re.search(r"^method\s+(\w+);", (case / "system/decomposeParDict").read_text(),
                       re.M)
    shutil.rmtree(case)
    return [f"`decomposePar` of {preset} ({spec.cells} cells) into {ranks} ranks "
            f"({method.group(1) if method else '?'}): {len(cells)} subdomains, cells per rank "
            f"{cells.min()}-{cells.max()} (mean {cells.mean():.0f}, imbalance "
            f"{cells.max() / cells.mean() - 1:.1%}), processor faces per rank "
            f"{shared.min() if shared.size else 0}-{shared.max() if shared.size else 0} "
            f"({total.group(1) if total else '?'} in all)."]


def _measured(row: dict) -> bool:
    return row["basis"].startswith("measured")


def main() -> int:
    """0 when every measurement ran; 1 when a run failed, 2 for a refused parameter, 128 +
    the signal when interrupted (the table is not written then)."""
    from foamcases.spec import SpecError

    try:
        _main()
    except (RunError, InitError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"error: interrupted by {signal.Signals(signum).name}", file=sys.stderr)
        return 128 + signum
    return 0


def _main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--presets", default="tiny,coarse,medium")
    ap.add_argument("--ranks", default="1,2")
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--model", default="LDOEM")
    ap.add_argument("--models", default="OEM,LDOEM,DOEM,MSM",
                    help="models compared on --models-preset (empty: skip)")
    ap.add_argument("--models-preset", default="coarse")
    ap.add_argument("--developed", type=Path, help="map this case's latest fields first")
    ap.add_argument("--rows-from", type=Path,
                    help="tabulate the rows a previous run printed to this log (no new run)")
    ap.add_argument("--out", default="foamcases_cost", help="results/<out>.md and .csv")
    ap.add_argument("--machine", default="quiet machine",
                    help="the machine's state when --rows-from's run was taken")
    ap.add_argument("--decompose", type=int, default=0,
                    help="also decompose the finest measured preset into this many ranks")
    a = ap.parse_args()
    rows = []
    work = Path(tempfile.mkdtemp(prefix="foamcost"))
    if a.rows_from:
        import ast

        rows = [ast.literal_eval(s) for s in a.rows_from.read_text().splitlines()
                if s.startswith("{'preset'")]
        for r in rows:  # rows logged before these columns existed
            steps_per_T = CaseSpec().t_scale / r["dt"]
            r.setdefault("co_peak_at", "")
            r.setdefault("core_h_per_T", r["s_per_step"] * r["ranks"] * steps_per_T / 3600)
            r.setdefault("wall_h_per_T", r["wall_s_per_step"] * steps_per_T / 3600)
    for preset in a.presets.split(",") if not a.rows_from else []:
        for ranks in (int(r) for r in a.ranks.split(",")):
            steps = a.steps if preset != "medium" else max(SKIP + 10, a.steps // 2)
            row = measure(preset, ranks, steps, a.model, work, a.developed)
            print(row, flush=True)
            rows.append(row)
    # Presets too big to run here: extrapolate from the largest measured per-cell-step cost.
    measured = {r["preset"] for r in rows}
    # Extrapolate within the measured family only: the resolved meshes' split cells cost
    # more per cell-step than the uniform presets' hexahedra.
    family = RESOLVED_PRESETS if measured & set(RESOLVED_PRESETS) else \
        tuple(p for p in PRESETS if p not in RESOLVED_PRESETS)
    for preset in family:
        if preset in measured:
            continue
        for ranks in (1, 2):
            ref = max((r for r in rows if r["ranks"] == ranks and _measured(r)),
                      key=lambda r: r["cells"])
            full = CaseSpec(mesh=preset, model=a.model)
            per_step = ref["core_s_per_cell_step"] * full.cells / ranks
            rows.append({
                "preset": preset, "model": a.model, "ranks": ranks, "cells": full.cells,
                "steps_timed": 0, "s_per_step": per_step,
                "core_s_per_cell_step": ref["core_s_per_cell_step"], "wall_s_per_step": per_step,
                "dt": full.dt_initial, "steps_T0_T2": full.steps_estimate,
                "core_h_T0_T2": per_step * ranks * full.steps_estimate / 3600,
                "core_h_T25_T30": per_step * ranks * full.steps_estimate * (5 / 30) / 3600,
                "wall_min_T25_T30": per_step * full.steps_estimate * (5 / 30) / 60,
                "co_max": None, "co_peak_at": "",
                "core_h_per_T": per_step * ranks * (full.t_scale / full.dt_initial) / 3600,
                "wall_h_per_T": per_step * (full.t_scale / full.dt_initial) / 3600,
                "basis": f"extrapolated from {ref['preset']}",
            })
    RESULTS.mkdir(exist_ok=True)
    with (RESULTS / f"{a.out}.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    lines = [
        "# pisoFoam cost per preset (Debian OpenFOAM v1912, this 2-core machine)",
        "",
        f"Model {a.model}; command: `python benchmarks/foamcases_cost.py`. Steps after the first "
        f"{SKIP} timed from the solver's ExecutionTime; the time step is the start time step of "
        "max Co = 0.8 (CaseSpec.dt_initial; pisoFoam's step is fixed), so the step counts to T_2 "
        "are those of a real run"
        + (f", started from the developed flow of `{a.developed}` mapped onto each mesh"
           if a.developed else "")
        + (f". Rows tabulated from the log of that run, `{a.rows_from.name}` ({a.machine})."
           if a.rows_from else f". Load average at the end: {os.getloadavg()[0]:.1f} (2 cores)."),
        "",
        "| preset | cells | ranks | s/step | core µs/cell-step | dt | max Co | steps T=0..30 "
        "| core h T=0..30 | core h T=25..30 | wall min T=25..30 | core h per T | wall h per T "
        "| largest cell Co (last field) | basis |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['preset']} | {r['cells']} | {r['ranks']} | {r['s_per_step']:.4g} | "
            f"{1e6 * r['core_s_per_cell_step']:.3g} | {r['dt']:.3g} | "
            f"{'-' if r['co_max'] is None else format(r['co_max'], '.2f')} | {r['steps_T0_T2']} | "
            f"{r['core_h_T0_T2']:.3g} | {r['core_h_T25_T30']:.3g} | "
            f"{r['wall_min_T25_T30']:.3g} | {r['core_h_per_T']:.3g} | {r['wall_h_per_T']:.3g} | "
            f"{r.get('co_peak_at', '')} | {r['basis']} |")
    serial = {r["preset"]: r for r in rows if r["ranks"] == 1 and _measured(r)}
    par = {r["preset"]: r for r in rows if r["ranks"] == 2 and _measured(r)}
    lines += ["", "Speed-up on 2 ranks (wall time per step, serial / parallel): " + ", ".join(
        f"{p} {serial[p]['wall_s_per_step'] / par[p]['wall_s_per_step']:.2f}x"
        for p in serial if p in par) + "."]
    if a.models:
        from foamcases.build import build_models

        build_models(log=lambda s: None)
        mrows = [measure(a.models_preset, 1, a.steps, m, work, a.developed)
                 for m in a.models.split(",")]
        ref = next((r for r in mrows if r["model"] == "OEM"), mrows[0])
        lines += ["", f"## LES models on the {a.models_preset} preset, serial", "",
                  "| model | s/step | relative to OEM |", "|---|---:|---:|"]
        lines += [f"| {r['model']} | {r['s_per_step']:.4g} | "
                  f"{r['s_per_step'] / ref['s_per_step']:.2f} |" for r in mrows]
    if a.decompose:
        finest = max((r for r in rows if _measured(r)), key=lambda r: r["cells"])["preset"]
        lines += [""] + decompose(finest, a.decompose, work)
    (RESULTS / f"{a.out}.md").write_text("\n".join(lines) + "\n")
    shutil.rmtree(work, ignore_errors=True)
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())

"""Run the study one case at a time and keep each run's results in study/runs/<name>/.

    python -m study.run_study [--mesh tiny|coarse] [--only NAME,...] [--force] [--cases DIR]
                              [--results DIR]

A run whose study/runs/<mesh>/<name>/summary.json (or stability.json, failure.json) exists
is skipped unless --force, so an interrupted study continues where it stopped. Cases (meshes,
time directories) live in --cases/<mesh>/<name>, outside git; only the analysis output is
kept here. A run's results directory is replaced only when it carries study_run.json (outdirs,
tool "study"), and through a temporary sibling, so a failure part-way keeps the old results.
SIGINT or SIGTERM (outdirs.interrupts) stops the running case (its solver is stopped and
waited for; the case is kept and resumes) and exits with 130 or 143; later signals are
ignored, so that they cannot cut the stopping short.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import signal
import sys
from pathlib import Path

import outdirs
from analysis.report import write_report_into
from foamcases.caserecord import CaseRecord, InitFrom
from foamcases.dictionaries import write_case
from foamcases.initial import InitError, check_source
from foamcases.lock import LockError
from foamcases.models import model as les_model
from foamcases.records import RecordError, read_record
from foamcases.runner import RunError, run_case
from foamcases.spec import CELLS_PER_RANK_MIN, PRESET_SCALE, CaseSpec, Resolution, SpecError
from outdirs import interrupts

from . import publish
from .plan import NP, Run, plan

STUDY = Path(__file__).resolve().parent
RUNS = STUDY / "runs"
LOG_TAIL = 60
# The extra samples of the flow-feature measures (docs/measures.md), for every study case
# from its start; they leave the flow as it is, so a case written without them resumes.
SAMPLING = {"wall_stats": True, "plane_series_T": 0.02}


def spec_of(run: Run) -> CaseSpec:
    base = CaseSpec(opening=run.opening, model=run.model, mesh=run.preset or run.mesh, np=1,
                    T_1=run.T_1, T_2=run.T_2, max_co=run.max_co, write_interval_T=run.write_T,
                    inlet_intensity=run.intensity, **SAMPLING)
    if not (run.preset or run.mesh not in PRESET_SCALE or run.scale == PRESET_SCALE[run.mesh]):
        base = dataclasses.replace(base, resolution=Resolution.from_scale(run.scale, base))
    # NP ranks where the mesh has the cells for them (the smallest ladder meshes run serially)
    return dataclasses.replace(base, np=max(1, min(NP, base.cells // CELLS_PER_RANK_MIN)))


def _same_flow(a: CaseSpec, b: CaseSpec) -> bool:
    """Equal but for the extra samples (SAMPLING)."""
    return dataclasses.replace(a, **{k: getattr(b, k) for k in SAMPLING}) == b


def done(out: Path) -> bool:
    return any((out / f).exists() for f in ("summary.json", "stability.json", "failure.json"))


def keep(case: Path, out: Path, extra: dict) -> None:
    """What a run leaves in git: its case.json, run.json, the solver log's tail, and of the
    analysis report what study/publish.py keeps (scalars and series, not fields)."""
    for f in ("case.json", "run.json"):
        if (case / f).exists():
            shutil.copy2(case / f, out / f)
    logs = sorted(case.glob("log.pisoFoam*"), key=lambda p: p.stat().st_mtime)
    if logs:
        lines = logs[-1].read_text(errors="replace").splitlines()
        (out / "log_tail.txt").write_text("\n".join(lines[-LOG_TAIL:]) + "\n")
    shrink_pngs(out)
    # the figures the study keeps, the series thinned and rounded: a run stays small in git
    publish.trim(out, extra)
    (out / "study_run.json").write_text(json.dumps(extra, indent=2) + "\n")


def shrink_pngs(folder: Path, colours: int = 128) -> None:
    """Re-save a run's figures with a palette of `colours`: about 2.5 times smaller, so the
    whole study stays within its size budget in git (30 MB); the plots look the same."""
    from PIL import Image

    for f in folder.glob("*.png"):
        with Image.open(f) as im:
            if im.mode == "P":
                continue  # already shrunk
            q = im.convert("RGB").quantize(colors=colours, method=Image.Quantize.MEDIANCUT)
        q.save(f, optimize=True)


def run_one(run: Run, cases: Path, force: bool, reanalyse: bool = False,
            runs_dir: Path = RUNS) -> None:
    out = runs_dir / run.key
    case = cases / run.key
    spec = spec_of(run)
    if case.is_symlink() and case.resolve().name != run.name:
        # The analysis names a case's results after its real folder: the study would publish
        # them under a name that its README cannot read. (A source, map_from, may be a link.)
        raise SystemExit(f"error: {case} links to {case.resolve()}: its results would be "
                         f"named {case.resolve().name}, not {run.name}; give the case a folder "
                         f"of the run's name (a copy with hard links: cp -al TARGET {case})")
    # before the run, not after hours of it: results can go nowhere but the study's own place
    outdirs.check_replaceable(out, f"results of {run.key}", "study", force=True)
    if reanalyse:
        # Only the analysis: never the solver, and the source need not exist any more.
        if not _finished(case):
            print(f"[{run.key}] no finished case in {cases}: skipped")
            return
        # as written: the analysis of a finished run, whose parameters met the ranges then
        rec = CaseRecord.read(case, strict=False)
        _publish(run, spec, case, out, rec.init_from, None, None)
        return
    if done(out) and not force:
        print(f"[{run.key}] done before: {out} (pass --force to re-run)")
        return
    init = check_source(spec, cases / run.map_from) if run.map_from else None
    print(f"[{run.key}] {run.kind}: opening {run.opening:g}, {run.model}, {spec.cells} cells, "
          f"max Co {run.max_co:g}, T {init.T if init else 0:.4g} -> {run.T_2:g}"
          + (f" from {run.map_from}" if run.map_from else ""), flush=True)
    resume = False
    if case.exists() and any(case.iterdir()):
        rec = CaseRecord.read(case) if (case / "case.json").exists() else None
        # the same model class too: a DOEM case written when DOEM was dynamicGlobalKEqn (now
        # DOEMvw) is not continued as the source's dynOneEqEddy
        same = rec is not None and _same_flow(rec.spec, spec) and \
            _same_source(rec.init_from, init) and \
            rec.les_model.openfoam_type == les_model(spec.model).foam_type
        if same and not force:
            resume = True  # an interrupted (or finished, not yet analysed) run: continue it
        elif not force:
            raise SystemExit(f"error: {case} holds another case (or no case.json); pass "
                             "--force to replace it")
    if not resume:
        write_case(spec, case, force=True, init_from=init)
    failure = None
    info = None
    try:
        if not _finished(case):
            info = run_case(case, resume=resume, progress=True)
            if info.get("status") == "interrupted":  # the runner took the signal itself
                raise interrupts.Interrupted(int(info.get("signal") or signal.SIGINT))
    except RunError as exc:
        # The solver's own failure (divergence) is a result of the study, recorded and shown;
        # anything else (mesh, mapping, set-up) is an error that stops the study.
        if run.kind == "spinup" or not exc.log.name.startswith("log.pisoFoam"):
            raise
        print(f"[{run.key}] the solver failed: {exc}", flush=True)
        failure = {"reason": exc.reason, "log": exc.log.name, "line": exc.line}
    _publish(run, spec, case, out, init, info, failure)


def status(run: Run, cases: Path, runs_dir: Path = RUNS) -> str:
    """What --list shows of a run: its results, or how far its case got."""
    out = runs_dir / run.key
    if (out / "failure.json").exists():
        return "failed (results kept)"
    if (out / "stability.json").exists():
        return json.loads((out / "stability.json").read_text())["outcome"]
    if (out / "summary.json").exists():
        return "done"
    case = cases / run.key
    if not (case / "case.json").exists():
        return "not started"
    from foamcases.runner import latest_time

    t = latest_time(case)
    spec = CaseRecord.read(case).spec
    return f"case at T = {t / spec.t_scale:.3g} (resumes)" if t else "case written"


def _finished(case: Path) -> bool:
    rj = case / "run.json"
    return rj.exists() and read_record(rj).get("status") == "finished"


def _same_source(a: InitFrom | None, b: InitFrom | None) -> bool:
    # By the source's folder name and time: a moved --cases folder is still the same study.
    if a is None or b is None:
        return a is b
    return Path(a.case).name == Path(b.case).name and a.time == b.time


def _publish(run: Run, spec: CaseSpec, case: Path, out: Path, init: InitFrom | None,
             info: dict | None, failure: dict | None) -> None:
    """Write the run's results into a temporary sibling of out, then swap them in
    (outdirs.replacing): old results survive a crash or an interrupt, and a directory that is
    not a study run's results (no study_run.json) is never replaced."""
    extra = {"name": run.name, "mesh": run.mesh, "kind": run.kind, "scale": run.scale,
             "in_ladder": run.in_ladder, "max_co": run.max_co, "map_from": run.map_from,
             "T_start": init.T if init else 0.0, "T_1": run.T_1, "T_2": run.T_2}
    # force: the driver decided to (re)publish this run; outdirs still refuses a foreign one
    with outdirs.replacing(out, f"results of {run.key}", "study", force=True) as tmp:
        if run.kind != "stability" and failure is not None:
            st = stability_record(case, spec, info, failure)
            keep(case, tmp, {**extra, **st})
            (tmp / "failure.json").write_text(json.dumps({**extra, **st}, indent=2) + "\n")
            msg = f"failed at T = {st['T_reached']:.4g}: {failure['reason']}"
        elif run.kind == "stability":
            st = stability_record(case, spec, info, failure)
            keep(case, tmp, {**extra, **st})
            (tmp / "stability.json").write_text(json.dumps({**extra, **st}, indent=2) + "\n")
            msg = f"{st['outcome']}: max Co {st['co_max']}"
        else:
            # a study run's results are also an analysis report (its marker too)
            write_report_into([case], tmp)
            keep(case, tmp, extra)
            msg = f"results in {out}"
    print(f"[{run.key}] {msg}", flush=True)


def stability_record(case: Path, spec: CaseSpec, info: dict | None, failure: dict | None) -> dict:
    from foamcases.logs import LogState

    st = LogState()
    log = case / (failure["log"] if failure else "log.pisoFoam")
    if log.exists():
        for line in log.read_text(errors="replace").splitlines():
            st.feed(line)
    stable = failure is None and (info is None or info["status"] == "finished")
    return {
        "outcome": "stable" if stable else "failed",
        "failure": failure if failure or stable else {"reason": "stopped before T_2",
                                                       "log": log.name, "line": None},
        "dt": spec.dt_initial,
        "steps": st.steps,
        "T_reached": (st.time or 0.0) / spec.t_scale,
        "co_max": st.co_max_seen,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--mesh", default="tiny", help="study mesh preset (tiny or coarse)")
    p.add_argument("--only", help="comma-separated run names, or mesh/name (their sources "
                   "must exist)")
    p.add_argument("--force", action="store_true",
                   help="re-run the study mesh's runs that have results (deletes their "
                   "cases; a finer study keeps the tiny spin-ups it starts from)")
    p.add_argument("--reanalyse", action="store_true",
                   help="only redo the analysis of runs whose cases finished (no solver run)")
    p.add_argument("--cases", default=str(STUDY / "cases"), help="where the cases are run")
    p.add_argument("--results", default=str(RUNS),
                   help="where each run's results go (<results>/<mesh>/<run>/)")
    p.add_argument("--list", action="store_true", help="print the plan and exit")
    a = p.parse_args(argv)
    runs_dir = Path(a.results)
    runs = plan(a.mesh)
    if a.list:
        for r in runs:
            print(f"{r.key:22s} {r.kind:9s} opening {r.opening:<4g} {r.model:6s} n {r.scale:<5g}"
                  f" Co {r.max_co:<4g} T {r.T_1:g}-{r.T_2:g} from {r.map_from or '-':18s} "
                  f"{status(r, Path(a.cases), runs_dir)}")
        return 0
    if a.only:
        names = set(a.only.split(","))
        unknown = names - {r.name for r in runs if r.mesh == a.mesh} - {r.key for r in runs}
        if unknown:
            print(f"error: --only: unknown run(s) {', '.join(sorted(unknown))}", file=sys.stderr)
            return 2
        runs = [r for r in runs if r.key in names or (r.mesh == a.mesh and r.name in names)]
    cases = Path(a.cases)
    cases.mkdir(parents=True, exist_ok=True)
    # The first signal raises Interrupted (a KeyboardInterrupt: the foamcases runner stops its
    # solver on it); later ones are counted only. The caller's handlers come back after.
    old = {s: signal.getsignal(s) for s in interrupts.SIGNALS}
    interrupts.install()
    current = None
    try:
        for i, r in enumerate(runs):
            current = r
            print(f"== run {i + 1}/{len(runs)}", flush=True)
            # --force re-runs the study mesh's runs; the tiny spin-ups a finer study starts
            # from belong to the tiny study too and are re-run only by the tiny study's --force.
            run_one(r, cases, a.force and not a.reanalyse and r.mesh == a.mesh, a.reanalyse,
                    runs_dir)
    except KeyboardInterrupt as exc:  # interrupts.Interrupted, with its signum
        for s in interrupts.SIGNALS:  # a later signal must not turn the exit into a traceback
            signal.signal(s, signal.SIG_IGN)
        signum = interrupts.signal_of(exc)
        where = f" during {current.key}; its case {cases / current.key} is kept" if current \
            else ""
        print(f"interrupted by {signal.Signals(signum).name}{where}; results published so "
              "far are kept (make study-resume continues)", file=sys.stderr, flush=True)
        old = {}  # signals stay ignored until the process exits: a late one must not kill it
        return 128 + signum
    except (outdirs.OutDirError, LockError, RecordError, InitError, SpecError,
            FileNotFoundError) as exc:
        # a foreign directory, a case in use, a damaged record, a missing or unusable source
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except RunError as exc:  # a step that is not the solver failed (mesh, mapping, set-up)
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    return 0


if __name__ == "__main__":
    sys.exit(main())

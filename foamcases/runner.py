"""Run a case's Allrun steps with progress, failure detection and resume; keep what was written."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .caserecord import CaseRecord, InitFrom
from .errors import RunError
from .foamenv import foam_env
from .history import History, entry_from_log
from .initial import InitError, field_file_problem, is_mapped, map_fields
from .lock import case_lock
from .logs import DIVERGED_RESIDUAL, LogState, parse_log
from .paths import check_foam_path
from .process import armed, interruptions, raise_pending, start, stop
from .resolved import MARKER, mesh_done, mesh_steps
from .spec import CaseSpec

if TYPE_CHECKING:
    import numpy as np


def require_openfoam() -> None:
    if shutil.which("pisoFoam") is None or shutil.which("blockMesh") is None:
        raise RunError(
            "OpenFOAM not found on PATH: install Debian's package (`apt-get install openfoam`, "
            "or `make setup`)",
            Path("-"),
        )


def time_dirs(case: Path) -> list[float]:
    out = []
    for d in case.iterdir():
        if d.is_dir():
            try:
                out.append(float(d.name))
            except ValueError:
                pass
    return sorted(out)


def latest_time(case: Path) -> float:
    """The latest written time, serial or decomposed."""
    times = time_dirs(case)
    p0 = case / "processor0"
    if p0.is_dir():
        times += time_dirs(p0)
    return max(times) if times else 0.0


def has_results(case: Path) -> bool:
    return (
        latest_time(case) > 0
        or (case / "processor0").exists()
        or (case / "postProcessing").exists()
        or (case / "log.pisoFoam").exists()
    )


# Called with (old name, new name) when a log is moved aside: run_case renames the run.json
# entries that name it.
LOG_MOVED: list[Callable[[str, str], None]] = []


def _next_log(case: Path, name: str) -> Path:
    """log.NAME, moving an older one to log.NAME.1, .2, ... so nothing is lost."""
    log = case / f"log.{name}"
    if log.exists():
        i = 1
        while (case / f"log.{name}.{i}").exists():
            i += 1
        moved = case / f"log.{name}.{i}"
        log.rename(moved)
        for hook in LOG_MOVED:
            hook(log.name, moved.name)
    return log


def _exit_text(rc: int) -> str:
    if rc < 0:
        sig = signal.Signals(-rc)
        what = ", a floating point exception" if sig == signal.SIGFPE else ""
        return f"exited with code {rc} (ended by {sig.name}{what}, not by this runner)"
    return f"exited with code {rc}"


# Below this share of the file system (and at most 64 MB) free, a failed write is most
# likely a full disk.
FULL_DISK_SHARE, FULL_DISK_BYTES = 0.05, 64 * 1024 * 1024


def _cause(case: Path, fatal: str | None) -> str:
    """What a failed step's log and the file system say: the FOAM FATAL message's first lines
    and, when the disk is (nearly) full, that."""
    parts = [p for p in (fatal or "").split(" | ")
             if p and not p.startswith(("From function", "in file", "FOAM exiting"))]
    out = ": " + " ".join(parts[:3]) if parts else ""
    try:
        st = os.statvfs(case)
        free, size = st.f_bavail * st.f_frsize, st.f_blocks * st.f_frsize
    except OSError:
        return out
    if free < min(FULL_DISK_BYTES, FULL_DISK_SHARE * size):
        out += f"; the file system of {case} is full ({free // 1024} kB free)"
    return out


def _run_simple(case: Path, name: str, cmd: list[str], log_fn: Callable[[str], None]) -> Path:
    log = _next_log(case, name)
    log_fn(f"  {name}: {' '.join(cmd)}  > {log.name}")
    with log.open("w") as fh:
        proc = start(cmd, case, fh, foam_env())
    try:
        rc = proc.wait()
    except BaseException as exc:
        # Interrupted: the same signal to the step's whole session; anything else: SIGTERM.
        stop(proc, getattr(exc, "signum", signal.SIGTERM))
        raise
    text = log.read_text(errors="replace")
    if rc != 0 or "FOAM FATAL" in text:
        line = next((i + 1 for i, s in enumerate(text.splitlines()) if "FOAM FATAL" in s), None)
        raise RunError(f"{name} {_exit_text(rc)}{_cause(case, parse_log(text).fatal)}", log,
                       line)
    return log


@dataclass
class SolverResult:
    steps: int
    end_time: float
    wall_s: float
    cpu_s: float
    co_max_seen: float
    ended: bool
    log: Path
    dt: float


def run_solver(
    case: Path,
    spec: CaseSpec,
    progress: bool = True,
    co_limit: float | None = None,
    log_fn: Callable[[str], None] = print,
) -> SolverResult:
    """pisoFoam (serial or mpirun), watched: stops on FOAM FATAL, NaN or a Courant runaway."""
    if co_limit is None:
        # pisoFoam runs at a fixed step: a Courant number several times the design value
        # means the flow is blowing up, not just a gust.
        co_limit = max(3.0, 5.0 * spec.max_co) if spec.dt is None else 10.0
    cmd = ["pisoFoam"]
    if spec.np > 1:
        cmd = ["mpirun", "-np", str(spec.np), "pisoFoam", "-parallel"]
    log = _next_log(case, "pisoFoam")
    start_t = latest_time(case)
    end_t = spec.end_time
    log_fn(f"  pisoFoam: {' '.join(cmd)}  > {log.name}  (t = {start_t:g} -> {end_t:g})")
    bar = None
    if progress:
        import sys

        from tqdm import tqdm

        # Off a terminal (CI logs) a line every few seconds is enough.
        every = 0.1 if sys.stderr.isatty() else 5.0
        fmt = "{l_bar}{bar}| t {n:.4g}/{total:.4g} [{elapsed}<{remaining}]{postfix}"
        bar = tqdm(total=round(end_t - start_t, 10), unit="t", desc="pisoFoam",
                   dynamic_ncols=True, mininterval=every, bar_format=fmt)
    st = LogState()
    t0 = time.monotonic()
    with log.open("w") as fh:
        proc = start(cmd, case, fh, foam_env())
    failure: tuple[str, int | None] | None = None
    try:
        with log.open("r", errors="replace") as reader:
            buf = ""
            while True:
                chunk = reader.read()
                if chunk:
                    buf += chunk
                    *lines, buf = buf.split("\n")
                    for line in lines:
                        st.feed(line)
                if st.fatal and st.lines - (st.fatal_line or 0) >= 8 or (
                        st.fatal and proc.poll() is not None):
                    failure = (f"pisoFoam stopped: {st.fatal}", st.fatal_line)
                elif st.nan_line is not None:
                    failure = (f"the solution diverged (NaN/Inf or a solver residual above "
                               f"{DIVERGED_RESIDUAL:g}): {st.nan_text}", st.nan_line)
                elif st.co_max is not None and st.co_max > co_limit:
                    failure = (
                        f"Courant number ran away: max Co = {st.co_max:.3g} > {co_limit:g} at "
                        f"t = {st.time}", st.lines)
                if failure:
                    stop(proc)
                    break
                if bar is not None and st.time is not None:
                    bar.n = round(min(st.time, end_t) - start_t, 10)
                    co = f"{st.co_max:.3g}" if st.co_max is not None else "-"
                    bar.set_postfix_str(f"T={st.time / spec.t_scale:.4g} Co={co} "
                                        f"steps={st.steps}", refresh=False)
                    bar.update(0)
                if proc.poll() is not None and not chunk:
                    # Drain what the solver wrote last.
                    rest = buf + reader.read()
                    for line in rest.split("\n"):
                        st.feed(line)
                    break
                time.sleep(0.3)
    except BaseException as exc:
        # Interrupted: the same signal to mpirun and every rank; anything else: SIGTERM.
        stop(proc, getattr(exc, "signum", signal.SIGTERM))
        raise
    finally:
        if bar is not None:
            bar.close()
        if proc.poll() is None:
            stop(proc)
    wall = time.monotonic() - t0
    if failure is None and st.fatal:
        failure = (f"pisoFoam stopped: {st.fatal}", st.fatal_line)
    if failure is None and proc.returncode != 0 and st.fpe_frame:
        # 136 = 128 + SIGFPE: OpenFOAM trapped a floating point exception; say where.
        failure = (f"pisoFoam exited with code {proc.returncode}: floating point exception "
                   f"in {st.fpe_frame}", st.fpe_line)
    if failure is None and proc.returncode != 0:
        failure = (f"pisoFoam {_exit_text(proc.returncode)}", st.lines)
    if failure is not None:
        raise RunError(failure[0] + _cause(case, None), log, failure[1])
    cpu = (st.execution_s or 0.0) * spec.np
    return SolverResult(st.steps, st.time or start_t, wall, cpu, st.co_max_seen, st.ended, log,
                        st.dt or spec.dt_initial)


def unrecorded_solver_run(case: Path, np_: int) -> dict | None:
    """The cost of a solver log that run.json does not account for (a run killed part-way).

    A finished or failed run writes run.json after its log, so a log.pisoFoam newer than
    run.json (or without one) is a run that was stopped from outside.
    """
    log = case / "log.pisoFoam"
    run_json = case / "run.json"
    if not log.exists() or (run_json.exists()
                            and run_json.stat().st_mtime >= log.stat().st_mtime):
        return None
    # Named log.pisoFoam: run_case renames the entry with the log when it moves it aside.
    entry = entry_from_log("interrupted", log, np_, None)
    written = latest_time(case)
    if (entry["end_time"] or 0.0) < written - 1e-9 * max(written, 1.0):
        entry["note"] = (f"{log} is incomplete (cut short?): it records {entry['steps']} "
                         f"steps, to t = {entry['end_time']}, but fields were written up to "
                         f"t = {written:g}; only the steps it records are counted")
    return entry


def set_aside_cut_writes(case: Path, np_: int) -> list[str]:
    """Rename each latest time directory that a kill cut short while it was written (a field
    file cut, or one missing that the write before has, or U or p) to NAME.incomplete, in every
    processor directory alike: kept, and no longer a time to OpenFOAM, so that a resume
    starts from the latest whole write. Returns what was set aside, for the message."""
    roots = [case / f"processor{i}" for i in range(np_)] if np_ > 1 else [case]
    if not all(r.is_dir() for r in roots):
        return []
    said = []
    while True:
        times: dict[float, list[Path]] = {}
        for r in roots:
            for d in r.iterdir():
                try:
                    t = float(d.name)
                except ValueError:
                    continue
                if d.is_dir() and t > 0:
                    times.setdefault(t, []).append(d)
        if not times:
            return said
        t = max(times)
        older = times.get(max((s for s in times if s < t), default=-1.0), [])
        # The first write is held to U and p only: 0/ may hold a field no write repeats.
        need = {p.name for p in older[0].iterdir() if p.is_file()} if older else {"U", "p"}
        problem = None if len(times[t]) == len(roots) else "not in every processor directory"
        for d in times[t]:
            for name in sorted(need | {p.name for p in d.iterdir() if p.is_file()}):
                why = "is missing" if not (d / name).exists() else field_file_problem(d / name)
                if problem is None and why:
                    problem = f"{d / name} {why}"
        if problem is None:
            return said
        for d in times[t]:
            aside = d.with_name(f"{d.name}.incomplete")
            i = 1
            while aside.exists():
                i += 1
                aside = d.with_name(f"{d.name}.incomplete{i}")
            d.rename(aside)
        said.append(f"t = {t:g} was cut short while it was written ({problem}): set aside as "
                    f"{aside.name}")


def _decomposed(case: Path, np_: int) -> bool:
    """Every rank's mesh is there (a finished decomposePar)."""
    log = case / "log.decomposePar"
    meshes = all((case / f"processor{i}/constant/polyMesh/owner").exists() for i in range(np_))
    return meshes and log.exists() and "\nEnd" in log.read_text()


def build_mesh(case: Path, spec: CaseSpec, log_fn: Callable[[str], None]) -> None:
    """blockMesh, and for the resolved family topoSet and refineMesh (foamcases.resolved);
    a mesh whose refinement did not finish (no marker) is made again from blockMesh."""
    steps = mesh_steps(spec)
    if (case / "constant/polyMesh/faces").exists() and (not steps or mesh_done(case)):
        return
    _run_simple(case, "blockMesh", ["blockMesh"], log_fn)
    for name, cmd in steps:
        _run_simple(case, name, cmd, log_fn)
    if steps:
        (case / MARKER).write_text("refined\n")


def inlet_face_centres(case: Path, spec: CaseSpec) -> np.ndarray:
    """The inlet's face centres, (N, 3), from the case's mesh, made now if it is not there:
    turbulentInlet is given its mean velocity per face (dictionaries.inlet_u)."""
    from .foamio import patch_face_centres  # foamlib: only for a case with inlet turbulence

    require_openfoam()
    # The refinement does not touch the inlet's cells, but it renumbers faces.
    build_mesh(case, spec, lambda s: None)
    return patch_face_centres(case, "inlet")


def check_mesh(case: Path, log_fn: Callable[[str], None]) -> int:
    log = _run_simple(case, "checkMesh", ["checkMesh"], log_fn)
    text = log.read_text()
    if "Mesh OK." not in text:
        failed = re.findall(r"\*\*\*.*", text)
        raise RunError(f"checkMesh did not say 'Mesh OK': {'; '.join(failed[:3])}", log)
    return int(re.search(r"cells:\s+(\d+)", text).group(1))


def run_case(
    case: Path,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
    log_fn: Callable[[str], None] = print,
) -> dict:
    """All steps of Allrun; returns (and writes to run.json) what the run cost.

    One runner per case (lock.case_lock). A failed step adds a "failed" entry to run.json
    with the reason and the log's place, SIGINT or SIGTERM an "interrupted" one once the step
    and every process of its session are stopped; then the error is raised on (a signal as
    process.Interrupted, a KeyboardInterrupt)."""
    case = check_foam_path(case, "CASE_DIR")
    record = CaseRecord.read(case)
    spec = record.spec
    require_openfoam()
    run = _Run(case, spec, log_fn)
    with interruptions(), case_lock(case, log_fn):
        LOG_MOVED.append(run.history.log_moved)
        try:
            with armed():
                info = _steps(case, spec, record.init_from, resume, force, progress, log_fn,
                              run)
        except KeyboardInterrupt as exc:
            name = signal.Signals(getattr(exc, "signum", signal.SIGINT)).name
            run.record("interrupted", f"interrupted by {name}", None, None)
            raise
        except (RunError, InitError) as exc:
            run.record("failed", getattr(exc, "reason", str(exc)), getattr(exc, "log", None),
                       getattr(exc, "line", None))
            raise
        finally:
            LOG_MOVED.remove(run.history.log_moved)
        run.history.add(info)
    raise_pending()  # a signal during the bookkeeping: the run is recorded, then stopped
    return info


class _Run:
    """What a run_case has done so far, for the entry of a failure or an interruption."""

    def __init__(self, case: Path, spec: CaseSpec, log_fn: Callable[[str], None]):
        self.case, self.spec, self.log_fn = case, spec, log_fn
        self.history = History(case)
        self.cells: int | None = None
        self.solver_t0: float | None = None
        self.res: SolverResult | None = None

    def record(self, status: str, reason: str, log: Path | None, line: int | None) -> None:
        if not self.history.loaded:
            return  # refused before anything ran: run.json is left as it is
        case, np_ = self.case, self.spec.np
        if self.res is not None:
            entry = _result_entry(self.res, self.cells, np_, self.res.wall_s)
        elif self.solver_t0 is not None:
            entry = entry_from_log(status, case / "log.pisoFoam", np_,
                                   time.monotonic() - self.solver_t0)
        else:
            logs = sorted(case.glob("log.*"), key=lambda p: p.stat().st_mtime)
            entry = {"status": status, "cells": self.cells, "ranks": np_, "steps": 0,
                     "end_time": latest_time(case), "wall_s": 0.0, "cpu_s": 0.0,
                     "total_wall_s": None, "co_max_seen": None, "dt": None,
                     "log": logs[-1].name if logs else None}
        if log is not None:
            log = Path(log)
            entry["log"] = log.name if log.parent == case else str(log)
        entry.update(status=status, reason=reason, line=line, cells=self.cells)
        try:
            self.history.add(entry)
        except OSError as exc:  # a full disk: the failure itself matters more
            self.log_fn(f"  warning: {self.history.path} could not be written "
                        f"({exc.strerror}); this run is not recorded in it")


def _result_entry(res: SolverResult, cells: int | None, np_: int, wall_s: float) -> dict:
    return {"status": "stopped", "cells": cells, "ranks": np_, "steps": res.steps,
            "end_time": res.end_time, "wall_s": round(wall_s, 3), "cpu_s": round(res.cpu_s, 3),
            "total_wall_s": None, "co_max_seen": res.co_max_seen, "dt": res.dt,
            "log": res.log.name}


def _steps(case: Path, spec: CaseSpec, init: InitFrom | None, resume: bool, force: bool,
           progress: bool, log_fn: Callable[[str], None], run: _Run) -> dict:
    if has_results(case) and not resume:
        if not force:
            raise RunError(
                "case already has results: pass --resume to continue from the latest time "
                f"({latest_time(case):g}) or --force to delete them and start over", case)
        subprocess.call(["./Allclean"], cwd=case, stdout=subprocess.DEVNULL)
    run.history.load()  # a damaged run.json is refused before anything runs
    lost = unrecorded_solver_run(case, spec.np)
    if lost is not None:
        if lost.get("note"):
            log_fn(f"  note: {lost['note']}")
        if lost["steps"]:
            # A run killed part-way wrote no run.json; its steps still cost core hours.
            run.history.add(lost)
            log_fn(f"  the solver run that {lost['log']} records ({lost['steps']} steps, "
                   f"{lost['wall_s']:.0f} s) is added to run.json's history as interrupted")
    for s in set_aside_cut_writes(case, spec.np) if resume else []:
        log_fn(f"  {s}; the run continues from the latest whole write")
    t_start = time.monotonic()
    build_mesh(case, spec, log_fn)
    cells = check_mesh(case, log_fn)
    run.cells = cells
    if cells != spec.cells:
        raise RunError(f"mesh has {cells} cells, the generator stated {spec.cells}",
                       case / "log.checkMesh")
    if init and not is_mapped(case):
        map_fields(case, init, _run_simple, log_fn)
    if spec.np > 1 and not _decomposed(case, spec.np):
        # -force: a decomposition left half-done by an interrupted run is redone, not reused.
        _run_simple(case, "decomposePar", ["decomposePar", "-force"], log_fn)
    run.solver_t0 = time.monotonic()
    res = run_solver(case, spec, progress=progress, log_fn=log_fn)
    run.res = res
    if spec.np > 1 and set(time_dirs(case / "processor0")) - set(time_dirs(case)):
        # Only when there is a new time: reconstructPar fails on "No times selected".
        _run_simple(case, "reconstructPar", ["reconstructPar", "-newTimes"], log_fn)
    info = {
        # pisoFoam stops within half a step of endTime.
        "status": "finished" if res.ended and res.end_time >= spec.end_time - 1.01 * res.dt
        else "stopped",
        "cells": cells,
        "ranks": spec.np,
        "steps": res.steps,
        "end_time": res.end_time,
        "wall_s": round(res.wall_s, 3),
        "cpu_s": round(res.cpu_s, 3),
        "total_wall_s": round(time.monotonic() - t_start, 3),
        "co_max_seen": res.co_max_seen,
        "dt": res.dt,
        "log": res.log.name,
    }
    log_fn(f"  done: {res.steps} steps to t = {res.end_time:g} (T = "
           f"{res.end_time / spec.t_scale:.4g}) in {res.wall_s:.1f} s wall")
    return info

"""Run a case's Allrun steps with progress, failure detection and resume; keep what was written."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .dictionaries import read_case
from .initial import is_mapped, map_fields
from .logs import DIVERGED_RESIDUAL, LogState, parse_log
from .spec import CaseSpec

FOAM_ENV = {
    "WM_PROJECT_DIR": "/usr/share/openfoam",
    # Open MPI refuses root without these (CI runs as root).
    "OMPI_ALLOW_RUN_AS_ROOT": "1",
    "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
    # Two ranks on two cores: do not oversubscribe warnings, do not bind to busy cores.
    "OMPI_MCA_rmaps_base_oversubscribe": "1",
}


class RunError(RuntimeError):
    """A step failed; the message gives the reason and the log's path (and line)."""

    def __init__(self, reason: str, log: Path, line: int | None = None):
        where = f"{log}:{line}" if line else str(log)
        super().__init__(f"{reason} (see {where})")
        self.reason, self.log, self.line = reason, log, line


def foam_env() -> dict[str, str]:
    env = dict(os.environ)
    for k, v in FOAM_ENV.items():
        env.setdefault(k, v)
    return env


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


def _next_log(case: Path, name: str) -> Path:
    """log.NAME, moving an older one to log.NAME.1, .2, ... so nothing is lost."""
    log = case / f"log.{name}"
    if log.exists():
        i = 1
        while (case / f"log.{name}.{i}").exists():
            i += 1
        log.rename(case / f"log.{name}.{i}")
    return log


def _run_simple(case: Path, name: str, cmd: list[str], log_fn: Callable[[str], None]) -> Path:
    log = _next_log(case, name)
    log_fn(f"  {name}: {' '.join(cmd)}  > {log.name}")
    with log.open("w") as fh:
        rc = subprocess.call(cmd, cwd=case, stdout=fh, stderr=subprocess.STDOUT, env=foam_env())
    text = log.read_text(errors="replace")
    if rc != 0 or "FOAM FATAL" in text:
        line = next((i + 1 for i, s in enumerate(text.splitlines()) if "FOAM FATAL" in s), None)
        raise RunError(f"{name} failed with exit code {rc}", log, line)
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


def _kill(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=20)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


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
        proc = subprocess.Popen(cmd, cwd=case, stdout=fh, stderr=subprocess.STDOUT,
                                env=foam_env(), start_new_session=True)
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
                    _kill(proc)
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
    finally:
        if bar is not None:
            bar.close()
        if proc.poll() is None:
            _kill(proc)
    wall = time.monotonic() - t0
    if failure is None and st.fatal:
        failure = (f"pisoFoam stopped: {st.fatal}", st.fatal_line)
    if failure is None and proc.returncode != 0 and st.fpe_frame:
        # 136 = 128 + SIGFPE: OpenFOAM trapped a floating point exception; say where.
        failure = (f"pisoFoam exited with code {proc.returncode}: floating point exception "
                   f"in {st.fpe_frame}", st.fpe_line)
    if failure is None and proc.returncode != 0:
        failure = (f"pisoFoam exited with code {proc.returncode}", st.lines)
    if failure is not None:
        raise RunError(failure[0], log, failure[1])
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
    st = parse_log(log.read_text(errors="replace"))
    if st.steps == 0:
        return None
    i = 1
    while (case / f"log.pisoFoam.{i}").exists():
        i += 1
    return {"status": "interrupted", "cells": None, "ranks": np_, "steps": st.steps,
            "end_time": st.time, "wall_s": round(st.clock_s or 0.0, 3),
            "cpu_s": round((st.execution_s or 0.0) * np_, 3), "total_wall_s": None,
            "co_max_seen": st.co_max_seen, "dt": st.dt,
            # run_solver moves the old log to this name before it starts
            "log": f"log.pisoFoam.{i}"}


def _decomposed(case: Path, np_: int) -> bool:
    """Every rank's mesh is there (a finished decomposePar)."""
    log = case / "log.decomposePar"
    meshes = all((case / f"processor{i}/constant/polyMesh/owner").exists() for i in range(np_))
    return meshes and log.exists() and "\nEnd" in log.read_text()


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
    """All steps of Allrun; returns (and writes to run.json) what the run cost."""
    case = Path(case).resolve()
    spec, record = read_case(case)
    require_openfoam()
    if has_results(case) and not resume:
        if not force:
            raise RunError(
                "case already has results: pass --resume to continue from the latest time "
                f"({latest_time(case):g}) or --force to delete them and start over", case)
        subprocess.call(["./Allclean"], cwd=case, stdout=subprocess.DEVNULL)
    t_start = time.monotonic()
    if not (case / "constant/polyMesh/faces").exists():
        _run_simple(case, "blockMesh", ["blockMesh"], log_fn)
    cells = check_mesh(case, log_fn)
    if cells != spec.cells:
        raise RunError(f"mesh has {cells} cells, the generator stated {spec.cells}",
                       case / "log.checkMesh")
    init = record.get("init_from")
    if init and not is_mapped(case):
        map_fields(case, init, _run_simple, log_fn)
    if spec.np > 1 and not _decomposed(case, spec.np):
        # -force: a decomposition left half-done by an interrupted run is redone, not reused.
        _run_simple(case, "decomposePar", ["decomposePar", "-force"], log_fn)
    history = []
    run_json = case / "run.json"
    if run_json.exists():
        history = json.loads(run_json.read_text()).get("history", [])
    lost = unrecorded_solver_run(case, spec.np)
    if lost is not None:
        # A run killed part-way wrote no run.json; its steps still cost core hours.
        history.append(lost)
        log_fn(f"  the interrupted solver run in {lost['log']} ({lost['steps']} steps, "
               f"{lost['wall_s']:.0f} s) is added to run.json's history")
    res = run_solver(case, spec, progress=progress, log_fn=log_fn)
    if spec.np > 1:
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
    history.append(info)
    total = {
        "steps": sum(h["steps"] for h in history),
        "wall_s": round(sum(h["wall_s"] for h in history), 3),
        "cpu_s": round(sum(h["cpu_s"] for h in history), 3),
    }
    run_json.write_text(json.dumps({**info, "total": total, "history": history}, indent=2) + "\n")
    log_fn(f"  done: {res.steps} steps to t = {res.end_time:g} (T = "
           f"{res.end_time / spec.t_scale:.4g}) in {res.wall_s:.1f} s wall")
    return info

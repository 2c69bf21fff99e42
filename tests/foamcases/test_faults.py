"""Faults injected into real OpenFOAM runs on the tiny mesh: signals to the runner, a killed
solver, a killed runner, a second runner, cut files, a full disk. Each test checks that what
the user had is kept and that the message names the cause."""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from foamcases.__main__ import main
from foamcases.caserecord import CaseRecord
from foamcases.dictionaries import write_case
from foamcases.runner import _run_simple, latest_time, run_case, time_dirs
from foamcases.spec import CaseSpec

pytestmark = pytest.mark.openfoam

# A run far longer than any test waits for, writing every T = 0.003 (t = 0.03, 4-5 steps).
LONG = {"mesh": "tiny", "model": "OEM", "T_1": 0.0, "T_2": 0.5, "write_interval_T": 0.003}
WAIT_S = 300.0  # for the first write on a loaded machine


@pytest.fixture(scope="module")
def mesh(tmp_path_factory) -> Path:
    """The tiny mesh, made once and copied into each case (a case with a mesh skips
    blockMesh)."""
    case = write_case(CaseSpec(**LONG), tmp_path_factory.mktemp("mesh") / "m")
    _run_simple(case, "blockMesh", ["blockMesh"], lambda s: None)
    return case / "constant/polyMesh"


def _case(root: Path, mesh: Path, name: str = "c", **kw: object) -> Path:
    case = write_case(CaseSpec(**{**LONG, **kw}), root / name)
    shutil.copytree(mesh, case / "constant/polyMesh")
    return case


def _runner(case: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "foamcases", "run", str(case), "--quiet",
                             *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=case.parent)


def _procs_in(case: Path) -> list[tuple[int, str]]:
    """Live processes working in the case, read from /proc (not with foamcases' code)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if os.readlink(d / "cwd") != str(case):
                continue
            state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
            comm = (d / "comm").read_text().strip()
        except OSError:
            continue
        if state != "Z":
            out.append((int(d.name), comm))
    return out


def _wait(cond, what: str, proc: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + WAIT_S
    while not cond():
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the runner ended (code {proc.returncode}) before {what}: "
                        f"{proc.stderr.read() if proc.stderr else ''}")
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.2)


def _steps_in(log: Path) -> int:
    return len(re.findall(r"^Time = ", log.read_text(errors="replace"), re.M))


def _tree(d: Path) -> dict[str, str]:
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(d.rglob("*")) if p.is_file()}


def _end_soon(case: Path, after: float) -> float:
    """Move endTime to three steps after t = after (so that a resume is short); returns it."""
    spec = CaseRecord.read(case).spec
    end = after + 3 * spec.dt_initial
    cd = case / "system/controlDict"
    cd.write_text(re.sub(r"^endTime\s+\S+;", f"endTime {end:.10g};", cd.read_text(),
                         flags=re.M))
    return end


def _history(case: Path) -> list[dict]:
    return json.loads((case / "run.json").read_text())["history"]


def _whole(d: Path) -> bool:
    """Every field file of a time directory ends with OpenFOAM's closing line."""
    files = [f for f in d.iterdir() if f.is_file()]
    return bool(files) and all(f.read_bytes().rstrip().endswith(b"*" * 20 + b" //")
                               for f in files)


def _check_resume(case: Path, root: Path) -> None:
    """run --resume continues from the latest whole write (one the signal cut while it was
    written is set aside, not deleted), and each run.json entry names the log that holds
    its steps."""
    spec = CaseRecord.read(case).spec
    times = sorted((d for d in root.iterdir() if re.fullmatch(r"[0-9.e+-]+", d.name)
                    and float(d.name) > 0), key=lambda d: float(d.name))
    whole = [d for d in times if _whole(d)]
    start = float(whole[-1].name) if whole else 0.0
    cut = [d.name for d in times if float(d.name) > start]
    _end_soon(case, start)
    said: list[str] = []
    run_case(case, resume=True, progress=False, log_fn=said.append)
    first = float(re.search(r"^Time = (\S+)", (case / "log.pisoFoam").read_text(), re.M)[1])
    assert first == pytest.approx(start + spec.dt_initial, rel=1e-6)
    for name in cut:
        assert (root / f"{name}.incomplete").is_dir()
        assert any(f"t = {float(name):g} was cut short" in s for s in said)
    stopped, resumed = _history(case)[-2:]
    assert stopped["status"] == "interrupted" and stopped["log"] == "log.pisoFoam.1"
    assert stopped["steps"] == _steps_in(case / "log.pisoFoam.1") > 0
    assert resumed["log"] == "log.pisoFoam" and resumed["steps"] == 3


@pytest.mark.parametrize("sig, code, np_", [(signal.SIGTERM, 143, 2), (signal.SIGINT, 130, 1)])
def test_a_signal_stops_the_solver_records_the_run_and_resume_continues(tmp_path, mesh, sig,
                                                                        code, np_):
    case = _case(tmp_path, mesh, np=np_)
    first = case / ("processor0" if np_ > 1 else ".")
    p = _runner(case)
    # Past the second write: the first is whole, the second may be cut by the signal.
    _wait(lambda: first.is_dir() and len(time_dirs(first)) >= 3, "the second write", p)
    running = {c for _, c in _procs_in(case)}
    assert "pisoFoam" in running and ("mpirun" in running) == (np_ > 1)
    p.send_signal(sig)
    if sig == signal.SIGINT:
        time.sleep(0.2)
        p.send_signal(sig)  # a second Ctrl-C while the runner shuts down
    _, err = p.communicate(timeout=120)
    assert p.returncode == code
    assert f"interrupted by {sig.name}" in err and "--resume" in err and "Traceback" not in err
    assert _procs_in(case) == []  # no solver (no mpirun, no rank) outlives the runner
    last = _history(case)[-1]
    assert last["status"] == "interrupted" and sig.name in last["reason"]
    assert last["log"] == "log.pisoFoam" and last["steps"] == _steps_in(case / "log.pisoFoam")
    assert latest_time(first) > 0  # what was written is kept
    _check_resume(case, first)
    if np_ > 1:  # the resumed times are reconstructed
        assert latest_time(case) == pytest.approx(latest_time(first), rel=1e-9)


def test_a_second_runner_is_refused_while_the_first_goes_on(tmp_path, mesh):
    case = _case(tmp_path, mesh)
    first = _runner(case)
    _wait(lambda: any(c == "pisoFoam" for _, c in _procs_in(case)), "the solver", first)
    second = _runner(case, "--resume")
    _, err = second.communicate(timeout=120)
    assert second.returncode == 2 and "Traceback" not in err
    assert f"is being run by process {first.pid}" in err and ".foamcases.lock" in err
    steps = _steps_in(case / "log.pisoFoam")
    _wait(lambda: _steps_in(case / "log.pisoFoam") > steps + 2, "more steps", first)
    assert first.poll() is None and not (case / "log.pisoFoam.1").exists()
    first.send_signal(signal.SIGTERM)
    first.communicate(timeout=120)
    assert first.returncode == 143 and _procs_in(case) == []


def test_a_killed_solver_stops_the_run_with_the_reason(tmp_path, mesh, capsys):
    case = _case(tmp_path, mesh)
    p = _runner(case)
    _wait(lambda: latest_time(case) > 0, "the first write", p)
    solver = next(pid for pid, c in _procs_in(case) if c == "pisoFoam")
    written = latest_time(case)
    os.kill(solver, signal.SIGKILL)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 1 and "Traceback" not in err
    assert "pisoFoam exited with code -9 (ended by SIGKILL, not by this runner)" in err
    assert f"{case / 'log.pisoFoam'}:" in err  # the log's place
    assert latest_time(case) >= written > 0 and (case / "log.pisoFoam").exists()
    last = _history(case)[-1]
    assert last["status"] == "failed" and "SIGKILL" in last["reason"]
    assert last["log"] == "log.pisoFoam" and last["steps"] == _steps_in(case / "log.pisoFoam")
    assert main(["info", str(case)]) == 0
    out = capsys.readouterr().out
    assert "last status failed" in out and "ended by SIGKILL" in out


def test_a_killed_runner_takes_its_solver_along_and_a_cut_log_is_named(tmp_path, mesh):
    case = _case(tmp_path, mesh)
    p = _runner(case)
    _wait(lambda: latest_time(case) > 0, "the first write", p)
    p.kill()  # SIGKILL: no handler runs, no run.json is written
    p.communicate(timeout=60)
    _wait(lambda: _procs_in(case) == [], "the solver to die with its runner")
    assert json.loads((case / ".foamcases.lock").read_text())["pid"] == p.pid
    written = latest_time(case)
    log = case / "log.pisoFoam"
    text = log.read_text()
    cut = text[: text.index("Time = ")]  # the log cut before its first step
    log.write_text(cut)
    said: list[str] = []
    _end_soon(case, written)
    run_case(case, resume=True, progress=False, log_fn=said.append)
    assert any("stale" in s and f"process {p.pid}" in s for s in said)
    assert any(f"{log} is incomplete" in s for s in said)
    assert (case / "log.pisoFoam.1").read_text() == cut  # kept, not overwritten
    assert [e["status"] for e in _history(case)] == ["stopped"]  # no steps to count in it


def test_a_damaged_run_json_refuses_the_resume_and_is_kept(tmp_path, mesh):
    case = _case(tmp_path, mesh)
    (case / "run.json").write_text('{"status": "interrupted", "history": [{"st')
    (case / "log.pisoFoam").write_text("Time = 0.1\n")  # a case with results
    before = _tree(case)
    p = _runner(case, "--resume")
    _, err = p.communicate(timeout=120)
    assert p.returncode == 2 and "Traceback" not in err
    assert f"error: {case / 'run.json'} is damaged (not valid JSON" in err
    after = _tree(case)
    assert after.pop(".foamcases.lock") is not None and after == before  # nothing ran


def test_an_unreadable_source_field_fails_the_mapped_run(tmp_path, mesh, capsys):
    # A source with a written time (0/'s fields as OpenFOAM writes them); the mapped case is
    # written while the source is whole, then the source's U is damaged.
    src = _case(tmp_path, mesh, "src")
    t = "0.05"
    (src / t).mkdir()
    for f in (src / "0").iterdir():
        (src / t / f.name).write_text(f.read_text() + "// " + "*" * 73 + " //\n")
    dst = tmp_path / "dst"
    assert main(["new", str(dst), "--mesh", "tiny", "--model", "OEM", "--t1", "0",
                 "--t2", "0.02", "--write-interval", "0.01", "--map-from", str(src)]) == 0
    shutil.copytree(mesh, dst / "constant/polyMesh")
    u = src / t / "U"
    whole = u.read_text()
    capsys.readouterr()
    u.write_text("")  # mapFields skips it with a warning, and exits 0
    assert main(["run", str(dst), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"mapFields did not map U from {src} at t = {t} (it could not read {u})" in err
    assert re.search(rf"see {re.escape(str(dst / 'log.mapFields'))}:\d+\)", err)
    assert not (dst / t).exists() and not (dst / ".mapped").exists()  # no half-mapped start
    u.write_text(whole[: len(whole) // 2])  # cut inside the data: mapFields fails outright
    assert main(["run", str(dst), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "mapFields exited with code 1" in err and f"file: {u}" in err
    first, second = _history(dst)
    assert first["status"] == second["status"] == "failed"
    # Each entry names the log of its own attempt (the first one's was moved aside).
    assert first["log"] == "log.mapFields.1" and second["log"] == "log.mapFields"
    assert "FOAM Warning" in (dst / "log.mapFields.1").read_text()


def _mount_tmpfs(d: Path, size: str) -> None:
    d.mkdir()
    if os.geteuid() != 0:
        pytest.skip("filling a disk needs a small tmpfs, and mounting one needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(d)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"mount -t tmpfs failed here: {r.stderr.strip()}")


def _fill(disk: Path, leave: int) -> None:
    st = os.statvfs(disk)
    free = st.f_bavail * st.f_frsize
    with (disk / "filler").open("wb") as fh:
        fh.write(b"\0" * max(0, free - leave))


def test_a_full_disk_keeps_the_old_case_and_names_the_cause(tmp_path, capsys):
    disk = tmp_path / "disk"
    _mount_tmpfs(disk, "1m")
    try:
        args = ["--mesh", "tiny", "--model", "OEM", "--t1", "0", "--t2", "0.3",
                "--write-interval", "0.1"]
        case = disk / "c"
        assert main(["new", str(case), *args]) == 0
        before = _tree(case)
        _fill(disk, 4096)
        capsys.readouterr()
        assert main(["new", str(case), "--force", *args, "--model", "LDOEM"]) == 2
        err = capsys.readouterr().err
        assert "No space left on device" in err and "the old case is left as it was" in err
        assert _tree(case) == before and sorted(os.listdir(disk)) == ["c", "filler"]
        # blockMesh writes 1.8 MB of mesh: the step fails, the message says why.
        (disk / "filler").unlink()
        _fill(disk, 200_000)
        assert main(["run", str(case), "--quiet"]) == 1
        err = capsys.readouterr().err
        assert "blockMesh exited with code 1" in err and "is full" in err
        assert f"{case / 'log.blockMesh'}:" in err and "Traceback" not in err
        after = _tree(case)
        assert {k: v for k, v in after.items() if k in before} == before
    finally:
        subprocess.run(["umount", str(disk)], check=False)

"""Data safety of foamcases: what `new --force` may replace, the ranges every parameter is held
to, one-line errors instead of tracebacks, the lock, and the fields a mapped case reads."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from foamcases.__main__ import main
from foamcases.caserecord import CaseRecord
from foamcases.dictionaries import CaseExistsError, write_case
from foamcases.initial import InitError, check_source, field_file_problem, unmapped_fields
from foamcases.lock import LOCK_NAME, LockError, case_lock
from foamcases.process import session_pids, start, stop
from foamcases.records import RecordError
from foamcases.spec import CaseSpec, Resolution, SpecError

# A tiny case with a write every T = 0.1 (the defaults write every T = 1, past T_2 = 0.3).
SMALL = ["--mesh", "tiny", "--model", "OEM", "--t1", "0", "--t2", "0.3",
         "--write-interval", "0.1"]
BASE = {"mesh": "tiny", "model": "OEM", "T_1": 0.0, "T_2": 0.3, "write_interval_T": 0.1}


def _tree(d: Path) -> dict[str, str]:
    """Every file below d and its content's hash: what must survive a refused command."""
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(d.rglob("*")) if p.is_file()}


def _error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [s for s in err.splitlines() if s.startswith("error: ")]
    assert len(lines) == 1, err
    return lines[0]


# ---- new --force replaces a case, and nothing else ------------------------------------------

def test_force_refuses_a_directory_that_is_not_a_case(tmp_path, capsys):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "thesis.tex").write_text("precious")
    before = _tree(user)
    assert main(["new", str(user), "--force", *SMALL]) == 2
    line = _error_line(capsys)
    assert "is not a foamcases case" in line and "case.json" in line
    assert _tree(user) == before


@pytest.mark.parametrize("bad", ["", ".", ".."])
def test_force_never_empties_the_working_directory(tmp_path, monkeypatch, capsys, bad):
    checkout = tmp_path / "checkout"
    (checkout / ".git").mkdir(parents=True)
    (checkout / ".git" / "HEAD").write_text("ref: refs/heads/main\n")
    (checkout / "notes.txt").write_text("mine")
    work = checkout / "sub"
    work.mkdir()
    (work / "data.csv").write_text("1,2\n")
    monkeypatch.chdir(work)
    before = _tree(checkout)
    assert main(["new", bad, "--force", *SMALL]) == 2
    line = _error_line(capsys)
    assert "CASE_DIR" in line and ("empty" in line or "current directory" in line)
    assert _tree(checkout) == before


def test_force_replaces_a_case_through_a_sibling_and_a_failure_keeps_it(tmp_path, monkeypatch):
    import foamcases.dictionaries as dictionaries

    case = write_case(CaseSpec(**BASE), tmp_path / "c")
    (case / "log.pisoFoam").write_text("a run's log\n")  # results of the old case
    before = _tree(case)

    def broken(path: Path) -> None:
        raise ValueError(f"generated dictionary {path} is not valid OpenFOAM syntax")

    monkeypatch.setattr(dictionaries, "check_with_pyfoam", broken)
    with pytest.raises(ValueError, match="not valid OpenFOAM syntax"):
        write_case(CaseSpec(**{**BASE, "model": "LDOEM"}), case, force=True)
    assert _tree(case) == before  # the old case is whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c"]  # no sibling left behind
    monkeypatch.undo()
    new = write_case(CaseSpec(**{**BASE, "model": "LDOEM"}), case, force=True)
    assert new == case.resolve()
    assert CaseRecord.read(case).spec.model == "LDOEM" and not (case / "log.pisoFoam").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c"]


@pytest.mark.openfoam
def test_a_case_meshed_while_written_records_its_final_path(tmp_path):
    # inlet_intensity > 0 runs blockMesh while writing, in the temporary sibling: its log
    # and case.json must name the case's own path once it is renamed into place.
    spec = CaseSpec(**{**BASE, "inlet_intensity": 0.05})
    case = write_case(spec, tmp_path / "turb")
    write_case(spec, case, force=True)
    log = (case / "log.blockMesh").read_text()
    assert f"Case   : {case}\n" in log and ".new-" not in log
    assert CaseRecord.read(case).name == "turb"
    assert "@{" not in (case / "0/U").read_text() and (case / "constant/polyMesh/faces").exists()


def test_force_refuses_a_case_being_run(tmp_path):
    case = write_case(CaseSpec(**BASE), tmp_path / "c")
    before = _tree(case)
    with case_lock(case, lambda s: None), pytest.raises(CaseExistsError, match="being run"):
        write_case(CaseSpec(**BASE), case, force=True)
    after = _tree(case)
    assert after.pop(LOCK_NAME) and after == before


# ---- every parameter in a range ------------------------------------------------------------

@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"L_e": 1e9}, "L_e must be in (0, 50 R]"),
        ({"L_c": 1e4}, "L_c must be <= 100 R"),
        ({"R": 1e-9}, "R must be in [1e-06, 1e+06]"),
        ({"V_b": 1e9}, "V_b must be in [1e-06, 1e+06]"),
        ({"resolution": Resolution(20000, 9000, 9000, 9000, 1, 100, 9000, 100)},
         "cells (of the custom mesh) must be at most 7e+08"),
        ({"mesh": "tiny", "np": 1000}, "np (MPI ranks) must be an integer in [1, 11]"),
        ({"mesh": "tiny", "dt": 1e-12}, "dt must be in ["),
        ({"mesh": "tiny", "write_interval_T": 1e-9}, "write_interval_T must be in ["),
        ({"mesh": "tiny", "write_interval_T": 31.0}, "write_interval_T must be in ["),
        ({"mesh": "tiny", "T_1": 29.5, "write_interval_T": 7.0},
         "write_interval_T = 7 writes no fields in [T_1, T_2] = [29.5, 30]"),
        ({"T_2": float("nan")}, "T_2 must be a finite number, got nan"),
        ({"T_1": float("inf")}, "T_1 must be a finite number, got inf"),
        ({"opening": float("nan")}, "opening must be a finite number"),
        ({"V_theta_i": float("nan")}, "V_theta_i must be a finite number"),
        ({"T_2": 2000.0}, "T_2 must be in (0, 1000]"),
        ({"V_r_i": 0.005, "V_theta_i": 0.002, "h": 1.087}, "R_i must be in (1.05 R, 20 R]"),
        ({"mesh": "paper", "T_1": 0.0, "T_2": 1000.0, "max_co": 0.005},
         "steps (T_2 over the time step) must be at most 1e+08"),
        ({"np": True}, "np (MPI ranks) must be an integer"),
    ],
)
def test_out_of_range_is_refused_by_name_and_range(kwargs, words):
    with pytest.raises(SpecError) as err:
        CaseSpec(**kwargs)
    assert words in str(err.value)


def test_resolution_counts_are_bounded():
    with pytest.raises(SpecError, match=r"resolution.n_zc must be an integer in \[1, 100000\]"):
        Resolution(8, 3, 4, 3, 1, 4, 200_000, 10)
    assert Resolution(8, 3, 4, 3, 1, 4, 100_000, 10).n_zc == 100_000


def test_range_ends_are_accepted():
    tiny = CaseSpec(mesh="tiny")
    assert tiny.cells // 1000 == 11
    assert CaseSpec(mesh="tiny", np=11).np == 11  # cells / 1000 ranks
    assert CaseSpec(mesh="tiny", L_e=50.0).L_e == 50.0
    assert CaseSpec(mesh="tiny", write_interval_T=30.0).last_write_T() == 30.0  # = T_2
    # The smallest fixed dt: a Courant number of 1e-3 at the peak speed.
    lo = tiny.dt_at_courant(1e-3)
    assert CaseSpec(mesh="tiny", dt=lo * 1.0001, T_2=0.01, T_1=0.0,
                    write_interval_T=0.01).dt == pytest.approx(lo, rel=1e-3)
    with pytest.raises(SpecError, match="dt must be in"):
        CaseSpec(mesh="tiny", dt=lo * 0.999, T_2=0.01, T_1=0.0, write_interval_T=0.01)


def test_the_last_write_is_a_multiple_of_the_interval_from_the_start():
    s = CaseSpec(mesh="tiny", T_1=25.0, T_2=30.0, write_interval_T=7.0)
    assert s.last_write_T() == 28.0  # 7, 14, 21, 28: not at T_2 = 30
    assert s.last_write_T(T_0=20.0) == 27.0
    assert s.last_write_T(T_0=24.0) is None


# ---- one-line errors, no tracebacks ---------------------------------------------------------

@pytest.mark.parametrize(
    "args, words",
    [
        (["--resolution", "a,b,c,d,e,f,g,h"], "resolution.n_t must be an integer in [2, 100000]"),
        (["--resolution", "7.5,3,4,3,1,4,20,10"], "resolution.n_t must be an integer"),
        (["--resolution", "8,3,4"], "--resolution takes 8 integers"),
        (["--set", "T_1=abc"], "T_1 must be a number in [0, T_2), got 'abc'"),
        (["--set", "np=2.5"], "np must be an integer in [1, cells / 1000]"),
        (["--set", "L_e=nan"], "L_e must be a finite number"),
        (["--t2", "nan"], "T_2 must be a finite number, got nan"),
        (["--set", "L_e=1e9"], "L_e must be in (0, 50 R]"),
        (["--np", "1000"], "np (MPI ranks) must be an integer in [1, 11]"),
        (["--dt", "1e-12"], "dt must be in ["),
        (["--write-interval", "1e-9"], "write_interval_T must be in ["),
    ],
)
def test_bad_values_give_one_error_line(tmp_path, capsys, args, words):
    base = dict(zip(SMALL[::2], SMALL[1::2], strict=True))
    for k in args[::2]:
        base.pop(k, None)
    rest = [x for kv in base.items() for x in kv]
    assert main(["new", str(tmp_path / "c"), *rest, *args]) == 2
    assert words in _error_line(capsys)
    assert not (tmp_path / "c").exists()


def test_new_on_a_file_under_a_file_or_in_sys(tmp_path, capsys):
    f = tmp_path / "f.txt"
    f.write_text("keep")
    assert main(["new", str(f), *SMALL]) == 2
    assert f"{f} is a file" in _error_line(capsys)
    assert main(["new", str(f / "c"), *SMALL]) == 2
    assert f"lies under the file {f}" in _error_line(capsys)
    assert f.read_text() == "keep"
    assert main(["new", "/sys/foamcases-test", *SMALL]) == 2
    assert "/sys/foamcases-test" in _error_line(capsys)
    assert not Path("/sys/foamcases-test").exists()


def test_a_path_openfoam_cannot_take_is_refused(tmp_path, capsys):
    for name in ("with space", 'quo"te', "apo'strophe"):
        assert main(["new", str(tmp_path / name), *SMALL]) == 2
        line = _error_line(capsys)
        assert "OpenFOAM cannot take" in line and name in line
        assert not (tmp_path / name).exists()


@pytest.mark.parametrize("cmd", ["run", "info"])
@pytest.mark.parametrize("damage", ["", '{"foamcases_version": "0.1.0", "spec": {"R": 1.0,',
                                    "[1, 2]", '{"foamcases_version": "0.1.0"}',
                                    '{"foamcases_version": "0.1.0", "spec": {"np": "x"}}'])
def test_a_damaged_case_json_is_named(tmp_path, capsys, cmd, damage):
    case = write_case(CaseSpec(**BASE), tmp_path / "c")
    (case / "case.json").write_text(damage)
    assert main([cmd, str(case)]) == 2
    line = _error_line(capsys)
    assert str(case / "case.json") in line and ("damaged" in line or "refused" in line)
    assert (case / "case.json").read_text() == damage


def test_a_damaged_run_json_is_named_by_info(tmp_path, capsys):
    case = write_case(CaseSpec(**BASE), tmp_path / "c")
    (case / "run.json").write_text('{"status": "fini')
    assert main(["info", str(case)]) == 2
    assert f"{case / 'run.json'} is damaged (not valid JSON at line 1" in _error_line(capsys)
    assert (case / "run.json").read_text() == '{"status": "fini'


# ---- the lock ---------------------------------------------------------------------------------

def test_a_held_lock_refuses_and_a_stale_one_is_taken_over(tmp_path):
    case = write_case(CaseSpec(**BASE), tmp_path / "c")
    said: list[str] = []
    with case_lock(case, said.append):
        with pytest.raises(LockError, match=f"being run by process {os.getpid()}"):
            with case_lock(case, said.append):
                pass
    assert (case / LOCK_NAME).read_text() == ""  # released: names nobody
    # A runner killed with SIGKILL leaves its lock file; its flock died with it.
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (case / LOCK_NAME).write_text(json.dumps({"pid": dead.pid, "host": "h", "command": "x",
                                              "started": "then"}))
    with case_lock(case, said.append):
        assert json.loads((case / LOCK_NAME).read_text())["pid"] == os.getpid()
    assert any(f"process {dead.pid}" in s and "stale" in s for s in said)


def test_stop_ends_every_process_of_the_session(tmp_path):
    # Open MPI gives each rank a process group of its own: a group kill misses them, the
    # session does not. The child here does the same (setpgid) and ignores SIGTERM.
    code = ("import os, signal, subprocess, sys, time\n"
            "c = subprocess.Popen([sys.executable, '-c', 'import os, signal, time; "
            "os.setpgid(0, 0); signal.signal(signal.SIGTERM, signal.SIG_IGN); "
            "print(os.getpid(), flush=True); time.sleep(60)'])\n"
            "time.sleep(60)\n")
    with (tmp_path / "log").open("w") as log:
        proc = start([sys.executable, "-c", code], tmp_path, log, dict(os.environ))
    for _ in range(100):
        if len(session_pids(proc.pid)) == 2:
            break
        time.sleep(0.05)
    members = session_pids(proc.pid)
    assert len(members) == 2 and proc.pid in members
    stop(proc, timeout=1.0)
    assert session_pids(proc.pid) == []
    for pid in members:
        assert not Path(f"/proc/{pid}").exists() or \
            Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] == "Z"


# ---- the fields a mapped case starts from ------------------------------------------------------

def _fake_source(tmp_path: Path) -> tuple[Path, str]:
    """A case with a written time: 0/'s fields with OpenFOAM's closing line, as it writes."""
    src = write_case(CaseSpec(**BASE), tmp_path / "src")
    t = "0.5"
    (src / t).mkdir()
    end = "// " + "*" * 73 + " //\n"
    for f in (src / "0").iterdir():
        (src / t / f.name).write_text(f.read_text() + end)
    return src, t


def test_a_cut_source_field_is_named_before_the_case_is_written(tmp_path, capsys):
    src, t = _fake_source(tmp_path)
    spec = CaseSpec(**{**BASE, "T_2": 0.3})
    assert check_source(spec, src).time == t
    u = src / t / "U"
    whole = u.read_text()
    for cut, words in ((whole[: len(whole) // 2], "is cut short"), ("", "is empty"),
                       (whole[-200:], "has no FoamFile header")):
        u.write_text(cut)
        assert words in (field_file_problem(u) or "")
        with pytest.raises(InitError, match=f"{u}.*{words}"):
            check_source(spec, src)
        assert main(["new", str(tmp_path / "m"), *SMALL, "--map-from", str(src)]) == 2
        assert str(u) in _error_line(capsys)
        assert not (tmp_path / "m").exists()


def test_a_mapped_start_needs_a_write_before_t2(tmp_path):
    src, t = _fake_source(tmp_path)  # starts at t = 0.5, T_0 = 0.05
    spec = CaseSpec(mesh="tiny", model="OEM", T_1=0.0, T_2=0.3, write_interval_T=0.3)
    with pytest.raises(InitError, match=r"write_interval_T = 0.3 writes no fields .* \(0, 0.25\]"):
        check_source(spec, src)


def test_a_damaged_source_run_json_is_named(tmp_path):
    src, _ = _fake_source(tmp_path)
    (src / "run.json").write_text("{")
    with pytest.raises(RecordError, match=f"{src / 'run.json'} is damaged"):
        check_source(CaseSpec(**BASE), src)


def test_unmapped_fields_are_the_ones_mapfields_did_not_interpolate():
    log = "    interpolating nut\n    interpolating k\n    interpolating p\n"
    assert unmapped_fields(log, ["U", "k", "nut", "p"]) == ["U"]
    assert unmapped_fields(log + "    interpolating U\n", ["U", "k", "nut", "p"]) == []



def test_a_write_cut_by_a_kill_is_set_aside_not_deleted(tmp_path):
    from foamcases.runner import latest_time, set_aside_cut_writes

    case = write_case(CaseSpec(**{**BASE, "np": 2}), tmp_path / "c")
    end = "// " + "*" * 73 + " //\n"
    for i in range(2):
        for t in ("0.1", "0.2"):
            d = case / f"processor{i}" / t
            d.mkdir(parents=True)
            for f in ("U", "p", "phi"):
                (d / f).write_text(f"FoamFile {{ object {f}; }}\n{end}")
    whole = _tree(case)
    assert set_aside_cut_writes(case, 2) == [] and latest_time(case) == 0.2
    (case / "processor1/0.2/p").write_text("FoamFile { object p; }\n(1 2")  # cut
    (case / "processor0/0.2/phi").unlink()  # not written yet
    said = set_aside_cut_writes(case, 2)
    assert len(said) == 1 and "t = 0.2 was cut short" in said[0]
    assert latest_time(case) == 0.1  # a resume starts from the whole write
    for i in range(2):
        assert (case / f"processor{i}/0.2.incomplete/U").exists()  # kept
    assert {k: v for k, v in _tree(case).items() if "0.2" not in k} == \
        {k: v for k, v in whole.items() if "0.2" not in k}

"""What a run may write and what it refuses: --force and --resume, the run's marker, the
lock, the range of n, unreadable checkpoints and summaries, the other solver's directory.
Every refusal is a one-line message with exit code 2 and leaves the directory as it was."""

import hashlib
import importlib.util
import json
import os
import sys
from pathlib import Path

import pytest

from hrsph_ref import resources, rundir
from hrsph_ref.__main__ import main
from hrsph_ref.params import MIN_N

ROOT = Path(__file__).resolve().parents[2]
TG2 = ["taylor-green-2d", "--n", "8", "--quiet"]


def run(*args: str, out: Path, command: str = "run") -> int:
    return main([command, *args, "--out", str(out)])


def digest(d: Path) -> dict[str, str]:
    """Every file under d and a hash of its bytes: what 'left as it was' is checked on."""
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(d.rglob("*")) if p.is_file()}


def summary(d: Path) -> dict:
    return json.loads((d / "summary.json").read_text())


@pytest.fixture
def tg(tmp_path) -> Path:
    """A completed 2-D Taylor-Green run to t = 0.05 (dt = 0.8 h / c = 0.01 at n = 8)."""
    out = tmp_path / "tg"
    assert run(*TG2, "--t-end", "0.05", out=out) == 0
    return out


def test_a_run_over_an_earlier_one_needs_force_and_then_replaces_it_whole(tg, capsys):
    before = digest(tg)
    dsl = ["double-shear-layer", "--n", "16", "--t-end", "0.002", "--quiet"]
    assert run(*dsl, out=tg) == 2
    err = capsys.readouterr().err
    assert "exists and is not empty" in err and "pass --force to replace it" in err
    assert digest(tg) == before  # nothing written beside the earlier run
    assert run(*dsl, "--force", out=tg) == 0
    s = summary(tg)
    assert s["tool"] == "hrsph_ref" and s["case"] == "double-shear-layer"
    assert s["status"] == "completed"
    # the Taylor-Green run's own files went with it: only the new run's files are there
    assert not (tg / "max_velocity.csv").exists()
    assert sorted(p.name for p in tg.iterdir()) == sorted(s["files"])
    assert sorted(p.name for p in tg.parent.iterdir()) == ["tg"]  # no sibling, no lock left


def test_force_replaces_only_an_hrsph_ref_run(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    case = tmp_path / "case"
    case.mkdir()
    (case / "case.json").write_text(json.dumps({"foamcases_version": "0.1.0"}))
    for command in ("run", "reference"):
        assert run(*TG2, "--force", out=mine, command=command) == 2
        assert "is not an hrsph_ref run" in capsys.readouterr().err
        assert run(*TG2, "--force", out=case, command=command) == 2
        assert "is a foamcases case, not an hrsph_ref run" in capsys.readouterr().err
    assert (mine / "thesis.tex").read_text() == "precious"
    assert sorted(p.name for p in mine.iterdir()) == ["thesis.tex"]
    assert sorted(p.name for p in case.iterdir()) == ["case.json"]


def test_out_a_file_or_under_a_file_is_a_message(tmp_path, capsys):
    f = tmp_path / "notes.txt"
    f.write_text("keep")
    for command in ("run", "reference"):
        assert run(*TG2, out=f, command=command) == 2
        assert f"--out {f} is a file" in capsys.readouterr().err
        assert run(*TG2, out=f / "sub", command=command) == 2
        assert f"lies under the file {f}" in capsys.readouterr().err
        assert run(*TG2, "--resume", out=f, command=command) == 2
        assert "is a file" in capsys.readouterr().err
    assert f.read_text() == "keep"


def test_resume_and_force_together_are_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        run(*TG2, "--resume", "--force", out=tmp_path / "r")
    assert e.value.code == 2 and "not allowed with argument" in capsys.readouterr().err
    with pytest.raises(ValueError, match="--resume and --force exclude each other"):
        rundir.check(tmp_path / "r", resume=True, force=True)


def test_the_body_force_option_of_custom_keeps_its_parameter(tmp_path):
    from hrsph_ref.__main__ import _parser

    a = _parser().parse_args(["run", "custom", "--stl", "b.stl", "--body-force", "1,0",
                              "--force", "--out", str(tmp_path)])
    assert a.force == "1,0" and a.replace is True


def test_a_run_is_marked_running_from_its_start(tmp_path, monkeypatch):
    # what a run killed by SIGKILL leaves: summary.json naming hrsph_ref, status running
    from hrsph_ref import solver
    from hrsph_ref.reference import spectral

    seen = []
    real_dt, real_step = solver.choose_dt, spectral.ifrk4_step

    def dt_spy(state, *a, **kw):
        seen.append(summary(out))
        return real_dt(state, *a, **kw)

    def step_spy(*a, **kw):
        seen.append(summary(out))
        return real_step(*a, **kw)

    monkeypatch.setattr(solver, "choose_dt", dt_spy)
    monkeypatch.setattr(spectral, "ifrk4_step", step_spy)
    for command in ("run", "reference"):
        out = tmp_path / command
        seen.clear()
        assert run(*TG2, "--t-end", "0.02", out=out, command=command) == 0
        first = seen[0]
        assert first["tool"] == "hrsph_ref" and first["status"] == "running"
        assert first["case"] == "taylor-green-2d" and first["parameters"]["case"]["n"] == 8
        assert f"process {os.getpid()}" in first["reason"]
        assert summary(out)["status"] == "completed" and summary(out)["tool"] == "hrsph_ref"


def test_resume_to_before_the_checkpoint_is_refused_naming_both_times(tg, capsys):
    before = digest(tg)
    assert run("taylor-green-2d", "--resume", "--t-end", "0.02", "--quiet", out=tg) == 2
    err = capsys.readouterr().err
    assert "t_end = 0.02 is before the checkpoint's t = 0.05: allowed t_end >= 0.05" in err
    assert digest(tg) == before
    # the checkpoint's own time is allowed: nothing to do, the run stays completed there
    assert run("taylor-green-2d", "--resume", "--t-end", "0.05", "--quiet", out=tg) == 0
    assert summary(tg)["t"] == pytest.approx(0.05) and summary(tg)["steps"] == 5


def test_n_has_an_upper_end_from_the_machines_memory(tmp_path, capsys):
    mem = resources.machine_memory()
    for command, dim, case in (("run", 2, "taylor-green-2d"),
                               ("reference", 3, "taylor-green-3d")):
        out = tmp_path / command
        assert run(case, "--n", "1000000000", "--quiet", out=out, command=command) == 2
        err = capsys.readouterr().err
        n_max = resources.max_n(dim)
        # independent of max_n's search: the largest n whose particles fit, by integer roots
        assert n_max**dim * resources.BYTES_PER_PARTICLE <= mem
        assert (n_max + 1) ** dim * resources.BYTES_PER_PARTICLE > mem
        assert f"n = 1000000000 is out of range: a {dim}-D run" in err
        assert f"this machine has {mem / 1e9:.3g} GB: allowed {MIN_N} <= n <= {n_max}" in err
        assert not out.exists()
    # 1 GB: 2e6 particles; 125^3 = 1 953 125 fit, 126^3 = 2 000 376 do not
    assert resources.max_n(3, memory=10**9) == 125
    assert resources.max_n(2, memory=10**9) == 1414  # 1414^2 = 1 999 396
    resources.check_memory(125, 3, MIN_N, memory=10**9)
    with pytest.raises(ValueError, match="allowed 8 <= n <= 125 in 3-D"):
        resources.check_memory(126, 3, MIN_N, memory=10**9)


@pytest.mark.parametrize("damage", ["truncated", "empty"])
def test_an_unreadable_checkpoint_is_named_and_kept(tg, tmp_path, capsys, damage):
    ckpt = tg / "checkpoint.npz"
    data = ckpt.read_bytes()
    ckpt.write_bytes(data[: len(data) // 2] if damage == "truncated" else b"")
    before = digest(tg)
    assert run("taylor-green-2d", "--resume", "--t-end", "0.1", "--quiet", out=tg) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"checkpoint {ckpt} cannot be read" in err and "left as it is" in err
    assert digest(tg) == before
    # the reference alike
    ref = tmp_path / "ref"
    assert run(*TG2, "--t-end", "0.02", out=ref, command="reference") == 0
    (ref / "checkpoint.npz").write_bytes(b"")
    before = digest(ref)
    assert run(*TG2, "--t-end", "0.02", "--resume", out=ref, command="reference") == 2
    assert f"checkpoint {ref / 'checkpoint.npz'} cannot be read (0 bytes" in \
        capsys.readouterr().err
    assert digest(ref) == before


@pytest.mark.parametrize("damage", ["truncated", "empty"])
def test_an_unreadable_summary_is_refused_by_force_and_resume_continues(tg, capsys, damage):
    s = (tg / "summary.json").read_text()
    (tg / "summary.json").write_text(s[: len(s) // 2] if damage == "truncated" else "")
    before = digest(tg)
    assert run(*TG2, "--t-end", "0.05", "--force", out=tg) == 2
    assert "no summary.json naming hrsph_ref" in capsys.readouterr().err
    assert digest(tg) == before
    # the checkpoint is the run's state: resuming continues it and writes a whole summary
    assert run("taylor-green-2d", "--resume", "--t-end", "0.08", "--quiet", out=tg) == 0
    assert summary(tg)["status"] == "completed" and summary(tg)["steps"] == 8


def test_resume_of_the_other_solvers_directory_says_which_command(tg, tmp_path, capsys):
    ref = tmp_path / "ref"
    assert run(*TG2, "--t-end", "0.02", out=ref, command="reference") == 0
    before_ref, before_tg = digest(ref), digest(tg)
    assert run("taylor-green-2d", "--resume", "--t-end", "0.1", "--quiet", out=ref) == 2
    err = capsys.readouterr().err
    assert "is a spectral reference's checkpoint, not a particle run's" in err
    assert f"python -m hrsph_ref reference taylor-green-2d --resume --out {ref}" in err
    assert run(*TG2, "--t-end", "0.05", "--resume", out=tg, command="reference") == 2
    err = capsys.readouterr().err
    assert "is a particle run's checkpoint, not a spectral reference's" in err
    assert "python -m hrsph_ref run taylor-green-2d --resume" in err
    assert digest(ref) == before_ref and digest(tg) == before_tg


def test_a_held_lock_refuses_a_second_run_and_a_stale_one_is_taken_over(tmp_path, capsys):
    out = tmp_path / "r"
    with rundir.locked(out.resolve(), log=lambda m: None):  # another writer: this test
        for extra in ([], ["--force"]):
            assert run(*TG2, "--t-end", "0.02", *extra, out=out) == 2
            err = capsys.readouterr().err
            assert f"is being written by process {os.getpid()}" in err
            assert str(rundir.lock_path(out.resolve())) in err
        assert not out.exists()
    # a lock file whose process is gone (its flock went with it): taken over, then removed
    lock = rundir.lock_path(out.resolve())
    lock.write_text(json.dumps({"pid": 999999999, "host": "h", "command": "old run",
                                "started": "then"}))
    assert run(*TG2, "--t-end", "0.02", out=out) == 0
    err = capsys.readouterr().err
    assert f"the lock {lock} of process 999999999 on h (old run, since then) is stale" in err
    assert "taken over" in err
    assert not lock.exists() and summary(out)["status"] == "completed"


def _hardcases(tmp_path: Path, monkeypatch):
    spec = importlib.util.spec_from_file_location("hrsph_hardcases",
                                                  ROOT / "benchmarks" / "hrsph_hardcases.py")
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "hrsph_hardcases", mod)
    spec.loader.exec_module(mod)
    monkeypatch.setattr(mod, "RUNS", tmp_path)
    return mod


def test_benchmark_runs_stored_without_the_marker_are_reused_replaced_or_resumed(
        tmp_path, monkeypatch):
    """benchmarks/hrsph_hardcases.py's _run on run directories as stored before summaries
    had "tool": reused if complete with the same parameters, replaced if of others, resumed
    if killed (a "running" summary)."""
    hc = _hardcases(tmp_path / "runs", monkeypatch)
    cp = {"n": 8, "t_end": 0.03}

    def strip_tool(label: str) -> dict:
        p = tmp_path / "runs" / label / "summary.json"
        s = json.loads(p.read_text())
        s.pop("tool", None)
        p.write_text(json.dumps(s))
        return s

    first = hc._run("tg", "taylor-green-2d", cp, "sph")
    assert first["status"] == "completed" and first["steps"] == 3
    old = strip_tool("tg")
    again = hc._run("tg", "taylor-green-2d", cp, "sph")  # reused: the stored summary itself
    assert again == old
    other = hc._run("tg", "taylor-green-2d", {"n": 8, "t_end": 0.02}, "sph")  # replaced
    assert other["status"] == "completed" and other["steps"] == 2 and other["tool"]
    # a run killed part-way: stopped after 2 of its 5 steps, its summary then made the
    # "running" one a SIGKILL leaves (and stripped too)
    from hrsph_ref import solver
    from hrsph_ref.cases import get_case
    from hrsph_ref.params import SolverParams

    real_dt, calls = solver.choose_dt, []

    def stop_at_3(*a, **kw):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real_dt(*a, **kw)

    monkeypatch.setattr(solver, "choose_dt", stop_at_3)
    case = get_case("taylor-green-2d")
    d = tmp_path / "runs" / "tg"
    part = solver.run(case, case.params(n=8, t_end=0.05), SolverParams(), d, progress=False,
                      force=True)
    assert part["status"] == "interrupted" and part["steps"] == 2
    s = strip_tool("tg") | {"status": "running"}
    (d / "summary.json").write_text(json.dumps(s))
    calls.clear()
    monkeypatch.setattr(solver, "choose_dt", lambda *a, **kw: calls.append(1) or real_dt(*a, **kw))
    resumed = hc._run("tg", "taylor-green-2d", {"n": 8, "t_end": 0.05}, "sph")
    assert resumed["status"] == "completed" and resumed["steps"] == 5
    assert len(calls) == 3  # continued from step 2, not started over

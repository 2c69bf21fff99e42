"""The shared rules for replacing an output directory (outdirs)."""

import json
import os
from pathlib import Path

import pytest

from outdirs import OutDirError, check_replaceable, check_target, fresh_dir, made_by, replacing


def _report(d: Path) -> Path:
    d.mkdir(parents=True)
    (d / ".analysis-report").write_text("")
    (d / "report.md").write_text("old")
    return d


@pytest.mark.parametrize("bad", ["", ".", ".."])
def test_cwd_and_parents_are_never_targets(tmp_path, monkeypatch, bad):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(OutDirError, match="--out"):
        check_replaceable(bad, "--out", "analysis", force=True)


def test_root_and_home_refused():
    with pytest.raises(OutDirError, match="root"):
        check_target("/", "--out")
    with pytest.raises(OutDirError, match="home"):
        check_target(Path.home(), "--out")


def test_file_and_path_under_file_refused(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(OutDirError, match="is a file"):
        check_target(f, "--out")
    with pytest.raises(OutDirError, match="lies under the file"):
        check_target(f / "sub", "--out")


def test_without_force_a_nonempty_dir_is_refused(tmp_path):
    d = _report(tmp_path / "r")
    with pytest.raises(OutDirError, match="--force"):
        check_replaceable(d, "--out", "analysis", force=False)
    assert (d / "report.md").read_text() == "old"


def test_foreign_and_unmarked_dirs_refused_and_kept(tmp_path):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "thesis.tex").write_text("precious")
    with pytest.raises(OutDirError, match="not an analysis report"):
        check_replaceable(user, "--out", "analysis", force=True)
    case = tmp_path / "case"
    case.mkdir()
    (case / "case.json").write_text(json.dumps({"foamcases_version": "0.1.0"}))
    assert made_by(case) == "foamcases"
    with pytest.raises(OutDirError, match="is a foamcases case, not an analysis report"):
        check_replaceable(case, "--out", "analysis", force=True)
    assert (user / "thesis.tex").read_text() == "precious" and (case / "case.json").exists()


def test_git_checkout_and_case_below_refused(tmp_path):
    d = _report(tmp_path / "r")
    (d / "sub" / ".git").mkdir(parents=True)
    with pytest.raises(OutDirError, match="git checkout"):
        check_replaceable(d, "--out", "analysis", force=True)
    d2 = _report(tmp_path / "r2")
    (d2 / "deep" / "c").mkdir(parents=True)
    (d2 / "deep" / "c" / "case.json").write_text("{}")
    with pytest.raises(OutDirError, match="holds a foamcases case"):
        check_replaceable(d2, "--out", "analysis", force=True)


def test_replacing_swaps_on_success_and_keeps_old_on_failure(tmp_path):
    d = _report(tmp_path / "r")
    with pytest.raises(RuntimeError), replacing(d, "--out", "analysis", force=True) as tmp:
        (tmp / "report.md").write_text("half")
        raise RuntimeError("disk full")
    assert (d / "report.md").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]  # no sibling left behind
    with replacing(d, "--out", "analysis", force=True) as tmp:
        assert tmp.parent == d.parent and tmp != d
        (tmp / ".analysis-report").write_text("")
        (tmp / "report.md").write_text("new")
    assert (d / "report.md").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_fresh_dir_empties_own_run(tmp_path):
    d = tmp_path / "run"
    d.mkdir()
    (d / "summary.json").write_text(json.dumps({"tool": "hrsph_ref"}))
    (d / "max_velocity.csv").write_text("stale")
    out = fresh_dir(d, "--out", "hrsph_ref", force=True)
    assert out == d.resolve() and out.is_dir() and not any(out.iterdir())
    assert os.listdir(tmp_path) == ["run"]


def test_hrsph_summaries_without_the_tool_key_are_recognised_by_their_keys(tmp_path):
    # hrsph_ref runs stored before summary.json had "tool": case, status, and parameters by
    # group (the case's, and the solver's or the reference's)
    def run_dir(name: str, summary: object) -> Path:
        d = tmp_path / name
        d.mkdir()
        (d / "summary.json").write_text(summary if isinstance(summary, str)
                                        else json.dumps(summary))
        return d

    sph = run_dir("sph", {"case": "cavity", "status": "completed",
                          "parameters": {"case": {"n": 32}, "solver": {"filter": 1.0}}})
    ref = run_dir("ref", {"case": "taylor-green-3d", "status": "interrupted",
                          "parameters": {"case": {"n": 32}, "reference": {"cfl": 0.5}}})
    assert made_by(sph) == made_by(ref) == "hrsph_ref"
    not_runs = [
        run_dir("report", {"cases": ["a"], "parameters": {"case": {}}}),  # another summary
        run_dir("other", {"tool": "elsewhere", "case": "x", "status": "completed",
                          "parameters": {"case": {}, "solver": {}}}),
        run_dir("flat", {"case": "x", "status": "completed", "parameters": {"n": 32}}),
        run_dir("cut", '{"case": "cavity", "status": "comp'),  # truncated
        run_dir("list", "[1, 2]"),
    ]
    for d in not_runs:
        assert made_by(d) is None, d.name
        with pytest.raises(OutDirError, match="is not an hrsph_ref run"):
            check_replaceable(d, "--out", "hrsph_ref", force=True)
        assert (d / "summary.json").exists()
    assert fresh_dir(sph, "--out", "hrsph_ref", force=True) == sph.resolve()
    assert not any(sph.iterdir())


def _dead_pid() -> int:
    import subprocess

    p = subprocess.Popen(["true"])
    p.wait()
    return p.pid  # reaped: no process has it (until the kernel reuses it)


def test_a_swap_stopped_between_its_renames_is_finished(tmp_path):
    d = _report(tmp_path / "r")
    pid = _dead_pid()
    old, new = tmp_path / f".r.old-{pid}", tmp_path / f".r.new-{pid}"
    d.rename(old)  # the first rename happened, then the process died
    new.mkdir()
    (new / ".analysis-report").write_text("")
    (new / "report.md").write_text("new")
    with replacing(tmp_path / "r", "--out", "analysis", force=True) as tmp:
        (tmp / ".analysis-report").write_text("")
        (tmp / "report.md").write_text("newer")
    assert (d / "report.md").read_text() == "newer"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_an_old_copy_with_nothing_in_its_place_is_put_back(tmp_path):
    d = _report(tmp_path / "r")
    old = tmp_path / f".r.old-{_dead_pid()}"
    d.rename(old)
    assert not d.exists()
    with pytest.raises(RuntimeError), replacing(d, "--out", "analysis", force=True):
        raise RuntimeError("stop")
    assert (d / "report.md").read_text() == "old"  # put back before the new attempt
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_a_live_processes_swap_is_left_alone(tmp_path):
    d = _report(tmp_path / "r")
    busy = tmp_path / ".r.new-1"  # pid 1 is alive
    busy.mkdir()
    with replacing(d, "--out", "analysis", force=True) as tmp:
        (tmp / ".analysis-report").write_text("")
    assert busy.is_dir()


def test_an_hrsph_job_directory_is_known_by_its_marker(tmp_path):
    job = tmp_path / "job"
    job.mkdir()
    (job / "job.json").write_text(json.dumps({"tool": "hrsph_ref job", "kind": "run"}))
    (job / "job.slurm").write_text("#!/bin/bash\n")
    assert made_by(job) == "hrsph_ref job"
    # another tool's --force does not replace it, and says what it is
    for tool in ("analysis", "hrsph_ref", "study"):
        with pytest.raises(OutDirError, match="is an hrsph_ref job directory, not"):
            check_replaceable(job, "--out", tool, force=True)
    assert check_replaceable(job, "--out", "hrsph_ref job", force=True) == job.resolve()
    # a job.json that another program wrote is no job directory
    (job / "job.json").write_text(json.dumps({"tool": "slurm-helper"}))
    assert made_by(job) is None
    with pytest.raises(OutDirError, match="no job.json written by `hrsph_ref job`"):
        check_replaceable(job, "--out", "hrsph_ref job", force=True)
    assert (job / "job.slurm").exists()

"""The study driver on real OpenFOAM runs: an interrupt stops the solver and exits 130 or
143, and a run's results directory is replaced only through outdirs (tool "study")."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from analysis.readers import MissingData
from foamcases.caserecord import CaseRecord
from foamcases.dictionaries import write_case
from foamcases.runner import run_case
from foamcases.spec import CaseSpec
from outdirs import OutDirError, made_by
from study import make_report, publish, run_study
from study.plan import plan

pytestmark = pytest.mark.openfoam
REPO = Path(run_study.__file__).resolve().parents[1]


def _tree(d: Path) -> dict[str, str]:
    return {str(p.relative_to(d)): hashlib.sha1(p.read_bytes()).hexdigest()
            for p in sorted(d.rglob("*")) if p.is_file()}


def _processes_in(d: Path) -> list[int]:
    """Live processes whose working directory is d (pisoFoam, mpirun and its ranks)."""
    out = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            if Path(os.readlink(p / "cwd")).resolve() == d.resolve():
                out.append(int(p.name))
        except OSError:
            continue
    return out


@pytest.mark.parametrize("signals, code", [(("SIGINT",), 130), (("SIGTERM",), 143),
                                           (("SIGTERM", "SIGTERM", "SIGINT"), 143)])
def test_interrupt_stops_the_solver_and_exits_with_the_signal_code(tmp_path, signals, code):
    cases, runs = tmp_path / "cases", tmp_path / "runs"
    proc = subprocess.Popen(
        [sys.executable, "-m", "study.run_study", "--mesh", "tiny", "--only", "spinup_100",
         "--cases", str(cases), "--results", str(runs)],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    case = cases / "tiny" / "spinup_100"
    log = case / "log.pisoFoam"
    t0 = time.monotonic()
    try:
        # until the solver has taken a few steps (T = 0..15: it runs far longer than this)
        while not (log.exists() and log.read_text(errors="replace").count("\nTime = ") >= 3):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() - t0 < 600, "pisoFoam did not start"
            time.sleep(0.5)
        assert _processes_in(case), "no solver process found in the case"
        for name in signals:
            proc.send_signal(getattr(signal, name))
            time.sleep(0.3)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, err
    assert "interrupted by " + signals[0] in err
    assert _processes_in(case) == []  # the solver was stopped and waited for
    # the case is kept to resume; no results directory, not even a partial one
    assert (case / "case.json").exists() and log.exists()
    assert not (runs / "tiny").exists() or list((runs / "tiny").iterdir()) == []


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    root = tmp_path_factory.mktemp("driver")
    spec = CaseSpec(model="OEM", opening=1.0, mesh="tiny", T_1=0.02, T_2=0.06,
                    write_interval_T=0.03)
    case = write_case(spec, root / "cases" / "tiny" / "open100_OEM")
    run_case(case, progress=False, log_fn=lambda s: None)
    return case


def _run():
    return next(r for r in plan("tiny") if r.name == "open100_OEM")


def test_results_are_published_through_outdirs(finished, tmp_path):
    run = _run()
    runs = tmp_path / "runs" / "tiny"
    out = runs / run.name
    run_study._publish(run, run_study.spec_of(run), finished, out, None, None, None)
    assert made_by(out) == "study" and (out / ".analysis-report").is_file()
    # the committed study's reader reads it as it reads study/runs/
    loaded = make_report.load_runs(runs)
    cells = CaseRecord.read(finished).derived.cells
    assert loaded[run.name].summary["cells"] == cells
    assert json.loads((out / "study_run.json").read_text())["name"] == run.name
    # what the study keeps of the report: its rules leave nothing to change
    assert not publish.needs_trim(out)
    assert {p.name for p in out.glob("*.png")} == {run.name + s for s in publish.KEPT_FIGURES}
    # its own results are replaced whole
    (out / "stale.png").write_text("x")
    run_study._publish(run, run_study.spec_of(run), finished, out, None, None, None)
    assert not (out / "stale.png").exists() and (out / "summary.json").exists()
    # a failure part-way (a case.json cut short) leaves them as they were, and no sibling
    bad = shutil.copytree(finished, tmp_path / "bad" / "open100_OEM")
    data = (bad / "case.json").read_bytes()
    (bad / "case.json").write_bytes(data[: len(data) // 2])
    before = _tree(out)
    with pytest.raises(MissingData, match="case.json"):
        run_study._publish(run, run_study.spec_of(run), bad, out, None, None, None)
    assert _tree(out) == before
    assert sorted(p.name for p in runs.iterdir()) == [run.name]


def test_a_directory_that_is_not_a_study_run_is_never_replaced(finished, tmp_path, capsys):
    cases, runs = tmp_path / "cases", tmp_path / "runs"
    shutil.copytree(finished, cases / "tiny" / "open100_OEM")
    args = ["--mesh", "tiny", "--only", "open100_OEM", "--reanalyse", "--cases", str(cases),
            "--results", str(runs)]
    mine = runs / "tiny" / "open100_OEM"
    mine.mkdir(parents=True)
    (mine / "draft.md").write_text("mine")
    assert run_study.main(args) == 2
    assert "not a study run's results" in capsys.readouterr().err
    assert _tree(mine) == {"draft.md": hashlib.sha1(b"mine").hexdigest()}
    # a run is refused before its solver starts, not when its results are published
    t0 = time.monotonic()
    assert run_study.main([*args[:4], "--cases", str(tmp_path / "fresh"), "--results",
                           str(runs)]) == 2
    assert time.monotonic() - t0 < 30 and not (tmp_path / "fresh" / "tiny").exists()
    with pytest.raises(OutDirError):
        run_study._publish(_run(), run_study.spec_of(_run()), finished, mine, None, None, None)
    shutil.rmtree(mine)
    assert run_study.main(args) == 0 and made_by(mine) == "study"


def test_a_missing_or_damaged_source_is_one_line_and_exit_2(tmp_path, capsys):
    args = ["--mesh", "tiny", "--only", "open100_OEM", "--cases", str(tmp_path / "cases"),
            "--results", str(tmp_path / "res")]
    assert run_study.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "spinup_100 is not a foamcases case: no case.json" in err[0]
    src = tmp_path / "cases" / "tiny" / "spinup_100"
    src.mkdir(parents=True)
    (src / "case.json").write_text('{"foamcases_version": "0.1.0", "spec": {')
    assert run_study.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {src / 'case.json'} is damaged (not valid JSON at line 1, column "
                   "41): restore it from a copy, or move it aside"]
    assert not (tmp_path / "res" / "tiny" / "open100_OEM").exists()

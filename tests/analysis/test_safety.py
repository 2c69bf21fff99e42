"""`python -m analysis report` on a real tiny case: it never replaces what it did not make, a
damaged input is named (and its measure skipped, or the report refused for case.json), and a
failure part-way leaves the old report whole."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest

from analysis.__main__ import main
from foamcases.dictionaries import write_case
from foamcases.runner import run_case
from foamcases.spec import CaseSpec

pytestmark = pytest.mark.openfoam


def _tree(d: Path) -> dict[str, str]:
    """Every file below d with a hash of its bytes: what 'nothing lost' is checked against."""
    return {str(p.relative_to(d)): hashlib.sha1(p.read_bytes()).hexdigest()
            for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    root = tmp_path_factory.mktemp("safety")
    # Fields every T = 0.01: four time folders in the averaging window, so that the sampling
    # error of S reads the instantaneous U of each.
    spec = CaseSpec(model="OEM", opening=1.0, mesh="tiny", T_1=0.02, T_2=0.06,
                    write_interval_T=0.01)
    case = write_case(spec, root / "case")
    run_case(case, progress=False, log_fn=lambda s: None)
    good = root / "good"
    assert main(["report", str(case), "--out", str(good), "--no-full-field"]) == 0
    return case, good, json.loads((good / "summary.json").read_text())["case"]


def _copy(base, tmp_path: Path) -> tuple[Path, Path]:
    case, good, _ = base
    c = shutil.copytree(case, tmp_path / "case")
    out = shutil.copytree(good, tmp_path / "report")
    return c, out


def _latest(case: Path, kind: str) -> Path:
    return max((case / "postProcessing" / kind).iterdir(), key=lambda d: float(d.name))


def _truncate(path: Path, frac: float = 0.5) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * frac)])


def test_report_refuses_the_case_it_reports_on_and_its_parent(base, tmp_path, capsys):
    c, _ = _copy(base, tmp_path)
    before = _tree(tmp_path)
    for out in (c, tmp_path):
        assert main(["report", str(c), "--out", str(out), "--force"]) == 2
        assert "holds the case" in capsys.readouterr().err
    assert _tree(tmp_path) == before


def test_force_replaces_only_an_analysis_report(base, tmp_path, capsys):
    c, out = _copy(base, tmp_path)
    mine = tmp_path / "thesis"
    mine.mkdir()
    (mine / "chapter.tex").write_text("precious")
    assert main(["report", str(c), "--out", str(mine), "--force", "--no-full-field"]) == 2
    assert "not an analysis report" in capsys.readouterr().err
    assert (mine / "chapter.tex").read_text() == "precious"
    # without --force even its own report stays
    old = _tree(out)
    assert main(["report", str(c), "--out", str(out), "--no-full-field"]) == 2
    assert "--force" in capsys.readouterr().err and _tree(out) == old
    (out / "stale.csv").write_text("x")
    assert main(["report", str(c), "--out", str(out), "--force", "--no-full-field"]) == 0
    assert (out / ".analysis-report").is_file() and not (out / "stale.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case", "report", "thesis"]


def test_damaged_case_json_refuses_the_report_and_keeps_the_old_one(base, tmp_path, capsys):
    # Two cases: the first is measured, the second's case.json is cut short. The report is
    # refused with the file named, the old report stays as it was, no partial one is left.
    c, out = _copy(base, tmp_path)
    bad = shutil.copytree(c, tmp_path / "bad")
    _truncate(bad / "case.json")
    old = _tree(out)
    assert main(["report", str(c), str(bad), "--out", str(out), "--force",
                 "--no-full-field"]) == 2
    err = capsys.readouterr().err
    assert str(bad / "case.json") in err and "unreadable" in err
    assert _tree(out) == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad", "case", "report"]


def _mean_field(case: Path) -> Path:
    return case / _latest(case, "planes").name / "UMean"


def _time_U(case: Path) -> Path:
    # a time folder inside the averaging window that is not the latest
    t = sorted((d for d in case.iterdir() if d.is_dir() and d.name[0].isdigit()
                and float(d.name) > 0), key=lambda d: float(d.name))[-2]
    return t / "U"


# file kind -> (the file in a case, the note that must name it)
DAMAGE = {
    "UMean": (_mean_field, "face_layers"),
    "U": (_time_U, "swirl_number_sem_skipped"),
    "plane": (lambda c: _latest(c, "planes") / "z3.vtp", "plane_z3"),
    "line": (lambda c: _latest(c, "lines") / "z1_U_UMean.xy", "profile_z1"),
    "wall line": (lambda c: _latest(c, "lines") / "wall_U_UMean.xy",
                  "separation_length_over_R"),
    "probe": (lambda c: c / "postProcessing/probes/0/U", "stat_error"),
    "run.json": (lambda c: c / "run.json", "cost"),
}


@pytest.mark.parametrize("kind", list(DAMAGE))
def test_a_damaged_input_is_named_and_only_its_measure_is_lost(base, tmp_path, kind, capsys):
    _, _, good = base
    c, out = _copy(base, tmp_path)
    where, key = DAMAGE[kind]
    path = where(c)
    _truncate(path)
    case_before = _tree(c)
    assert main(["report", str(c), "--out", str(out), "--force", "--no-full-field"]) == 0
    assert _tree(c) == case_before  # the case is read, never written
    s = json.loads((out / "summary.json").read_text())["case"]
    note = s["notes"][key]
    assert str(path) in note and "unreadable" in note
    md = (out / "report.md").read_text()
    assert f"`{key}`" in md and str(path) in md
    assert str(path) in capsys.readouterr().err  # said on the command line too
    if kind == "UMean":
        # the fall-back: the plane cuts' numbers, which the good report keeps under "cut"
        assert s["flux_source"] == "cuts"
        assert s["swirl_number"] == pytest.approx(good["cut"]["swirl_number"], rel=1e-12)
    elif kind == "U":
        # three of the four samples left: the mean of the others, not a made-up sample
        assert s["swirl_number_sem"]["samples"] == 4
        assert good["swirl_number_sem"]["samples"] == 4
        assert s["swirl_number_sem"]["mean_of_samples"] != good["swirl_number_sem"][
            "mean_of_samples"]
        assert s["swirl_number"] == good["swirl_number"]
    elif kind == "plane":
        assert s["cut"]["swirl_number"][3] is None
        assert s["cut"]["swirl_number"][2] == good["cut"]["swirl_number"][2]
    elif kind == "line":
        assert s["lamb_oseen"]["z1"] is None and s["centre_slope"]["z1"] is None
        assert s["centre_slope"]["z3"] == good["centre_slope"]["z3"]
    elif kind == "wall line":
        assert s["separation_length_over_R"] is None
    elif kind == "probe":
        assert s["stat_error"] is None and good["stat_error"] is not None
    elif kind == "run.json":
        assert s["cost"] is None and good["cost"]["steps"] > 0
    # every other measure is the good report's
    assert s["S_d"] == good["S_d"] and s["cells"] == good["cells"]


def test_a_damaged_mean_field_with_the_full_field_figures(base, tmp_path):
    # The vorticity map reads the latest time's UMean through VTK: the damaged file must not
    # give a traceback there either.
    c, out = _copy(base, tmp_path)
    _truncate(_mean_field(c))
    assert main(["report", str(c), "--out", str(out), "--force"]) == 0
    s = json.loads((out / "summary.json").read_text())["case"]
    assert str(_mean_field(c)) in s["notes"]["face_layers"]


# The later signals land while VTK reads the full field (readers defer them, see
# outdirs.interrupts: raised inside VTK's callbacks they crashed the report with SIGSEGV).
@pytest.mark.parametrize("delay", [0.0, 1.0, 2.5])
def test_an_interrupted_report_leaves_nothing_and_exits_143(base, tmp_path, delay):
    import signal
    import subprocess
    import sys
    import time

    c, out = _copy(base, tmp_path)
    old = _tree(out)
    proc = subprocess.Popen([sys.executable, "-m", "analysis", "report", str(c), "--out",
                             str(out), "--force"], stderr=subprocess.PIPE, text=True)
    # until the temporary sibling exists: the report is being written
    t0 = time.monotonic()
    while not any(p.name.startswith(".report.new-") for p in tmp_path.iterdir()):
        assert proc.poll() is None and time.monotonic() - t0 < 300
        time.sleep(0.05)
    time.sleep(delay)
    assert proc.poll() is None, "the report ended before the signal: no interrupt tested"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert _tree(out) == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case", "report"]


def test_a_case_is_a_convergence_level_measured_on_the_fly(base):
    import re

    from analysis.convergence_report import load_level

    case, _, good = base
    lv = load_level(case)
    assert lv.cells == good["cells"]
    # the geometry's volume against the mesh's own (checkMesh), whose polygons are inscribed
    # in the circles: within 1 %, and above it
    mesh = float(re.search(r"Total volume = ([0-9.eE+-]+)\.\s",
                           (case / "log.checkMesh").read_text()).group(1))
    assert mesh < lv.volume == pytest.approx(mesh, rel=0.01)
    assert lv.summary["swirl_number"] == pytest.approx(good["swirl_number"], rel=1e-12)

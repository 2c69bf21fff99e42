"""The committed study report holds only numbers that the committed runs hold."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from foamcases.caserecord import CaseRecord
from study import make_report
from tests.study.mdtables import table_rows as _table_rows

STUDY = Path(make_report.__file__).resolve().parent
RUNS = sorted(p for p in (STUDY / "runs").glob("*/*/summary.json"))
MESHES = sorted({p.parent.parent.name for p in RUNS})

pytestmark = pytest.mark.skipif(not RUNS or not (STUDY / "README.md").exists(),
                                reason="no study run and report committed yet")


def _summaries(mesh: str) -> dict[str, dict]:
    return {p.parent.name: json.loads(p.read_text())[p.parent.name] for p in RUNS
            if p.parent.parent.name == mesh}




def test_readme_is_what_the_runs_give():
    assert make_report.main(["--check"]) == 0


@pytest.mark.parametrize("mesh", MESHES)
def test_runs_table_numbers_are_the_summaries(mesh):
    text = (STUDY / "README.md").read_text()
    rows = _table_rows(text, f"{mesh} run | opening")
    summaries = _summaries(mesh)
    assert {r[0] for r in rows} == set(summaries)
    for r in rows:
        s = summaries[r[0]]
        assert int(r[3]) == s["cells"]
        S = s["swirl_number"]
        for col, k in ((9, 1), (10, 3), (11, 5), (12, 6)):
            want = "n/a" if S is None or S[k] is None else f"{S[k]:.3g}"
            assert r[col] == want, (r[0], col)


@pytest.mark.parametrize("mesh", MESHES)
def test_ladder_errors_recomputed_from_the_summaries(mesh):
    text = (STUDY / "README.md").read_text()
    summaries = _summaries(mesh)
    ladder = [r.name for r in make_report.load_runs(STUDY / "runs" / mesh).values()
              if r.in_ladder]
    if len(ladder) < 2:
        pytest.skip("ladder not run yet")
    rows = _table_rows(text, f"{mesh} run | scale (cells/R)")
    assert {r[0] for r in rows} == set(ladder)
    finest = max(ladder, key=lambda n: summaries[n]["cells"])
    for r in rows:
        d = STUDY / "runs" / mesh / r[0]
        cpu_h = json.loads((d / "run.json").read_text())["total"]["cpu_s"] / 3600
        study = json.loads((d / "study_run.json").read_text())
        assert float(r[8]) == pytest.approx(cpu_h / (study["T_2"] - study["T_start"]),
                                            rel=5e-3)
        q = summaries[r[0]]["volume_flux_norm"][1:]
        assert [float(x) for x in r[10].split("-")] == pytest.approx([min(q), max(q)],
                                                                    rel=5e-3)
        if r[0] == finest:
            assert r[5] == "n/a"
            continue
        a, b = summaries[r[0]]["swirl_number"], summaries[finest]["swirl_number"]
        want = max(abs(x - y) for x, y in zip(a, b, strict=True)
                   if x is not None and y is not None)
        assert float(r[5]) == pytest.approx(want, rel=5e-3), r[0]


def test_a_number_no_run_holds_is_refused():
    studies = make_report.load_studies()
    mesh = studies[0].mesh
    with pytest.raises(KeyError, match="no run in study/runs holds"):
        make_report.render(studies, template=f"S = @{{{mesh}.open100_LDOEM.swirl_number.z9}}")
    with pytest.raises(KeyError, match="no run in study/runs holds"):
        make_report.render(studies, template="S = @{nomesh.open100_LDOEM.cells}")
    runs = studies[0].runs
    name = next(iter(runs))
    out = make_report.render(studies, template=f"@{{{mesh}.{name}.cells}}")
    assert re.search(rf"\b{runs[name].summary['cells']}\b", out)


@pytest.mark.parametrize("mesh", MESHES)
def test_fit_and_separation_rows_are_the_summaries(mesh):
    runs = make_report.load_runs(STUDY / "runs" / mesh)
    rows = make_report.profile_rows(runs)
    summaries = _summaries(mesh)
    nulled = 0
    for line in rows["fit_rows"].splitlines():
        name, key, better, omega, c = [x.strip() for x in line.strip("|").split("|")][:5]
        lo = summaries[name]["lamb_oseen"][key]
        # a fit whose c lies beyond the largest |x| <= 0.9 R of the profile found no core
        x = runs[name].profiles[key][0]
        no_core = lo is None or lo["c"] > np.max(np.abs(x[np.abs(x) <= 0.9]))
        nulled += no_core and lo is not None
        assert omega == ("n/a" if no_core else f"{lo['Omega']:.3g}")
        assert c == ("n/a" if no_core else f"{lo['c']:.3g}")
        want = "solid_body" if no_core else summaries[name]["better_fit"][key] or "n/a"
        assert better.replace("-", "_").lower() == want
    assert nulled > 0  # the study holds such fits (c up to the optimiser's bound, 900 R)
    for line in rows["sep_rows"].splitlines():
        name = line[2:].split(":")[0]
        length = summaries[name]["separation_length_over_R"]
        assert line.split(": ")[1].startswith(f"{length:.3g} " if length is not None else "n/a")


def test_a_swap_left_half_done_is_not_read_as_a_run(tmp_path):
    # A crash between the two renames of a results swap leaves .NAME.old-PID beside NAME: the
    # report reads NAME alone, and the half-swapped copy does not count twice.
    import shutil

    mesh = tmp_path / "tiny"
    src = STUDY / "runs" / "tiny" / "open100_LDOEM"
    shutil.copytree(src, mesh / "open100_LDOEM")
    shutil.copytree(src, mesh / ".open100_LDOEM.old-123")
    runs = make_report.load_runs(mesh)
    assert list(runs) == ["open100_LDOEM"]
    assert runs["open100_LDOEM"].summary["swirl_number"] == \
        json.loads((src / "summary.json").read_text())["open100_LDOEM"]["swirl_number"]
    assert [s.mesh for s in make_report.load_studies(tmp_path)] == ["tiny"]


def test_a_run_is_named_by_the_model_class_it_ran():
    # DOEM's class changed: the runs record which one they ran, and the report names that.
    assert make_report.model_as_run(
        {"les_model": {"name": "DOEM", "openfoam_type": "dynamicGlobalKEqn"}}) == "DOEMvw"
    assert make_report.model_as_run(
        {"les_model": {"name": "DOEM", "openfoam_type": "dynOneEqEddy"}}) == "DOEM"
    assert make_report.model_as_run(
        {"les_model": {"name": "LDOEM", "openfoam_type": "dynamicKEqn"}}) == "LDOEM"
    for mesh in MESHES:
        for p in (STUDY / "runs" / mesh).glob("*_DOEM/case.json"):
            if not (p.parent / "summary.json").exists():  # a failed run: not in the table
                continue
            cls = CaseRecord.read(p.parent, strict=False).les_model.openfoam_type
            row = next(r for r in _table_rows((STUDY / "README.md").read_text(),
                                              f"{mesh} run") if r[0] == p.parent.name)
            assert row[2] == {"dynamicGlobalKEqn": "DOEMvw", "dynOneEqEddy": "DOEM"}[cls]

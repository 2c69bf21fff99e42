"""The README's flow-features section: the runs it names and what each lacks are what the
committed files say, and its values are the summaries' (on a run with every measure)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from analysis import features as analysis_features
from foamcases.caserecord import CaseRecord
from study import flowfeatures, make_report
from tests.study.mdtables import table_rows as _table_rows

STUDY = Path(make_report.__file__).resolve().parent
DATA = Path(__file__).resolve().parent / "data"
RUNS = sorted(p.parent for p in (STUDY / "runs").glob("*/*/summary.json"))
# the measures that analysis.features writes into a summary, spelled out here
MEASURES = ("recirculation", "streamline_rotation", "resolution", "liner_boundary_layer",
            "wall_stats", "vortex_core_motion", "pod", "resolution_planes",
            "monitor_turbulence")

pytestmark = pytest.mark.skipif(not RUNS, reason="no study run committed yet")


def _section(text: str) -> str:
    start = text.index("\n## Flow features\n")
    return text[start:text.index("\n## ", start + 5)]




def test_every_measure_of_the_analysis_is_in_the_section():
    assert set(flowfeatures.KEYS) == set(MEASURES)
    assert set(MEASURES) == set(analysis_features.KEYS + analysis_features.PLANE_KEYS)


def test_the_section_names_every_analysed_run_and_what_it_lacks():
    section = _section((STUDY / "README.md").read_text())
    rows = _table_rows(section, "run | cells | inputs not written")
    committed = {f"{d.parent.name}/{d.name}": d for d in RUNS}
    assert sorted(r[0] for r in rows) == sorted(committed)  # each once
    assert f"Of the {len(committed)} analysed runs" in section
    for key, cells, not_written, without in rows:
        d = committed[key]
        spec = CaseRecord.read(d, strict=False).spec
        s = json.loads((d / "summary.json").read_text())[d.name]
        assert int(cells) == s["cells"]
        lacks = [name for name, has in (("wall statistics", spec.wall_stats),
                                        ("plane series", spec.plane_series_T))
                 if not has]
        assert not_written == (", ".join(lacks) or "-"), key
        absent = [k for k in MEASURES if k not in s]
        null = [k for k in MEASURES if k in s and s[k] is None]
        if len(absent) == len(MEASURES):
            assert without.startswith("all ("), key
            continue
        for k in MEASURES:
            assert (f"`{k}`" in without) == (k in absent or k in null), (key, k)
        assert (without == "-") == (not absent and not null)


def _run_with_every_measure(root: Path) -> Path:
    """The committed tiny open100_LDOEM with the measures of a real tiny run (fixture) in its
    summary, a case.json that asked for the samples, and the run's vortex-centre series."""
    src = STUDY / "runs" / "tiny"
    mesh = root / "tiny"
    for name in ("open100_LDOEM", "open100_OEM", "ladder_n14p5", "open050_LDOEM"):
        shutil.copytree(src / name, mesh / name)
    d = mesh / "open100_LDOEM"
    feats = json.loads((DATA / "features_summary.json").read_text())
    sj = d / "summary.json"
    summary = json.loads(sj.read_text())
    summary["open100_LDOEM"].update({k: v for k, v in feats.items() if k != "notes"})
    sj.write_text(json.dumps(summary))
    case = json.loads((d / "case.json").read_text())
    case["spec"].update(wall_stats=True, plane_series_T=0.02)
    (d / "case.json").write_text(json.dumps(case))
    for p in ("z1", "z3"):
        shutil.copy(DATA / f"vortex_centre_{p}.csv", d / f"open100_LDOEM_vortex_centre_{p}.csv")
    # OEM: analysed with the measures, but written without the wall statistics
    d = mesh / "open100_OEM"
    summary = json.loads((d / "summary.json").read_text())
    s = summary["open100_OEM"]
    s.update({k: v for k, v in feats.items() if k != "notes"})
    s["wall_stats"] = None
    s["notes"] = {"wall_stats": "no wallShearStress in the case: it was written without "
                                "--wall-stats"}
    (d / "summary.json").write_text(json.dumps(summary))
    return root


def test_values_come_from_the_finest_ldoem_run_that_has_them(tmp_path):
    root = _run_with_every_measure(tmp_path / "runs")
    runs = make_report.published(make_report.load_studies(root))
    figs = flowfeatures.figures(runs, tmp_path / "figs")
    v = flowfeatures.placeholders(runs, figs)
    feats = json.loads((DATA / "features_summary.json").read_text())
    liner = feats["wall_stats"]["patches"]["liner"]

    rows = {r[1]: r for r in _table_rows(v["features.finest_table"], "measure | quantity")}
    assert rows["y+ mean"][2:] == [f"{liner['yplus_mean']:.3g}", "tiny/open100_LDOEM (11634)",
                                   "none yet", "-"]
    st = feats["vortex_core_motion"]["z1"]["St"]
    assert rows["St z_1"][2] == f"{st:.3g}"
    assert rows["mode 1, z_1"][2] == f"{feats['pod']['z1']['energy_fraction'][0]:.2g}"
    # the finer LDOEM run (coarse's mesh in the tiny ladder) has none: said by name
    assert "tiny/ladder_n14p5 (96936 cells) lacks every measure" in v["features.finer_without"]
    assert "the finest (10899 cells: tiny/open050_LDOEM)" in v["features.finer_without"]

    tables = v["features.value_tables"]
    wall = _table_rows(tables[tables.index("(`wall_stats`"):], "run | cells")
    assert [r[0] for r in wall] == ["tiny/open100_LDOEM"]
    motion = _table_rows(tables[tables.index("(`vortex_core_motion`"):], "run | cells")
    assert {r[0] for r in motion} == {"tiny/open100_LDOEM", "tiny/open100_OEM"}

    missing = {r[0]: r for r in _table_rows(v["features.missing_table"], "run | cells")}
    assert missing["tiny/open100_LDOEM"][2:] == ["-", "-"]
    assert missing["tiny/open100_OEM"][3] == "`wall_stats` (no wallShearStress in the case)"
    assert missing["tiny/ladder_n14p5"][2] == "wall statistics, plane series"
    assert "1 carry every measure (tiny/open100_LDOEM)" in v["features.counts"]

    # the figure is drawn from the published series, for the finest such run
    assert [f for f, _ in figs] == ["vortex_motion_open100.png"]
    assert (tmp_path / "figs" / "vortex_motion_open100.png").stat().st_size > 10_000
    assert "tiny/open100_LDOEM" in figs[0][1] and "figures/vortex_motion_open100.png" in \
        v["features.figures"]

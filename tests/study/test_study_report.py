"""The committed study report holds only numbers that the committed runs hold."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from study import make_report

STUDY = Path(make_report.__file__).resolve().parent
RUNS = sorted(p for p in (STUDY / "runs").glob("*/summary.json"))

pytestmark = pytest.mark.skipif(not RUNS or not (STUDY / "README.md").exists(),
                                reason="no study run and report committed yet")


def _summaries() -> dict[str, dict]:
    return {p.parent.name: json.loads(p.read_text())[p.parent.name] for p in RUNS}


def _table_rows(text: str, first_header: str) -> list[list[str]]:
    lines = text.splitlines()
    start = next(i for i, s in enumerate(lines) if s.startswith(f"| {first_header} |"))
    rows = []
    for s in lines[start + 2:]:
        if not s.startswith("|"):
            break
        rows.append([c.strip() for c in s.strip("|").split("|")])
    return rows


def test_readme_is_what_the_runs_give():
    assert make_report.main(["--check"]) == 0


def test_runs_table_numbers_are_the_summaries():
    text = (STUDY / "README.md").read_text()
    rows = _table_rows(text, "run | opening")
    summaries = _summaries()
    assert {r[0] for r in rows} == set(summaries)
    for r in rows:
        s = summaries[r[0]]
        assert int(r[3]) == s["cells"]
        S = s["swirl_number"]
        for col, k in ((9, 1), (10, 3), (11, 5), (12, 6)):
            want = "n/a" if S is None or S[k] is None else f"{S[k]:.3g}"
            assert r[col] == want, (r[0], col)


def test_ladder_errors_recomputed_from_the_summaries():
    text = (STUDY / "README.md").read_text()
    rows = _table_rows(text, "run | scale (cells/R)")
    summaries = _summaries()
    ladder = [n for n in summaries if n.startswith("ladder_")]
    if len(ladder) < 2:
        pytest.skip("ladder not run yet")
    finest = max(ladder, key=lambda n: summaries[n]["cells"])
    for r in rows:
        if r[0] == finest:
            assert r[5] == "n/a"
            continue
        a, b = summaries[r[0]]["swirl_number"], summaries[finest]["swirl_number"]
        want = max(abs(x - y) for x, y in zip(a, b, strict=True)
                   if x is not None and y is not None)
        assert float(r[5]) == pytest.approx(want, rel=5e-3), r[0]


def test_a_number_no_run_holds_is_refused():
    runs, stab = make_report.load_runs(), make_report.load_stability()
    with pytest.raises(KeyError, match="no run in study/runs holds"):
        make_report.render(runs, stab, [], template="S = @{open100_LDOEM.swirl_number.z9}")
    name = next(iter(runs))
    out = make_report.render(runs, stab, [], template=f"@{{{name}.cells}}")
    assert re.search(rf"\b{runs[name].summary['cells']}\b", out)

"""docs/scaling.md and docs/cluster.md state what the committed scaling benchmark gives."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from hrsph_ref import job
from hrsph_ref.cases import get_case
from hrsph_ref.reference.run import ReferenceParams

ROOT = Path(__file__).resolve().parents[2]


def test_scaling_tables_are_the_benchmarks():
    page = (ROOT / "docs/scaling.md").read_text().splitlines()
    table = set((ROOT / "benchmarks/results/reference_scaling.md").read_text().splitlines())
    rows = [r for r in page if r.startswith("| ") and "^3" in r]
    assert len(rows) == 8 + 4 + 12
    assert all(r in table for r in rows), [r for r in rows if r not in table]


def test_cost_of_the_512_octant_is_the_job_estimate():
    text = (ROOT / "docs/cluster.md").read_text()
    hours = float(re.search(r"\*\*about (\d+) core hours\*\*", text)[1])
    case = get_case("taylor-green-3d")
    cp = case.params(n=512, t_end=20.0)
    steps = job.estimated_steps(case, cp, ReferenceParams(symmetry="mirror"))
    est = steps * job.core_seconds_per_step("mirror", 512) / 3600
    assert hours == pytest.approx(est, abs=0.5)
    # 0.5 h / (2 U): the Taylor-Green field's sum of maximum speeds is 2
    assert steps == math.ceil(20.0 / (0.5 * 2 * math.pi / 512 / 2))
    bench = json.loads((ROOT / "benchmarks/results/reference_scaling.json").read_text())
    c = bench["cost_s_per_point_log2"]["mirror"]
    assert est == pytest.approx(steps * c * 256**3 * 24 / 3600, rel=0.01)

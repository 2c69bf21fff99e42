"""The study plans: every run starts from a run before it, after that run ends, and has enough
plane samples in its window for the error of S."""

from __future__ import annotations

import pytest

from foamcases.spec import PRESET_SCALE
from study.plan import LADDERS, plan
from study.run_study import spec_of


@pytest.mark.parametrize("mesh", sorted(LADDERS))
def test_sources_come_first_and_end_before_the_run_starts(mesh):
    runs = plan(mesh)
    seen = {}
    for r in runs:
        assert r.key not in seen, r.key
        if r.map_from:
            src = seen[r.map_from]  # KeyError: the source runs later or not at all
            assert src.T_2 < r.T_1 < r.T_2, r.key
            assert src.opening == r.opening, r.key
        seen[r.key] = r
        spec = spec_of(r)  # a valid CaseSpec
        assert spec.T_2 == r.T_2 and spec.opening == r.opening


@pytest.mark.parametrize("mesh", sorted(LADDERS))
def test_ladder_has_its_meshes_and_main_runs_enough_samples(mesh):
    runs = plan(mesh)
    ladder = {r.scale for r in runs if r.kind == "ladder" or r.in_ladder}
    assert ladder == set(LADDERS[mesh])
    assert PRESET_SCALE[mesh] in ladder and max(ladder) > PRESET_SCALE[mesh]  # a finer run
    for r in runs:
        if r.kind in ("main", "ladder", "extra"):
            # the analysis needs 3 plane samples inside (T_1, T_2]
            assert (r.T_2 - r.T_1) / r.write_T >= 3 - 1e-9, r.key


def test_coarse_plan_has_the_issue_runs():
    names = {r.key for r in plan("coarse")}
    for m in ("OEM", "DOEM", "LDOEM", "MSM"):
        assert f"coarse/open100_{m}" in names
    assert "coarse/open050_LDOEM" in names
    with pytest.raises(ValueError, match="study mesh must be one of"):
        plan("paper")


def test_list_shows_each_runs_state(tmp_path, capsys):
    from study import run_study

    assert run_study.main(["--mesh", "tiny", "--list", "--cases", str(tmp_path)]) == 0
    lines = {ln.split()[0]: ln for ln in capsys.readouterr().out.splitlines()}
    for r in plan("tiny"):
        out = run_study.STUDY / "runs" / r.key
        want = ("done" if (out / "summary.json").exists() else
                "failed" if (out / "failure.json").exists() else
                "stable" if (out / "stability.json").exists() and "stable" in
                (out / "stability.json").read_text() else None)
        if want:
            assert lines[r.key].rstrip().endswith(want) or want in lines[r.key], r.key
        elif not (out / "stability.json").exists():
            assert lines[r.key].endswith("not started"), r.key  # no case in tmp_path

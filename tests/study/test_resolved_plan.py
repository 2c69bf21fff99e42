"""The resolved family's study plan: sources first, at least 2 T on each run's own mesh,
averages over T = 25..30, and a ladder of the family's three levels."""

from __future__ import annotations

from study.plan import RESOLVED, RESOLVED_LADDERS, plan
from study.run_study import spec_of


def test_every_run_develops_two_T_on_its_own_mesh_and_averages_25_to_30():
    runs = plan("res3")
    seen = {}
    for r in runs:
        if r.map_from:
            src = seen[r.map_from]  # KeyError: the source runs later or not at all
            assert src.opening == r.opening, r.key
            if r.mesh == "res3":
                assert r.T_1 - src.T_2 >= 2.0 - 1e-9 or r.kind == "spinup", r.key
                assert src.T_2 < r.T_1 < r.T_2, r.key
        seen[r.key] = r
        spec = spec_of(r)
        assert spec.T_2 == r.T_2 and spec.opening == r.opening
        if r.mesh == "res3" and r.kind != "spinup":
            assert (r.T_1, r.T_2) == (25.0, 30.0) and (r.T_2 - r.T_1) / r.write_T == 20, r.key


def test_ladder_is_the_three_levels_and_the_study_has_its_runs():
    runs = {r.key: r for r in plan("res3")}
    ladder = {spec_of(r).mesh for r in runs.values() if r.kind == "ladder" or r.in_ladder}
    assert ladder == set(RESOLVED_LADDERS["res3"])
    for m in ("OEM", "DOEM", "LDOEM", "MSM"):
        assert spec_of(runs[f"res3/open100_{m}"]).mesh == "res3"
    assert spec_of(runs["res3/open050_LDOEM"]).opening == 0.5
    assert spec_of(runs["res3/inlet5_LDOEM"]).inlet_intensity == RESOLVED["intensity"] == 0.05
    # the cheap ladder levels run first
    order = list(runs)
    assert order.index("res3/ladder_res1") < order.index("res3/ladder_res2") < \
        order.index("res3/spinup_100")

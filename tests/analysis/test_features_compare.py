"""The feature measures' differences of a coarser copy against the finer case."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from analysis.features import compare


def _case(vol, revs, m, yplus, st):
    return SimpleNamespace(summary={
        "recirculation": {"total_volume": vol},
        "streamline_rotation": {"lines": [{"r_seed": r, "revolutions": v}
                                          for r, v in zip((0.2, 0.4), revs, strict=True)]},
        "resolution": {"cylinder": {"volume_fraction_M_above": m}},
        "wall_stats": {"patches": {"liner": {"yplus_mean": yplus}}},
        "vortex_core_motion": {"z1": {"St": st}, "z3": {"St": None}},
    })


def test_differences_where_both_cases_have_the_measure():
    d = compare(_case(0.5, (1.0, None), 0.3, 40.0, 0.8), _case(0.2, (0.75, 2.0), 0.1, 12.5, 0.6))
    assert d == {"recirculation_volume_diff": pytest.approx(0.3),
                 "revolutions_diff_r0.2": pytest.approx(0.25),
                 "M_above_0.2_cylinder_diff": pytest.approx(0.2),
                 "yplus_liner_mean_diff": pytest.approx(27.5),
                 "St_z1_diff": pytest.approx(0.2)}
    fine = SimpleNamespace(summary={})  # a case without any feature measure
    assert compare(_case(0.5, (1.0, 1.0), 0.3, 40.0, 0.8), fine) == {}

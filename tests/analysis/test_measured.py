"""The typed measure records read back every committed summary.json to the same entries,
and the one formatter prints numbers and missing values as the tables need."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from analysis.formatting import fmt
from analysis.measured import (
    PROFILE_LINES,
    Cost,
    PlaneFluxes,
    Profile,
    Separation,
    StatError,
    Window,
    profiles_summary,
)
from analysis.report import CaseResult

ROOT = Path(__file__).resolve().parents[2]
SUMMARIES = sorted((ROOT / "study" / "runs").glob("*/*/summary.json"))
PLANE_KEYS = ("swirl_number", "F_zz_norm", "F_theta_z_norm", "volume_flux_norm",
              "plane_area_norm", "swirl_number_sem", "F_theta_z_turb_norm", "nut_over_nu",
              "cut", "face_layer_z_over_R", "flux_source")


def _agrees(got, stored) -> bool:
    """got equals stored, except that a dict of got may hold keys an older summary lacks,
    each of them null (a record never invents a value the summary did not hold)."""
    if isinstance(stored, dict) and isinstance(got, dict):
        return all(k in got and _agrees(got[k], v) for k, v in stored.items()) and all(
            got[k] is None for k in got.keys() - stored.keys())
    return got == stored


def _stored() -> list[tuple[str, dict]]:
    out = []
    for f in SUMMARIES:
        for name, s in json.loads(f.read_text()).items():
            out.append((f"{f.parent.parent.name}/{name}", s))
    return out


def test_there_are_stored_summaries_with_both_flux_sources():
    sources = {s.get("flux_source") for _, s in _stored() if s["swirl_number"] is not None}
    assert len(SUMMARIES) >= 10
    assert "face layers" in sources  # the round trip covers the cut beside the layers


@pytest.mark.parametrize("name,s", _stored(), ids=[n for n, _ in _stored()])
def test_records_give_back_the_stored_summary(name, s):
    """from_summary then summary() reproduces each key a record owns, value for value."""
    pf = PlaneFluxes.from_summary(s).summary()
    for key in PLANE_KEYS:
        if key in s and s["swirl_number"] is not None:
            assert _agrees(pf[key], s[key]), key
    if s["swirl_number"] is not None:
        assert pf["flux_source"] == s.get("flux_source", "cuts")
        head = PlaneFluxes.from_summary(s).fluxes
        assert head.swirl_number == s["swirl_number"]
        assert (head.z_over_R or s["planes_z_over_R"]) == (
            s.get("face_layer_z_over_R") or s["planes_z_over_R"])
    lines = {k: Profile.from_summary(s, k) for k in PROFILE_LINES}
    ps = profiles_summary(lines)
    for key in Profile.ENTRIES:
        if key in s:
            assert _agrees(ps[key], s[key]), key
    for rec in (Separation, StatError, Cost):
        got = rec.from_summary(s).summary()
        for key, value in got.items():
            if key == "stat_error" and value is not None:
                assert {k: s[key][k] for k in value} == value
            else:
                assert value == s[key], key
    w = Window.from_summary(s)
    assert w.summary()["averaging_window"] == s["averaging_window"]
    assert w.sample_time == s["sample_time"]


def test_stored_result_carries_profiles_and_records():
    name, s = next((n, s) for n, s in _stored() if s["lamb_oseen"]["z1"] is not None)
    x = np.linspace(-1, 1, 5)
    r = CaseResult.stored(name, Path("."), s, {"z1": (x, 2 * x, 3 * x)})
    assert set(r.profiles) == {"z1"}
    np.testing.assert_array_equal(r.profiles["z1"][2], 3 * x)
    assert r.lines["z1"].lamb_oseen.c == s["lamb_oseen"]["z1"]["c"]
    assert r.fits == {} and r.meridional is None
    assert r.cost.steps == s["cost"]["steps"]


def test_a_profile_without_a_core_summarises_to_null_lamb_oseen():
    p = Profile("z5", centre_x_over_R=0.01, solid_body=None, better_fit="solid_body")
    ps = profiles_summary({"z5": p})
    assert ps["lamb_oseen"] == {"z5": None} and ps["better_fit"] == {"z5": "solid_body"}
    assert ps["vortex_centre_x_over_R"] == {"z5": 0.01}


def test_unmeasured_records_are_null_in_the_summary():
    assert PlaneFluxes().summary() == {}
    assert Separation().summary() == {"separation_length_over_R": None,
                                      "separation_zone_over_R": None}
    assert StatError().summary() == {"stat_error": None}
    assert Cost().summary() == {"cost": None}
    assert Window().summary() == {"averaging_window": None, "sample_time": None}


@pytest.mark.parametrize("v,kw,expect", [
    (None, {}, "null"),
    (None, {"why": "no core"}, "null (no core)"),
    (None, {"missing": "n/a"}, "n/a"),
    (float("nan"), {"missing": "n/a"}, "n/a"),
    (float("inf"), {}, "null"),
    (96936, {}, "96936"),
    (np.int64(96936), {}, "96936"),
    (0.123456, {}, "0.123"),
    (np.float64(0.123456), {"nd": 2}, "0.12"),
    (np.float32(2.5), {}, "2.5"),
    ("DOEM", {}, "DOEM"),
])
def test_fmt(v, kw, expect):
    assert fmt(v, **kw) == expect

"""The analysis reads case.json through foamcases.caserecord: as written (a published run of
an earlier version too), a damaged key named as the analysis names damaged inputs."""

from __future__ import annotations

import json
import math

import pytest

from analysis.readers import (
    DamagedData,
    MissingData,
    case_record,
    fluid_volume,
    read_case_record,
)
from foamcases.caserecord import CaseRecord
from foamcases.dictionaries import write_case
from foamcases.spec import CaseSpec


def test_the_record_typed_and_as_json_and_its_fluid_volume(tmp_path):
    spec = CaseSpec(mesh="tiny", model="OEM", T_1=0.0, T_2=0.3, write_interval_T=0.1)
    case = write_case(spec, tmp_path / "c", check=False)
    rec = read_case_record(case)
    assert rec == CaseRecord.read(case) and rec.spec == spec
    assert case_record(case) == json.loads((case / "case.json").read_text())
    h, R_i = spec.port_height, spec.inlet_radius
    want = math.pi * ((R_i**2 - 1.0) * h + (spec.L_c - spec.z_piston) + spec.R_e**2 * spec.L_e)
    assert fluid_volume(rec) == fluid_volume(case_record(case)) == pytest.approx(want)


def test_a_missing_or_damaged_record_is_missing_data_named(tmp_path):
    with pytest.raises(MissingData, match="no case.json"):
        read_case_record(tmp_path)
    case = write_case(CaseSpec(mesh="tiny", model="OEM"), tmp_path / "c", check=False)
    rec = json.loads((case / "case.json").read_text())
    rec["derived"]["cells"] = "many"
    (case / "case.json").write_text(json.dumps(rec))
    with pytest.raises(DamagedData) as err:
        case_record(case)
    said = str(err.value)
    assert said.startswith(f"{case / 'case.json'}: unreadable") and '"derived.cells"' in said

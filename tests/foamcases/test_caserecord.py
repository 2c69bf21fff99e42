"""case.json as a CaseRecord: what write_case writes reads back as the same record, records
of earlier versions still read, and a damaged key is refused with the file and key named."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from foamcases.__main__ import main
from foamcases.caserecord import CaseRecord, Derived, InitFrom, LesModelRecord
from foamcases.dictionaries import write_case
from foamcases.records import RecordError
from foamcases.spec import PLANES_Z_OVER_R, CaseSpec

STUDY_RUNS = Path(__file__).resolve().parents[2] / "study" / "runs"

# A record as the first versions wrote it: no "init_from" (before --map-from), a "spec"
# without wall_stats and plane_series_T, and np = 2 on a mesh that today's rule (at least
# 1000 cells per rank) gives one rank only (study/runs/tiny/ladder_n4 is such a run).
OLD = {
    "foamcases_version": "0.1.0",
    "openfoam": "v1912",
    "created": "2026-12-14T06:10:43+00:00",
    "name": "old",
    "spec": {"R": 1.0, "opening": 1.0, "h": None, "S_d_target": 0.22, "R_i": None,
             "L_c": 10.0, "R_e": 0.5, "L_e": 4.0, "core_fraction": 0.7, "V_b": 1.0,
             "Re": 100000.0, "V_r_i": 0.23, "V_theta_i": 0.11, "inlet_intensity": 0.0,
             "model": "LDOEM", "mesh": "tiny", "T_1": 17.5, "T_2": 21.0, "max_co": 0.8,
             "resolution": {"n_t": 4, "n_ra": 1, "n_rb": 2, "n_rc": 2, "n_zl": 1, "n_zp": 3,
                            "n_zc": 22, "n_ze": 7},
             "dt": None, "write_interval_T": 1.0, "np": 2},
    "derived": {"nu": 2e-05, "S_d": 0.22, "h": 1.0869565217391304, "R_i": 2.0, "L_c": 10.0,
                "V_b": 1.0, "z_piston": -1.0869565217391304, "flow_rate": 3.141592653589793,
                "rpm": 0.5252113122032546, "dt_initial": 0.013966480446927373,
                "start_average": 175.0, "end_time": 210.0, "cells": 1920, "steps_estimate": 15037,
                "delta_bl_over_R": 0.037},
    "les_model": {"name": "LDOEM", "openfoam_type": "dynamicKEqn"},
    "planes_z_over_R": list(PLANES_Z_OVER_R),
    "profile_planes": [1, 3, 5],
    "monitor_over_R": [0.27, 0.0, 0.55],
}


def _case(tmp_path: Path, record: dict) -> Path:
    case = tmp_path / "c"
    case.mkdir(parents=True)
    (case / "case.json").write_text(json.dumps(record, indent=2) + "\n")
    return case


def test_what_write_case_writes_reads_back_as_the_same_record(tmp_path):
    spec = CaseSpec(mesh="tiny", model="OEM", T_1=0.0, T_2=0.3, write_interval_T=0.1)
    init = InitFrom(str(tmp_path / "src"), "0.5", 0.05)
    case = write_case(spec, tmp_path / "mapped", check=False, init_from=init)
    text = (case / "case.json").read_text()
    rec = CaseRecord.read(case)
    assert rec.spec == spec and rec.name == "mapped" and rec.init_from == init
    assert rec.derived == Derived.of(spec) and rec.derived.cells == spec.cells
    assert rec.les_model == LesModelRecord("OEM", "kEqn")
    assert rec.planes_z_over_R == PLANES_Z_OVER_R and rec.note is None
    # the file is the record's JSON form, key for key and in its order
    assert json.dumps(rec.to_dict(), indent=2) + "\n" == text
    assert CaseRecord.from_dict(json.loads(text)) == rec
    plain = CaseRecord.read(write_case(spec, tmp_path / "plain", check=False))
    assert plain.init_from is None and json.loads((tmp_path / "plain/case.json").read_text())[
        "init_from"] is None


def test_a_record_of_an_earlier_version_is_read(tmp_path):
    case = _case(tmp_path, OLD)
    rec = CaseRecord.read(case, strict=False)
    assert rec.init_from is None and rec.spec.np == 2 and rec.derived.cells == 1920
    assert not rec.spec.wall_stats and rec.spec.plane_series_T is None  # the defaults
    assert rec.spec.cells == 1920 and rec.spec.resolution.n_zc == 22
    # to run it (or map from it) its parameters must be in today's ranges
    with pytest.raises(RecordError, match=r"its parameters are refused: np \(MPI ranks\)"):
        CaseRecord.read(case)
    # a remark added by hand is kept
    noted = CaseRecord.read(_case(tmp_path / "n", {**OLD, "note": "by hand"}), strict=False)
    assert noted.note == "by hand" and noted.to_dict()["note"] == "by hand"


@pytest.mark.skipif(not any(STUDY_RUNS.glob("*/*/case.json")), reason="no study run committed")
def test_every_committed_study_run_record_is_read():
    for p in sorted(STUDY_RUNS.glob("*/*/case.json")):
        raw = json.loads(p.read_text())
        rec = CaseRecord.read(p.parent, strict=False)
        assert rec.name == raw["name"] and rec.derived.to_dict() == raw["derived"], p
        assert rec.les_model.openfoam_type == raw["les_model"]["openfoam_type"], p
        assert (rec.init_from is None) == (raw.get("init_from") is None), p


def _broken(key: str, value: object) -> dict:
    """OLD with one rank (in today's ranges), and key (a.b: b of object a) set to value or,
    for KeyError, left out."""
    d = copy.deepcopy(OLD)
    d["spec"]["np"] = 1
    *parents, last = key.split(".")
    target = d
    for part in parents:
        target = target[part]
    if value is KeyError:
        del target[last]
    else:
        target[last] = value
    return d


@pytest.mark.parametrize("key, value, said", [
    ("les_model", 3, '"les_model" must be an object'),
    ("les_model.openfoam_type", None, '"les_model.openfoam_type" must be a string'),
    ("derived.cells", "1920", '"derived.cells" must be an integer'),
    ("derived.nu", KeyError, 'no "derived.nu"'),
    ("derived.extra", 1.0, 'unknown key "derived.extra"'),
    ("init_from", {"case": "/src", "time": "0.5"}, 'no "init_from.T"'),
    ("init_from", {"case": "/src", "time": 0.5, "T": 0.05}, '"init_from.time" must be a'),
    ("profile_planes", [1, 3.5], '"profile_planes" must be a list of integers'),
    ("monitor_over_R", [0.27, 0.0], '"monitor_over_R" must be a list of 3 numbers'),
    ("name", KeyError, 'no "name"'),
    ("stray", True, 'unknown key "stray"'),
    ("spec", [], 'no "spec" object'),
])
def test_a_bad_key_is_refused_with_its_name(tmp_path, capsys, key, value, said):
    case = _case(tmp_path, _broken(key, value))
    path = case / "case.json"
    assert CaseRecord.read(_case(tmp_path / "whole", _broken("note", "-"))).spec.np == 1
    for strict in (False, True):
        with pytest.raises(RecordError) as err:
            CaseRecord.read(case, strict=strict)
        assert str(path) in str(err.value) and said in str(err.value)
    assert main(["info", str(case)]) == 2
    out = capsys.readouterr().err
    assert f"error: {path}" in out and said in out and "Traceback" not in out


def test_a_parameter_of_the_wrong_type_is_refused_also_as_written(tmp_path):
    case = _case(tmp_path, _broken("spec.np", "x"))
    with pytest.raises(RecordError, match="its parameters are refused: np must be of type int"):
        CaseRecord.read(case, strict=False)
    with pytest.raises(RecordError, match=r"its parameters are refused: np \(MPI ranks\) must"):
        CaseRecord.read(case)

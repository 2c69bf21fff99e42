"""Written case directories: every dictionary parses, placeholders are all filled, no overwrite."""

from __future__ import annotations

import pytest
from PyFoam.RunDictionary.ParsedParameterFile import ParsedParameterFile

from foamcases.__main__ import main
from foamcases.caserecord import CaseRecord
from foamcases.dictionaries import DICTIONARIES, CaseExistsError, decomposition, render, write_case
from foamcases.spec import PLANES_Z_OVER_R, CaseSpec


def test_every_dictionary_parses_and_holds_the_numbers(tmp_path):
    s = CaseSpec(mesh="tiny", model="OEM", np=2, Re=6.5e4)
    case = write_case(s, tmp_path / "c")
    for rel in DICTIONARIES:
        ParsedParameterFile(str(case / rel))  # raises on a syntax error
    tp = ParsedParameterFile(str(case / "constant/transportProperties"))
    assert float(str(tp["nu"]).split()[-1]) == pytest.approx(2 / 6.5e4, rel=1e-9)
    turb = ParsedParameterFile(str(case / "constant/turbulenceProperties"))
    assert turb["LES"]["LESModel"] == "kEqn"
    assert turb["LES"]["kEqnCoeffs"]["Ck"] == pytest.approx(0.094)
    assert turb["LES"]["kEqnCoeffs"]["Ce"] == pytest.approx(0.93)
    cd = ParsedParameterFile(str(case / "system/controlDict"))
    assert cd["endTime"] == pytest.approx(300.0)
    assert cd["functions"]["fieldAverage"]["timeStart"] == pytest.approx(250.0)
    planes = cd["functions"]["planes"]["surfaces"]
    zs = [planes[i + 1]["pointAndNormalDict"]["point"][2] for i in range(0, 14, 2)]
    assert zs == pytest.approx(list(PLANES_Z_OVER_R), abs=1e-5)
    dp = ParsedParameterFile(str(case / "system/decomposeParDict"))
    assert dp["numberOfSubdomains"] == 2 and dp["method"] == "hierarchical"
    u = ParsedParameterFile(str(case / "0/U"))
    inlet = u["boundaryField"]["inlet"]
    assert inlet["type"] == "cylindricalInletVelocity"
    assert list(inlet["radialVelocity"]) == ["constant", -0.23]
    rec = CaseRecord.read(case)
    assert rec.derived.cells == s.cells and rec.spec.Re == 6.5e4
    assert rec.spec == s


def test_ldoem_uses_dynamic_keqn_with_simple_filter(tmp_path):
    case = write_case(CaseSpec(mesh="tiny", model="LDOEM"), tmp_path / "c")
    les = ParsedParameterFile(str(case / "constant/turbulenceProperties"))["LES"]
    assert les["LESModel"] == "dynamicKEqn"
    assert les["dynamicKEqnCoeffs"]["filter"] == "simple"
    cd = ParsedParameterFile(str(case / "system/controlDict"))
    assert not cd["libs"]  # v1912's own model: no extra library


def test_render_refuses_an_unfilled_placeholder():
    assert render("a @{x} b", {"x": 1}) == "a 1 b"
    with pytest.raises(KeyError, match="@{y}"):
        render("a @{x} @{y}", {"x": 1})


def test_new_refuses_an_existing_directory_unless_forced(tmp_path):
    s = CaseSpec(mesh="tiny")
    write_case(s, tmp_path / "c")
    (tmp_path / "c" / "mine.txt").write_text("user data")
    with pytest.raises(CaseExistsError, match="--force"):
        write_case(s, tmp_path / "c")
    assert (tmp_path / "c" / "mine.txt").read_text() == "user data"
    write_case(s, tmp_path / "c", force=True)
    assert not (tmp_path / "c" / "mine.txt").exists()


def test_cli_reports_bad_input_without_a_traceback(tmp_path, capsys):
    assert main(["new", str(tmp_path / "c"), "--opening", "0"]) == 2
    err = capsys.readouterr().err
    assert "opening must be in (0, 1], got 0.0" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()
    assert main(["new", str(tmp_path / "c"), "--set", "L_q=3"]) == 2
    assert "unknown parameter 'L_q'" in capsys.readouterr().err


@pytest.mark.parametrize("n", [1, 2, 3, 4, 8, 16, 32, 64])
def test_decomposition_uses_all_ranks(n):
    nx, ny, nz = decomposition(n)
    assert nx * ny * nz == n

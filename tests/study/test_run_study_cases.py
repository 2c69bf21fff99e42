"""The study driver's case folders, without running OpenFOAM: a run's case may not be a link
to a folder of another name (the analysis would name the results after that folder)."""

from __future__ import annotations

import json

import pytest

from study import run_study


def test_a_case_linked_to_a_folder_of_another_name_is_refused(tmp_path, capsys):
    cases, results = tmp_path / "cases", tmp_path / "runs"
    elsewhere = tmp_path / "dev" / "coarse100"
    elsewhere.mkdir(parents=True)
    (elsewhere / "case.json").write_text(json.dumps({"spec": {}}))
    (cases / "tiny").mkdir(parents=True)
    (cases / "tiny" / "open100_OEM").symlink_to(elsewhere)
    args = ["--mesh", "tiny", "--only", "open100_OEM", "--cases", str(cases), "--results",
            str(results)]
    for extra in ([], ["--reanalyse"], ["--force"]):
        with pytest.raises(SystemExit, match="would be named coarse100, not open100_OEM"):
            run_study.main(args + extra)
    assert not (results / "tiny" / "open100_OEM").exists()
    assert (elsewhere / "case.json").exists() and len(list(elsewhere.iterdir())) == 1
    # a link to a folder of the run's name is its case (here: not finished, so skipped)
    same = tmp_path / "dev" / "open100_OEM"
    same.mkdir()
    (cases / "tiny" / "open100_OEM").unlink()
    (cases / "tiny" / "open100_OEM").symlink_to(same)
    assert run_study.main(args + ["--reanalyse"]) == 0
    assert "no finished case" in capsys.readouterr().out

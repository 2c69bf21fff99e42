"""output.can_resume: which run directories the benchmarks continue instead of starting over."""

import json

import numpy as np

from hrsph_ref import output


def test_can_resume_only_an_unfinished_run_with_the_same_parameters(tmp_path):
    params = {"case": {"n": 16, "re": 100.0}, "solver": {"filter": 1.0}}
    assert not output.can_resume(tmp_path, params)  # nothing there
    output.save_checkpoint(tmp_path / output.CHECKPOINT, {"u": np.zeros(3)},
                           {"t": 0.5, "parameters": params})
    assert output.can_resume(tmp_path, params)
    assert not output.can_resume(tmp_path, {**params, "case": {"n": 32, "re": 100.0}})
    summary = tmp_path / "summary.json"
    summary.write_text(json.dumps({"status": "interrupted"}))
    assert output.can_resume(tmp_path, params)
    summary.write_text(json.dumps({"status": "completed"}))
    assert not output.can_resume(tmp_path, params)

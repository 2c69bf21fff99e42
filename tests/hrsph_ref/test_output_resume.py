"""output.can_resume: which run directories the benchmarks continue instead of starting over."""

import json

import numpy as np
import pytest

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


def test_a_parameter_added_since_matches_only_its_value_of_before(tmp_path):
    """Runs stored before remesh_kernel existed used M'4: they match "m4", not "m6", and a
    parameter nobody stored nor registered never matches."""
    old = {"case": {"n": 16}, "solver": {"filter": 1.0}}
    assert output.same_parameters(old, {"case": {"n": 16},
                                        "solver": {"filter": 1.0, "remesh_kernel": "m4"}})
    assert not output.same_parameters(old, {"case": {"n": 16},
                                            "solver": {"filter": 1.0, "remesh_kernel": "m6"}})
    assert not output.same_parameters(old, {"case": {"n": 16},
                                            "solver": {"filter": 1.0, "new_option": 1}})
    assert not output.same_parameters(old, {"case": {"n": 16}, "solver": {"filter": 0.5,
                                                                          "remesh_kernel": "m4"}})


def test_resume_refuses_another_remesh_kernel_than_the_checkpoints(tmp_path):
    from hrsph_ref import solver
    from hrsph_ref.cases import get_case
    from hrsph_ref.params import SolverParams

    case = get_case("taylor-green-2d")
    cp = case.params(n=16, re=100.0, t_end=0.01)
    solver.run(case, cp, SolverParams(), tmp_path, progress=False)
    cp_more = case.params(n=16, re=100.0, t_end=0.02)
    with pytest.raises(ValueError, match="remesh_kernel = 'm6' differs from the checkpoint's 'm4'"):
        solver.run(case, cp_more, SolverParams(remesh_kernel="m6"), tmp_path, resume=True,
                   progress=False)
    s = solver.run(case, cp_more, SolverParams(), tmp_path, resume=True, progress=False)
    assert s["status"] == "completed" and s["t"] == 0.02

"""The real tiny OpenFOAM runs and their report, made once per session for the end-to-end
tests of the report (test_report_e2e.py) and of the flow-feature measures
(test_features_e2e.py): the same four cases serve both."""

from __future__ import annotations

import json
import shutil

import pytest

from analysis.__main__ import main
from foamcases.dictionaries import write_case
from foamcases.runner import run_case
from foamcases.spec import CaseSpec, Resolution

# the planes z_1 and z_3 every PLANE_SERIES_T from T_1 in a100 (POD, vortex-core motion)
PLANE_SERIES_T = 0.002


@pytest.fixture(scope="session")
def tiny_report(tmp_path_factory):
    """Four OEM cases to T = 0.06, averaged from T = 0.02, fields every 0.03, and one report of
    all four (full-field figures included): (cases, report folder, summary.json).

    a100: open 100 %, tiny mesh, with the extra samples (--wall-stats, --plane-series; function
    objects only, the flow is that of the case without them); a50: open 50 %, without them;
    p100: a100's flow on 2 ranks, left decomposed; s100: a coarser copy of a100."""
    root = tmp_path_factory.mktemp("rep")
    cases = []
    small = Resolution(5, 2, 3, 2, 1, 4, 28, 9)  # a coarser copy of a100
    for name, opening, extra in (("a100", 1.0, {"mesh": "tiny", "wall_stats": True,
                                                "plane_series_T": PLANE_SERIES_T}),
                                 ("a50", 0.5, {"mesh": "tiny"}),
                                 ("p100", 1.0, {"mesh": "tiny", "np": 2}),
                                 ("s100", 1.0, {"resolution": small})):
        spec = CaseSpec(model="OEM", opening=opening, T_1=0.02, T_2=0.06,
                        write_interval_T=0.03, **extra)
        case = write_case(spec, root / name)
        run_case(case, progress=False, log_fn=lambda s: None)
        cases.append(case)
    # p100 as a parallel run left decomposed: drop its reconstructed times.
    for d in (root / "p100").iterdir():
        if d.is_dir() and d.name.replace(".", "").isdigit() and float(d.name) > 0:
            shutil.rmtree(d)
    out = root / "report"
    assert main(["report", *map(str, cases), "--out", str(out)]) == 0
    return cases, out, json.loads((out / "summary.json").read_text())

"""Ck and Ce of the DOEM variants on the test case of tests/foamcases/test_doem.py.

    python benchmarks/doem_coefficients.py

Runs OpenFOAM 1.6's model (dynOneEqEddy), the same with each departure switched on alone
(average volume, MFactor 2, CeFormula dissipation, clipCk on) and the volume-weighted variant
(dynamicGlobalKEqn) for 60 pisoFoam steps on the graded 24 x 12 x 12 box, serial. Records per
variant the logged Ck and Ce of every step (first, last, range, the step where Ck changes
sign), the last step's values recomputed in Python from the written fields (the test's
reference) and their relative difference, and the cost per step (steps 10.. end, from
ExecutionTime). Writes benchmarks/results/doem_coefficients.json, from which
docs/make_results.py builds the table of docs/les-models.md (run here at the end).
"""

from __future__ import annotations

import json
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # for the test module's case writer and reference

from foamcases.build import build_models  # noqa: E402
from tests.foamcases import ofreference as ofr  # noqa: E402
from tests.foamcases import test_doem as td  # noqa: E402
from tests.foamcases.test_lesmodels import write_base_case  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"

RUNS: list[tuple[str, str, str, td.Variant]] = [
    ("DOEM", "dynOneEqEddy", "", td.SOURCE),
    *[(f"DOEM, {c.rstrip(';')}", "dynOneEqEddy", c, v)
      for name, (c, v) in td.SOURCE_RUNS.items() if name != "source"],
    ("DOEMvw", "dynamicGlobalKEqn", "", td.VOLUME_WEIGHTED),
]


def sign_fractions(mesh: ofr.Mesh, U: ofr.Vol, k: ofr.Vol, v: td.Variant) -> tuple[float, float]:
    """Fractions of the cells where m > 0 and where e / ck < 0 (the least-squares ce's terms)."""

    def F(f: ofr.Vol) -> ofr.Vol:
        return ofr.simple_filter(mesh, f)

    delta = ofr.cube_root_vol_delta(mesh)
    D = ofr.apply(ofr.dev, ofr.apply(ofr.symm, ofr.grad(mesh, U))) if v.deviatoric else \
        ofr.apply(ofr.symm, ofr.grad(mesh, U))
    KK, Fk = td._kk(mesh, U), F(k).i
    m = (KK + Fk) ** 1.5 / (2.0 * delta) - F(ofr.apply(lambda x: x**1.5, k)).i / delta
    e_over_ck = 2.0 * delta * (
        F(ofr.apply(lambda kk, d: np.sqrt(kk) * ofr.ddot(d, d), k, D)).i
        - 2.0 * np.sqrt(KK + Fk) * ofr.ddot(F(D).i, F(D).i)
    )
    return float(np.mean(m > 0)), float(np.mean(e_over_ck < 0))


def measure(base: Path, label: str, les_model: str, coeffs: str, v: td.Variant,
            mesh: ofr.Mesh, i: int) -> dict:
    run = td.run_variant(base, f"run{i}", les_model, coeffs)
    lines = td.logged(run, les_model)
    ck = [x[0] for x in lines]
    ce = [x[1] for x in lines]
    last, prev = td.read_fields(run.case, td.LAST, mesh), td.read_fields(run.case, td.PREV, mesh)
    ck_ref = td.ref_ck(mesh, last.U, last.k, v)
    ce_ref = td.ref_ce(mesh, last.U, prev.k, prev.nut, v)
    ck_w = float(ofr.read_vol(run.case, td.LAST, "Ck", mesh).i[0])
    ce_w = float(ofr.read_vol(run.case, td.LAST, "Ce", mesh).i[0])
    exec_times = [float(x) for x in re.findall(r"ExecutionTime = (\S+) s", run.log)]
    fm, fe = sign_fractions(mesh, last.U, prev.k, v)
    # the first step with Ck > 0 after one with Ck <= 0 (the start-up's backscatter ends)
    sign = next((n + 1 for n in range(1, len(ck)) if ck[n] > 0 >= ck[n - 1]), None)
    return {
        "run": label, "les_model": les_model, "coeffs": coeffs,
        "steps": len(lines),
        "Ck_first": ck[0], "Ck_last": ck[-1], "Ck_min": min(ck), "Ck_max": max(ck),
        "Ce_first": ce[0], "Ce_last": ce[-1], "Ce_min": min(ce), "Ce_max": max(ce),
        "Ck_turns_positive_at_step": sign,
        "Ck_written": ck_w, "Ck_python": ck_ref, "Ck_rel_diff": abs(ck_w / ck_ref - 1.0),
        "Ce_written": ce_w, "Ce_python": ce_ref, "Ce_rel_diff": abs(ce_w / ce_ref - 1.0),
        "cells_m_positive": fm, "cells_e_opposite_to_ck": fe,
        "s_per_step": (exec_times[-1] - exec_times[9]) / (len(exec_times) - 10),
    }


def main() -> int:
    library = build_models(log=lambda _m: None)
    with tempfile.TemporaryDirectory(prefix="doem_coeffs") as tmp:
        base = Path(tmp) / "base"
        write_base_case(base, library)
        mesh = ofr.read_mesh(base)
        rows = [measure(base, *r, mesh, i) for i, r in enumerate(RUNS)]
    load = os.getloadavg()[0]
    (RESULTS / "doem_coefficients.json").write_text(
        json.dumps({"load_average_1min": load, "runs": rows}, indent=1) + "\n")
    import runpy

    runpy.run_path(str(ROOT / "docs" / "make_results.py"), run_name="make_results")["main"]([])
    return 0


if __name__ == "__main__":
    sys.exit(main())

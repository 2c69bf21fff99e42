"""End to end on a real tiny OpenFOAM run: `python -m analysis report` writes every file."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from analysis.readers import read_plane
from foamcases.caserecord import CaseRecord

pytestmark = pytest.mark.openfoam

KEYS = ("opening", "model", "cells", "Re", "S_d", "planes_z_over_R", "swirl_number", "F_zz_norm",
        "F_theta_z_norm", "lamb_oseen", "solid_body", "centre_slope",
        "separation_length_over_R", "stat_error", "boundary_layer_delta_over_R",
        "averaging_window", "cost")


@pytest.fixture(scope="module")
def report(tiny_report):
    """The session's four tiny cases and their report (tests/analysis/conftest.py)."""
    return tiny_report


def _walk(obj, path=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _walk(v, f"{path}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _walk(v, f"{path}[{i}]")
    else:
        yield path, obj


def test_every_file_is_written(report):
    _, out, summary = report
    assert set(summary) == {"a100", "a50", "p100", "s100"}
    for name in summary:
        for f in (f"{name}_swirl.csv", f"{name}_profile_z1.csv", f"{name}_profile_z3.csv",
                  f"{name}_profile_z5.csv", f"{name}_monitor_U.csv"):
            assert (out / f).stat().st_size > 100, f
    pngs = sorted(out.glob("*.png"))
    assert {"profiles.png", "swirl.png"} <= {p.name for p in pngs}
    assert len(pngs) >= 2 + 4 * 5  # + per case: monitor, 2 maps, streamlines, vorticity
    # The decomposed case's full field was read from processor*/ for its vorticity map.
    assert (out / "p100_meridional_vorticity.png").exists()
    for p in pngs:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, p.name
    md = (out / "report.md").read_text()
    assert "## Swirl number and fluxes" in md and "profiles.png" in md


def test_summary_numbers_are_finite_or_null_with_a_reason(report):
    _, _, summary = report
    for name, s in summary.items():
        assert set(KEYS) <= set(s), name
        for path, v in _walk({k: s[k] for k in KEYS}):
            if v is None:
                top = path.split(".")[1].split("[")[0]
                assert any(top in k or k in path for k in s["notes"]), (name, path)
            elif isinstance(v, float):
                assert math.isfinite(v), (name, path)
        assert s["cost"]["steps"] >= 50 and s["cost"]["ranks"] == (2 if name == "p100" else 1)
        assert s["S_d"] == pytest.approx(0.22)
        assert s["averaging_window"]["T_1"] == pytest.approx(0.02)


def test_fluxes_obey_continuity_and_cauchy_schwarz(report):
    # Independent of the measures' code: F_zz >= Q^2 / A on every plane (equality for plug
    # flow), with Q the volume flux of the mean field through the plane, which is pi R^2 V_b.
    cases, _, summary = report
    for case in cases:
        # the cuts' numbers, kept under "cut" where the face layers gave the fluxes
        s = {**summary[case.name], **summary[case.name].get("cut", {})}
        t = next(p.name for p in (case / "postProcessing/planes").iterdir()
                 if float(p.name) == s["sample_time"])
        for k in range(1, 7):
            p = read_plane(case, f"z{k}", t)
            uz = p.fields["UMean"][:, 2]
            q = float(np.sum(uz * p.area))
            a = float(np.sum(p.area))
            assert q == pytest.approx(math.pi, rel=0.01)
            fzz = s["F_zz_norm"][k] * math.pi  # back to rho V_b^2 units
            assert fzz >= q**2 / a * (1 - 1e-9)
            assert fzz == pytest.approx(float(np.sum(uz**2 * p.area)), rel=1e-6)
            assert s["volume_flux_norm"][k] == pytest.approx(q / math.pi, rel=1e-9)
            assert s["plane_area_norm"][k] == pytest.approx(a / math.pi, rel=1e-9)


def test_face_layer_fluxes_keep_continuity(report):
    # The layers' volume flux is the inflow, pi R^2 V_b, to the interpolation's error; the
    # decomposed-only case has no reconstructed fields and falls back to the cuts.
    cases, _, summary = report
    src = {c.name: summary[c.name]["flux_source"] for c in cases}
    assert src == {"a100": "face layers", "a50": "face layers", "p100": "cuts",
                   "s100": "face layers"}
    for name, how in src.items():
        s = summary[name]
        if how == "cuts":
            assert "cut" not in s and "face_layers" in s["notes"]
            continue
        assert s["face_layer_z_over_R"][1:] == pytest.approx(s["planes_z_over_R"][1:],
                                                             abs=0.25)
        for k in range(1, 7):
            assert s["volume_flux_norm"][k] == pytest.approx(1.0, abs=0.005)
            # the same polygon section as the cut's (the O-grid inscribes the circle)
            assert s["plane_area_norm"][k] == pytest.approx(s["cut"]["plane_area_norm"][k],
                                                            rel=1e-6)
            assert s["plane_area_norm"][k] < 1.0
            # different numbers from the cut's: the layers are not a copy of the cuts
            assert s["volume_flux_norm"][k] != s["cut"]["volume_flux_norm"][k]


def test_coarser_copy_is_compared_with_the_finer_case(report):
    _, out, summary = report
    comp = {d["case"]: d for d in json.loads((out / "comparison.json").read_text())}
    assert set(comp) == {"s100"} and comp["s100"]["against"] in ("a100", "p100")
    fine = summary[comp["s100"]["against"]]["swirl_number"]
    coarse = summary["s100"]["swirl_number"]
    expect = max(abs(a - b) for a, b in zip(coarse, fine, strict=True))
    assert comp["s100"]["S_max_abs_diff"] == pytest.approx(expect, rel=1e-12)
    for key in ("z1", "z3", "z5"):
        assert math.isfinite(comp["s100"][f"{key}_Vz_rms_diff"])


def test_swirl_sampling_error_needs_three_plane_samples_in_the_window(report):
    # Window T = 0.02..0.06 with planes written every 0.03: samples at 0.03 and 0.06 only.
    _, _, summary = report
    s = summary["a100"]
    assert s["swirl_number_sem"] is None and s["cut"]["swirl_number_sem"] is None
    # the face layers' samples are the time folders, written at the planes' times
    assert s["notes"]["swirl_number_sem"] == "only 2 time folders with U in the window (need 3)"
    p = summary["p100"]  # decomposed only: the cuts' samples
    assert p["notes"]["swirl_number_sem"] == "only 2 plane samples in the window (need 3)"


def test_subgrid_viscosity_plane_means_agree_with_vtk_integration(report):
    # The plane mean of nutMean / nu against VTK's own surface integral of the raw sample
    # (pyvista integrate_data, not the readers' face areas), and the OEM model's nu_t >= 0.
    import pyvista as pv

    cases, _, summary = report
    case = cases[0]
    s = summary[case.name]
    rec = CaseRecord.read(case)
    nu = rec.derived.nu
    t = next(p for p in (case / "postProcessing/planes").iterdir()
             if float(p.name) == s["sample_time"])
    for k, got in enumerate(s["nut_over_nu"]):
        integ = pv.read(t / f"z{k}.vtp").integrate_data()
        want = float(integ.cell_data["nutMean"][0]) / float(integ.cell_data["Area"][0]) / nu
        assert got == pytest.approx(want, rel=1e-6)
        assert got > 0.0
    # On the meridional plane, by region: the inlet region's mean recomputed from the raw
    # sample with VTK's own cell centres and sizes (not the readers').
    from analysis.casemeasures import NUT_REGIONS

    reg = s["nut_over_nu_regions"]
    assert set(reg) == set(NUT_REGIONS) and all(v is None or v > 0.0 for v in reg.values())
    mp = pv.read(t / "meridional.vtp").compute_cell_sizes()
    c = mp.cell_centers().points / rec.spec.R
    r, z = np.abs(c[:, 0]), c[:, 2]
    area, nut = mp.cell_data["Area"], mp.cell_data["nutMean"] / nu
    for key, sel in (("inlet_r_gt_R", r > 1.0), ("cylinder_z_gt_2", (r <= 1.0) & (z >= 2.0))):
        assert reg[key] == pytest.approx(
            float(np.sum(nut[sel] * area[sel]) / np.sum(area[sel])), rel=1e-6)

"""The flow-feature measures on real tiny OpenFOAM runs: one case written with the extra
samples (--wall-stats, --plane-series), one at 50 % open without them."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from analysis.walls import read_wall_stats
from foamcases.caserecord import CaseRecord
from tests.analysis.conftest import PLANE_SERIES_T

pytestmark = pytest.mark.openfoam
# the session's tiny cases (tests/analysis/conftest.py) these tests measure: the one with the
# extra samples, and the one at 50 % open without them
CASES = ("a100", "a50")


@pytest.fixture(scope="module")
def report(tiny_report):
    cases, out, summary = tiny_report
    return ([c for c in cases if c.name in CASES], out, {k: summary[k] for k in CASES})


def test_recirculation_total_is_openfoams_volume_of_reversed_cells(report):
    """Independent of VTK: OpenFOAM's own cell volumes (postProcess writeCellVolumes) summed
    over the cells whose mean V_z < 0, read with the ascii field reader."""
    import subprocess

    from analysis.facelayers import read_internal_field, read_polymesh

    cases, _, summary = report
    for case in cases:
        s = summary[case.name]
        t = max((d for d in case.iterdir() if d.name.replace(".", "").isdigit()),
                key=lambda d: float(d.name))
        subprocess.run(["postProcess", "-func", "writeCellVolumes", "-time", t.name],
                       cwd=case, check=True, capture_output=True)
        n = read_polymesh(case).cell_centres.shape[0]
        vol = read_internal_field(t / "V", n)
        uz = read_internal_field(t / "UMean", n)[:, 2]
        rc = s["recirculation"]
        assert rc["total_volume"] == pytest.approx(float(np.sum(vol[uz < 0])), rel=1e-5)
        listed = sum(z["volume"] for z in rc["zones"]) + rc["small_volume"]
        assert listed == pytest.approx(rc["total_volume"], rel=1e-9)
        for z in rc["zones"]:
            assert z["z_min"] <= z["z_centroid"] <= z["z_max"] and z["volume"] > 0
    kinds = {z["kind"] for z in summary["a50"]["recirculation"]["zones"]}
    assert kinds <= {"toroidal", "liner", "central", "piston_step", "piston_top", "port",
                     "head", "exhaust", "cylinder"}


def test_streamline_rotation_runs_on_the_mean_field(report):
    _, out, summary = report
    for s in summary.values():
        sr = s["streamline_rotation"]
        assert [ln["r_seed"] for ln in sr["lines"]] == [0.2, 0.4, 0.6, 0.8]
        for ln in sr["lines"]:
            # a count, or no count and the reason; never both
            assert (ln["revolutions"] is None) == (ln["reason"] is not None)
            if ln["revolutions"] is not None:
                assert math.isfinite(ln["revolutions"]) and ln["z_reached"] >= sr["z_end"]
    assert (out / "streamline_rotation.png").stat().st_size > 10_000


def test_wall_stats_agree_with_the_yplus_function_objects_own_log(report):
    cases, _, summary = report
    case = cases[0]
    ws = read_wall_stats(case, prefer_mean=False)
    rows = [ln.split() for ln in (case / "postProcessing/yPlus/0/yPlus.dat").read_text()
            .splitlines() if ln.strip() and not ln.startswith("#")]
    last = {r[1]: [float(x) for x in r[2:5]] for r in rows if float(r[0]) == pytest.approx(
        ws.time, abs=1e-6)}
    assert set(last) == {p.patch for p in ws.patches}
    for p in ws.patches:
        a, y = ws.faces[p.patch]
        y_min, y_max, y_avg = last[p.patch]
        assert float(y.min()) == pytest.approx(y_min, rel=1e-6)
        assert p.yplus_max == pytest.approx(y_max, rel=1e-6)
        assert float(y.mean()) == pytest.approx(y_avg, rel=1e-5)  # the log's mean: by face
    s = summary["a100"]["wall_stats"]
    assert s["source"] == "time means from T_1"
    assert s["all_walls"]["faces"] == sum(p["faces"] for p in s["patches"].values())
    b = summary["a50"]
    assert b["wall_stats"] is None and "wall-stats" in b["notes"]["wall_stats"]


def test_boundary_layer_rows_are_numbers_or_reasons(report):
    _, out, summary = report
    for s in summary.values():
        bl = s["liner_boundary_layer"]
        assert [p["z"] for p in bl["planes"]] == s["planes_z_over_R"][1:]
        for p in bl["planes"]:
            assert (p["delta_99"] is None) == (p["reason"] is not None)
            assert 0 < p["y_first"] < 0.1
    md = (out / "report.md").read_text()
    for head in ("## Recirculation zones", "## Streamline rotation", "## Liner boundary layer",
                 "## Wall shear stress and y+"):
        assert head in md
    assert "null (not written)" in md  # a50's wall statistics
    assert (out / "wall_layer.png").stat().st_size > 10_000


def test_plane_series_pod_and_core_motion(report):
    """POD's first energy share against the largest eigenvalue of the snapshots' temporal
    correlation matrix (Sirovich's method, computed here directly), the samples against
    the folders written every PLANE_SERIES_T, and the wander against the centres' CSV."""
    from analysis.planeseries import read_plane_series

    cases, out, summary = report
    case = cases[0]
    s = summary["a100"]
    folders = sorted((case / "postProcessing/planeSeries").iterdir(), key=lambda d: float(d.name))
    spec = CaseRecord.read(case).spec
    # written from T_1 to T_2 every PLANE_SERIES_T (at the first step past each multiple)
    assert len(folders) == pytest.approx((spec.T_2 - spec.T_1) / PLANE_SERIES_T + 1, abs=1)
    for name in ("z1", "z3"):
        ps = read_plane_series(case, name)
        fl = ps.U - ps.U.mean(axis=0)
        c = np.einsum("ifk,jfk,f->ij", fl, fl, ps.area) / fl.shape[0]
        lam = np.linalg.eigvalsh(c)[::-1]
        assert s["pod"][name]["energy_fraction"][0] == pytest.approx(lam[0] / lam.sum(),
                                                                      rel=1e-6)
        assert s["pod"][name]["samples"] == len(folders)
        w = s["vortex_core_motion"][name]
        xy = np.loadtxt(out / f"a100_vortex_centre_{name}.csv", delimiter=",", skiprows=1)
        assert w["samples"] == xy.shape[0] == len(folders)
        d = np.hypot(xy[:, 1] - xy[:, 1].mean(), xy[:, 2] - xy[:, 2].mean())
        assert w["rms_radius"] == pytest.approx(np.sqrt(np.mean(d**2)), rel=1e-5)
        # one bin of Welch segments of half the record, resampled onto its median step
        dt = float(np.median(np.diff(xy[:, 0])))
        n_grid = round((xy[-1, 0] - xy[0, 0]) / dt) + 1
        assert w["St_resolution"] == pytest.approx(2.0 / (max(n_grid // 2, 8) * dt), rel=1e-3)
    assert summary["a50"]["pod"] is None and "plane-series" in summary["a50"]["notes"]["pod"]


def test_resolution_against_openfoams_own_fields(report):
    """k_res from UPrime2Mean and k_sgs = kMean read with the ascii reader (OpenFOAM's order
    xx xy xz yy yz zz), weighted by writeCellVolumes' V; the monitor's intensity from its
    series' variances."""
    import subprocess

    from analysis.facelayers import read_internal_field, read_polymesh
    from analysis.readers import read_probe

    cases, _, summary = report
    for case in cases:
        s = summary[case.name]
        t = max((d for d in case.iterdir() if d.name.replace(".", "").isdigit()),
                key=lambda d: float(d.name))
        if not (t / "V").exists():
            subprocess.run(["postProcess", "-func", "writeCellVolumes", "-time", t.name],
                           cwd=case, check=True, capture_output=True)
        n = read_polymesh(case).cell_centres.shape[0]
        vol = read_internal_field(t / "V", n)
        r2 = read_internal_field(t / "UPrime2Mean", n)
        k_res = 0.5 * (r2[:, 0] + r2[:, 3] + r2[:, 5])
        k_sgs = read_internal_field(t / "kMean", n)
        m = k_sgs / (k_res + k_sgs)
        d = s["resolution"]["domain"]
        assert d["k_res_volume_mean"] == pytest.approx(np.sum(k_res * vol) / vol.sum(), rel=1e-4)
        assert d["k_sgs_volume_mean"] == pytest.approx(np.sum(k_sgs * vol) / vol.sum(), rel=1e-4)
        assert d["volume_fraction_M_above"] == pytest.approx(
            np.sum(vol[m > 0.2]) / vol.sum(), abs=1e-3)
        tp, u = read_probe(case, "U")
        T = tp / 10.0
        win = (T >= 0.02) & (T <= 0.06 + 1e-9)
        k = 0.5 * np.sum(u[win].var(axis=0))
        mt = s["monitor_turbulence"]
        assert mt["k"] == pytest.approx(k, rel=1e-9)
        assert mt["intensity"] == pytest.approx(np.sqrt(2 * k / 3) / np.linalg.norm(
            u[win].mean(axis=0)), rel=1e-9)


def test_every_feature_is_a_record_or_null_with_its_reason(tiny_report):
    from analysis.features import KEYS, PLANE_KEYS

    _, _, summary = tiny_report  # every case of the report, the decomposed one included
    for name, s in summary.items():
        for key in KEYS + PLANE_KEYS:
            assert s[key] is not None or s["notes"].get(key), (name, key)
        json.dumps(s, allow_nan=False)  # finite numbers only

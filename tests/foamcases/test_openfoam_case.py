"""The generated cases, meshed and run by the real OpenFOAM v1912 on the tiny preset."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import pyvista as pv

from foamcases.build import build_models
from foamcases.dictionaries import write_case
from foamcases.runner import RunError, foam_env, run_case
from foamcases.spec import PLANES_Z_OVER_R, CaseSpec

pytestmark = pytest.mark.openfoam

# Short runs: 82 steps at the start time step, fields written at t = 0.3 and 0.6,
# averaging from t = 0.2 so the mean fields exist at both writes.
SHORT = {"mesh": "tiny", "T_1": 0.02, "T_2": 0.06, "write_interval_T": 0.03}
CASES = {
    "open100_OEM": {"opening": 1.0, "model": "OEM"},
    "open100_LDOEM_np2": {"opening": 1.0, "model": "LDOEM", "np": 2},
    "open50_OEM": {"opening": 0.5, "model": "OEM"},
    "open50_LDOEM": {"opening": 0.5, "model": "LDOEM"},
    "open100_DOEMvw": {"opening": 1.0, "model": "DOEMvw"},
    "open50_MSM": {"opening": 0.5, "model": "MSM"},
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, tuple[CaseSpec, Path, dict]]:
    build_models(log=lambda s: None)  # DOEM and MSM are the project's own library
    root = tmp_path_factory.mktemp("cases")
    out = {}
    for name, kw in CASES.items():
        spec = CaseSpec(**SHORT, **kw)
        case = write_case(spec, root / name)
        info = run_case(case, progress=False, log_fn=lambda s: None)
        out[name] = (spec, case, info)
    return out


def _flux(case: Path, patch: str) -> np.ndarray:
    data = np.loadtxt(case / f"postProcessing/{patch}Flux/0/surfaceFieldValue.dat")
    return data[:, 1]


def _reader(case: Path) -> pv.POpenFOAMReader:
    return pv.POpenFOAMReader(str(case / "case.foam"))


@pytest.mark.parametrize("name", CASES)
def test_mesh_ok_and_cell_count_as_stated(runs, name):
    spec, case, info = runs[name]
    log = (case / "log.checkMesh").read_text()
    assert "Mesh OK." in log
    cells = int(re.search(r"cells:\s+(\d+)", log).group(1))
    assert cells == spec.cells
    assert _reader(case).read()["internalMesh"].n_cells == spec.cells


@pytest.mark.parametrize("name", CASES)
def test_inlet_flux_is_pi_R2_Vb_and_equals_outlet_flux(runs, name):
    spec, case, _ = runs[name]
    q_in, q_out = -_flux(case, "inlet"), _flux(case, "outlet")
    target = math.pi * spec.R**2 * spec.V_b
    # The faceted inlet circle loses a little area; 0.5 % is the bound.
    assert abs(q_in[-1] - target) / target < 0.005
    assert abs(q_out[-1] - q_in[-1]) / q_in[-1] < 0.005


@pytest.mark.parametrize("name", CASES)
def test_piston_step_only_when_ports_half_open(runs, name):
    spec, case, _ = runs[name]
    pts = _reader(case).read()["internalMesh"].points
    r = np.hypot(pts[:, 0], pts[:, 1])
    z_low_inside = pts[r < spec.R * (1 - 1e-6), 2].min()
    h = spec.port_height
    assert z_low_inside == pytest.approx(-h * spec.opening, abs=1e-9)
    assert pts[:, 2].min() == pytest.approx(-h, abs=1e-9)  # the inlet annulus is unchanged
    if spec.opening < 1:
        assert z_low_inside > pts[:, 2].min() + 0.4 * h


@pytest.mark.parametrize("name", CASES)
def test_at_least_50_steps_and_every_field_finite(runs, name):
    spec, case, info = runs[name]
    steps = len(re.findall(r"^Time = ", (case / "log.pisoFoam").read_text(), re.M))
    assert steps >= 50 and info["steps"] == steps
    assert info["status"] == "finished"
    reader = _reader(case)
    assert reader.time_values[-1] == pytest.approx(spec.end_time, rel=1e-5)
    reader.set_active_time_value(reader.time_values[-1])
    mesh = reader.read()["internalMesh"]
    for fname in ("U", "p", "k", "nut", "UMean"):
        arr = np.asarray(mesh.cell_data[fname])
        assert np.isfinite(arr).all(), fname
    umag = np.linalg.norm(mesh.cell_data["U"], axis=1)
    assert 0.3 < umag.mean() < 5.0  # the flow is established, not still at rest


@pytest.mark.parametrize("name", CASES)
def test_planes_lines_and_probe_written(runs, name):
    spec, case, _ = runs[name]
    last = sorted((case / "postProcessing/planes").iterdir(), key=lambda p: float(p.name))[-1]
    for k, zr in enumerate(PLANES_Z_OVER_R):
        plane = pv.read(last / f"z{k}.vtp").compute_cell_sizes()
        area = plane.cell_data["Area"]
        assert plane.bounds[4] == pytest.approx(zr * spec.R, abs=1e-4)
        # The cross-section of the (faceted) cylinder: pi R^2 to 1.5 %.
        assert abs(area.sum() - math.pi * spec.R**2) / math.pi < 0.015
        # Continuity: the axial volume flux through each plane is the inlet flux. z_0 lies
        # on the port edge, where the cut's cell values are those of the turning jet, not the
        # face fluxes, so it is left out.
        if k > 0:
            q = float(np.sum(plane.cell_data["U"][:, 2] * area))
            assert q == pytest.approx(-_flux(case, "inlet")[-1], rel=0.005), (k, q)
    assert (last / "meridional.vtp").exists()
    for k in (1, 3, 5):
        data = np.loadtxt(case / f"postProcessing/lines/{last.name}/z{k}_U_UMean.xy")
        assert data.shape[0] >= 190 and data.shape[1] == 7
        assert data[:, 0].min() < -0.95 * spec.R and data[:, 0].max() > 0.95 * spec.R
    probe = np.loadtxt(case / "postProcessing/probes/0/U",
                       converters={i: lambda s: float(s.strip("()")) for i in (1, 2, 3)})
    assert probe.shape[0] >= 50 and np.isfinite(probe).all()


def test_parallel_run_reconstructs_its_times(runs):
    spec, case, info = runs["open100_LDOEM_np2"]
    assert info["ranks"] == 2 and (case / "processor1").is_dir()
    assert (case / "log.reconstructPar").exists()
    written = sorted(float(p.name) for p in case.iterdir() if re.fullmatch(r"[0-9.e-]+", p.name))
    assert written[-1] == pytest.approx(spec.end_time, rel=1e-5)


def _short_case_ending_early(tmp_path: Path) -> tuple[Path, Path, str]:
    """A SHORT case whose controlDict ends at t = 0.3 (half way); returns the full dict too."""
    case = write_case(CaseSpec(**SHORT, opening=1.0, model="OEM"), tmp_path / "c")
    cd = case / "system/controlDict"
    full = cd.read_text()
    cd.write_text(re.sub(r"^endTime\s+\S+;", "endTime 0.3;", full, flags=re.M))
    return case, cd, full


def test_rerun_refused_then_resume_continues_from_latest_time(tmp_path):
    # Stop the first run half way (as an interrupted run would), then resume to the end.
    case, cd, full = _short_case_ending_early(tmp_path)
    first = run_case(case, progress=False, log_fn=lambda s: None)
    assert first["status"] == "stopped" and first["end_time"] == pytest.approx(0.3, rel=1e-5)
    cd.write_text(full)
    with pytest.raises(RunError, match="--resume"):
        run_case(case, progress=False, log_fn=lambda s: None)
    second = run_case(case, resume=True, progress=False, log_fn=lambda s: None)
    assert second["status"] == "finished"
    first_time = float(re.search(r"^Time = (\S+)", (case / "log.pisoFoam").read_text(),
                                 re.M).group(1))
    assert 0.3 < first_time < 0.32  # continued, not restarted
    assert (case / "log.pisoFoam.1").exists()  # the first run's log is kept


def test_resume_after_a_killed_run_counts_its_steps(tmp_path):
    # A runner killed part-way writes no run.json: pisoFoam run bare to t = 0.3 leaves the
    # same state. Its steps and clock time must enter run.json's history on resume.
    import subprocess

    case, cd, full = _short_case_ending_early(tmp_path)
    for tool in ("blockMesh", "pisoFoam"):
        with (case / f"log.{tool}").open("w") as fh:
            assert subprocess.call([tool], cwd=case, stdout=fh, stderr=subprocess.STDOUT,
                                   env=foam_env()) == 0
    killed = (case / "log.pisoFoam").read_text()
    killed_steps = len(re.findall(r"^Time = ", killed, re.M))
    clock = float(re.findall(r"ClockTime = (\S+) s", killed)[-1])
    cd.write_text(full)
    info = run_case(case, resume=True, progress=False, log_fn=lambda s: None)
    rec = json.loads((case / "run.json").read_text())
    lost, done = rec["history"]
    assert lost["status"] == "interrupted" and lost["log"] == "log.pisoFoam.1"
    assert lost["steps"] == killed_steps > 10 and lost["wall_s"] == pytest.approx(clock)
    assert lost["end_time"] == pytest.approx(0.3, rel=1e-5)
    assert done["steps"] == info["steps"] == len(
        re.findall(r"^Time = ", (case / "log.pisoFoam").read_text(), re.M))
    assert rec["total"]["steps"] == killed_steps + info["steps"]
    # A second resume of the finished case adds no phantom entry.
    again = run_case(case, resume=True, progress=False, log_fn=lambda s: None)
    rec2 = json.loads((case / "run.json").read_text())
    assert len(rec2["history"]) == 3 and rec2["history"][-1]["steps"] == again["steps"]


def test_runaway_courant_number_stops_with_reason_and_log(tmp_path):
    # A fixed step 30x the stable one: the run must stop with the reason, keeping its log.
    spec = CaseSpec(mesh="tiny", model="OEM", T_1=0.0, T_2=0.5, dt=0.25,
                    write_interval_T=0.05)
    case = write_case(spec, tmp_path / "c")
    with pytest.raises(RunError) as err:
        run_case(case, progress=False, log_fn=lambda s: None)
    msg = str(err.value)
    assert re.search(r"Courant number ran away|NaN|pisoFoam (stopped|exited)", msg)
    assert "log.pisoFoam" in msg and (case / "log.pisoFoam").exists()
    assert (case / "constant/polyMesh/faces").exists()  # nothing written is removed


def test_inlet_turbulence_intensity_is_white_noise_about_the_mean(tmp_path):
    # Intensity I: each component fluctuates with rms I |U_i| about the inlet
    # velocity; the volume flux keeps its mean.
    intensity = 0.1
    spec = CaseSpec(**SHORT, opening=1.0, model="OEM", inlet_intensity=intensity)
    case = write_case(spec, tmp_path / "c")
    run_case(case, progress=False, log_fn=lambda s: None)
    reader = _reader(case)
    reader.set_active_time_value(reader.time_values[-1])
    inlet = reader.read()["boundary"]["inlet"]
    u = np.asarray(inlet.cell_data["U"])
    c = np.asarray(inlet.cell_centers().points)
    phi = np.arctan2(c[:, 1], c[:, 0])
    mean = np.column_stack([-spec.V_r_i * np.cos(phi) - spec.V_theta_i * np.sin(phi),
                            -spec.V_r_i * np.sin(phi) + spec.V_theta_i * np.cos(phi),
                            np.zeros_like(phi)])
    rms = (u - mean).std(axis=0)
    target = intensity * math.hypot(spec.V_r_i, spec.V_theta_i)
    assert rms == pytest.approx([target] * 3, rel=0.25)
    q = -_flux(case, "inlet")
    assert q.std() > 1e-4  # it does fluctuate
    assert q.mean() == pytest.approx(math.pi, rel=0.01)


def test_doem_coefficient_is_one_value_and_ldoem_varies(runs):
    # DOEMvw averages over the whole domain: one Ck per step, the same in every cell;
    # v1912's dynamicKEqn (LDOEM) is local. nut = Ck sqrt(k) Delta for both. (DOEM, the
    # unclipped OpenFOAM 1.6 model, is tested in test_doem.py.)
    for name, uniform in (("open100_DOEMvw", True), ("open50_LDOEM", False)):
        spec, case, _ = runs[name]
        reader = _reader(case)
        reader.set_active_time_value(reader.time_values[-1])
        mesh = reader.read()["internalMesh"]
        k = np.asarray(mesh.cell_data["k"])
        nut = np.asarray(mesh.cell_data["nut"])
        delta = np.cbrt(np.asarray(mesh.compute_cell_sizes().cell_data["Volume"]))
        live = k > 1e-8
        ck = nut[live] / (np.sqrt(k[live]) * delta[live])
        if uniform:
            # This early in the run the flow has not developed and DOEMvw's least-squares Ck is
            # clipped at 0 (on a developed field it is about 0.003-0.006 here); the value
            # against an independent recomputation is tested in test_lesmodels.py.
            written = np.asarray(mesh.cell_data["Ck"])
            assert 0 <= written.mean() < 0.5
            assert np.ptp(written) <= 1e-12 * max(written.mean(), 1e-300)
            # Delta from pyvista's cell volumes, which differ from OpenFOAM's by round-off
            # and face-warp terms on this mesh.
            assert np.allclose(ck, written.mean(), rtol=1e-3, atol=1e-12)
        else:
            assert ck.std() / ck.mean() > 0.05


def _internal_vectors(path: Path) -> np.ndarray:
    text = path.read_text()
    body = text[text.index("internalField"):text.index("boundaryField")]
    n = int(re.search(r"\n(\d+)\n\(", body).group(1))
    vals = re.findall(r"\(([-0-9.e+]+) ([-0-9.e+]+) ([-0-9.e+]+)\)", body)
    assert len(vals) == n
    return np.array(vals, dtype=float)


def test_map_from_continues_the_source_with_its_fields(runs, tmp_path):
    from foamcases.initial import InitError, check_source

    _, src, _ = runs["open100_OEM"]
    # Another model on the same mesh: the mapped U is the source's, the run continues from it.
    spec = CaseSpec(**{**SHORT, "T_1": 0.06, "T_2": 0.09}, opening=1.0, model="LDOEM")
    init = check_source(spec, src)
    t_src = float(init.time)
    assert t_src == pytest.approx(0.6, rel=1e-5) and init.T == pytest.approx(0.06, rel=1e-5)
    case = write_case(spec, tmp_path / "m", init_from=init)
    info = run_case(case, progress=False, log_fn=lambda s: None)
    mapped = _internal_vectors(case / init.time / "U")
    assert np.max(np.abs(mapped - _internal_vectors(src / init.time / "U"))) < 1e-9
    assert not list((case / init.time).glob("*Mean"))  # the source's averages are dropped
    first = float(re.search(r"^Time = (\S+)", (case / "log.pisoFoam").read_text(), re.M)[1])
    assert t_src < first < t_src + 2 * spec.dt_initial
    assert info["status"] == "finished" and info["steps"] == round(0.3 / spec.dt_initial)
    # A different geometry, or a source already past T_2, is refused by name.
    with pytest.raises(InitError, match="opening 1.0 vs 0.5"):
        check_source(CaseSpec(**SHORT, opening=0.5), src)
    with pytest.raises(InitError, match="T_2"):
        check_source(CaseSpec(**SHORT, opening=1.0), src)

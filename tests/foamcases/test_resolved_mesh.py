"""The resolved mesh family (res1..res3): meshed by the real OpenFOAM, refined where stated,
continuity on every sampled plane; the finest level by its cell count."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import pyvista as pv

from analysis.facelayers import face_layer, read_internal_field, read_polymesh
from foamcases.dictionaries import write_case
from foamcases.geometry import base_cell_count
from foamcases.resolved import LEVELS, ZONES, selection
from foamcases.runner import run_case
from foamcases.spec import PLANES_Z_OVER_R, RESOLVED_PRESETS, CaseSpec

pytestmark = pytest.mark.openfoam

# 19 steps of res1 at its start time step, fields written at t = 0.1: what is checked is the
# mesh and continuity, which every step of the incompressible solver keeps (the plane fluxes
# equal the inflow to 1e-6 here, as after 111 steps).
SHORT = {"mesh": "res1", "model": "LDOEM", "T_1": 0.0, "T_2": 0.01, "write_interval_T": 0.01}
CASES = {"open100": {"opening": 1.0}, "open50_np2": {"opening": 0.5, "np": 2}}


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, tuple[CaseSpec, Path, dict]]:
    root = tmp_path_factory.mktemp("resolved")
    out = {}
    for name, kw in CASES.items():
        spec = CaseSpec(**SHORT, **kw)
        case = write_case(spec, root / name)
        out[name] = (spec, case, run_case(case, progress=False, log_fn=lambda s: None))
    return out


def _check_mesh(case: Path) -> tuple[int, float]:
    log = (case / "log.checkMesh").read_text()
    assert "Mesh OK." in log
    cells = int(re.search(r"cells:\s+(\d+)", log).group(1))
    nonorth = float(re.search(r"non-orthogonality Max: (\S+)", log).group(1))
    return cells, nonorth


@pytest.mark.parametrize("name", CASES)
def test_mesh_ok_with_the_stated_cells_and_no_severe_non_orthogonality(runs, name):
    spec, case, info = runs[name]
    cells, nonorth = _check_mesh(case)
    assert cells == spec.cells == info["cells"]
    # The base O-grid has 17 degrees at most; the core's split across the axis only keeps
    # the hanging faces near it (a 2 x 2 x 2 split there gave 72 degrees).
    assert nonorth < 60.0


def _cells(case: Path) -> tuple[np.ndarray, np.ndarray]:
    mesh = pv.POpenFOAMReader(str(case / "case.foam")).read()["internalMesh"]
    sized = mesh.compute_cell_sizes()
    return np.asarray(mesh.cell_centers().points), np.abs(np.asarray(sized.cell_data["Volume"]))


def test_cells_are_split_where_the_zones_are_and_nowhere_else(runs, tmp_path):
    from foamcases.runner import _run_simple

    spec, case, _ = runs["open100"]
    base = write_case(spec, tmp_path / "base")
    _run_simple(base, "blockMesh", ["blockMesh"], lambda s: None)
    sel = selection(spec)
    fine, coarse = _cells(case), _cells(base)

    def region(cells, r0: float, r1: float, z0: float, z1: float) -> tuple[int, float]:
        c, v = cells
        r = np.hypot(c[:, 0], c[:, 1])
        inside = (r >= r0) & (r < r1) & (c[:, 2] > z0) & (c[:, 2] < z1)
        return int(inside.sum()), float(np.median(v[inside]))

    def split(box) -> tuple[float, float]:
        # (cells, median cell volume) of the refined mesh over those of the base
        (n_f, v_f), (n_c, v_c) = region(fine, *box), region(coarse, *box)
        assert n_c > 0
        return n_f / n_c, v_f / v_c

    # The core square (r < 0.2 R): each cell split 2 x 2 across the axis, a quarter of the
    # volume; the zone's bound cuts no base cell there, the box's edge does (counts ~4).
    ratio_n, ratio_v = split((0.0, 0.2, 2.0, 8.0))
    assert ratio_v == pytest.approx(0.25, rel=0.02) and 3.3 < ratio_n < 4.2
    # The band, between its bounds (faces) and clear of them: 2 x 2 x 2 (its cells are graded
    # towards the liner, so the median volume is near, not at, an eighth).
    ratio_n, ratio_v = split((sel.band_r_in + 0.02, 0.999, 0.05, sel.band_z_top - 0.1))
    assert 7.0 < ratio_n < 9.0 and 0.11 < ratio_v < 0.14
    # Unsplit: ring A's outer rows, ring B's middle, ring B above the band, the exhaust pipe.
    for box in ((0.46, 0.5, 2.0, 8.0), (0.55, 0.7, 2.0, 8.0),
                (sel.band_r_in + 0.02, 0.999, sel.band_z_top + 0.3, 8.0), (0.0, 0.5, 10.5, 13.5)):
        assert split(box) == (1.0, pytest.approx(1.0, rel=1e-6)), box


@pytest.mark.parametrize("name", CASES)
def test_inlet_flux_is_pi_R2_Vb_and_equals_outlet_flux(runs, name):
    spec, case, _ = runs[name]

    def flux(patch: str) -> np.ndarray:
        return np.loadtxt(case / f"postProcessing/{patch}Flux/0/surfaceFieldValue.dat")[:, 1]

    q_in, q_out = -flux("inlet"), flux("outlet")
    target = math.pi * spec.R**2 * spec.V_b
    assert abs(q_in[-1] - target) / target < 0.005
    assert abs(q_out[-1] - q_in[-1]) / q_in[-1] < 0.005


@pytest.mark.parametrize("name", CASES)
def test_flux_through_every_plane_is_the_inflow(runs, name):
    # Continuity on the mesh's own face layers at z_1..z_6 (what analysis integrates S on):
    # the layer must span the whole section, not only the refined cells' extra layers.
    spec, case, _ = runs[name]
    mesh = read_polymesh(case)
    last = max((p for p in case.iterdir() if re.fullmatch(r"[0-9.e+-]+", p.name)),
               key=lambda p: float(p.name))
    phi = read_internal_field(last / "phi", len(mesh.owner))
    q_in = -np.loadtxt(case / "postProcessing/inletFlux/0/surfaceFieldValue.dat")[-1, 1]
    # The section is a polygon of 4 n_t sides (the blocks' arcs end in chords between points).
    sides = 4 * spec.res.n_t
    polygon = 0.5 * sides * spec.R**2 * math.sin(2.0 * math.pi / sides)
    for k in range(1, len(PLANES_Z_OVER_R)):
        layer = face_layer(mesh, PLANES_Z_OVER_R[k] * spec.R)
        area = np.abs(mesh.face_areas[layer.faces, 2]).sum()
        assert area == pytest.approx(polygon, rel=1e-6), k
        q = float(np.sum(phi[layer.faces] * np.sign(mesh.face_areas[layer.faces, 2])))
        assert q == pytest.approx(q_in, rel=0.005), (k, q)


def test_each_level_is_four_thirds_of_the_one_below_in_every_direction():
    counts = [LEVELS[n] for n in RESOLVED_PRESETS]
    for lo, hi in zip(counts, counts[1:], strict=False):
        ratios = [b / a for a, b in zip(lo, hi, strict=True)]
        assert min(ratios) >= 1.3 and max(ratios) <= 1.5, ratios


def test_finest_level_cell_count_from_its_blocks():
    # res3 at 100 % open, counted by hand from its blocks: per layer the core square n_t^2
    # and 4 n_t cells per radial row of each ring; the core zone (square and the inner half
    # of ring A, split 2 x 2) from the piston to the first face at or above 9 R, the band
    # (ring B's graded half and ring C's rows to 1.26 R, split 2 x 2 x 2) to 1.5 R.
    spec = CaseSpec(mesh="res3")
    n_t, n_ra, n_rb, n_rc, _n_zl, n_zp, n_zc, n_ze = LEVELS["res3"]
    ring = 4 * n_t
    base = ((n_t**2 + ring * (n_ra + n_rb)) * n_zc + (n_t**2 + ring * (n_ra + n_rb + n_rc)) * n_zp
            + (n_t**2 + ring * n_ra) * n_ze)
    assert base_cell_count(spec) == base == 101910
    # cylinder layer: 10 cells over the first R (graded), then 54 of 9 R / 54 = 1/6 R
    k_core = 10 + 48  # z = 1 + 48 / 6 = 9 R
    k_band = 10 + 3  # z = 1.5 R
    core = (n_t**2 + ring * n_ra // 2) * (n_zp + k_core)
    rows_c = 4  # ring C faces at 1, 1.043, 1.098, 1.170, 1.264 R (graded 6 over 8 cells)
    band = ring * (n_rb // 2) * (n_zp + k_band) + ring * rows_c * n_zp
    sel = selection(spec)
    assert (sel.core_count, sel.band_count) == (core, band)
    assert sel.core_z_top == pytest.approx(ZONES.core_z_top, abs=1e-9)
    assert spec.cells == base + 3 * core + 7 * band == 256965


@pytest.mark.slow
def test_middle_level_meshes_with_the_stated_cells(tmp_path):
    from foamcases.runner import build_mesh, check_mesh

    spec = CaseSpec(mesh="res2")
    case = write_case(spec, tmp_path / "res2")
    build_mesh(case, spec, lambda s: None)
    assert check_mesh(case, lambda s: None) == spec.cells == 105028
    assert _check_mesh(case)[1] < 60.0

"""Penalised cases: Poiseuille against the parabola, drag balance, the custom STL case through
the command line, refused inputs, and the exact acoustic-scattering solution."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hrsph_ref import geometry as g
from hrsph_ref.__main__ import EXIT_BAD_INPUT, main
from hrsph_ref.cases import CASES
from hrsph_ref.cases import acoustic_scattering as ac
from hrsph_ref.params import SolverParams
from hrsph_ref.solver import run


def test_poiseuille_64_heaviside_within_measured_bound(tmp_path):
    """64^2, Re = 10, from the parabola to t = 1. Measured: L_inf 0.0322 of U; the Heaviside
    wall acts at the first solid node (the surface y = 0.4 lies 0.6 h past the last fluid node,
    measured shift 0.44 cells), so the error is first order in h with a constant that depends
    on where the surface falls between nodes; bound 0.036."""
    case = CASES["poiseuille"]
    s = run(case, case.params(n=64, start="parabola", t_end=1.0), SolverParams(), tmp_path,
            progress=False)
    assert s["status"] == "completed"
    assert s["linf_end"] < 0.036
    assert 0.35 < s["wall_shift_cells_end"] < 0.55
    assert s["drag_x_end"] == pytest.approx(s["body_force"] * 0.8, rel=0.03)


def test_cylinder_array_drag_against_sangani_acrivos(tmp_path):
    """Re = 1, 32^2, a stiff penalty (alpha = 2e-4: Brinkman layer sqrt(nu eta) = 0.0014 L) to
    steady state. The penalty drag balances G x fluid mass (conservation), and the array's
    drag K = drag / (1 - c) / (mu U) (Sangani & Acrivos' F is G L^2, the force of a mean
    pressure gradient) is theirs for a radius within half a cell of the STL's. Measured:
    balance 0.999, K = 27.1 against 30.3, effective radius 0.188 (-0.38 cells). Counting the
    penalty drag alone as F would give K = 23.7 and -0.85 cells: the bound tells them apart."""
    from hrsph_ref.cases import cylinder as cyl

    case = CASES["cylinder"]
    s = run(case, case.params(n=32, alpha=2e-4), SolverParams(), tmp_path, progress=False)
    assert s["status"] == "completed"
    assert s["drag_over_body_force"] == pytest.approx(1.0, abs=0.005)
    assert s["drag_coefficient"] == pytest.approx(
        s["drag_x"] / (1 - cyl.SOLID_FRACTION) / s["u_mean_end"], rel=1e-12)  # mu = 1
    assert -0.5 < s["effective_radius_shift_cells"] < 0.0
    assert cyl.sangani_acrivos(math.pi * s["effective_radius"] ** 2) == pytest.approx(
        s["drag_coefficient"], rel=1e-8)


def test_poiseuille_smooth_mask_narrows_the_channel(tmp_path):
    """The smooth step centred on the surface puts the effective wall about one cell (a
    quarter of the 4-cell band) into the fluid (measured -1.06 at 32^2)."""
    case = CASES["poiseuille"]
    s = run(case, case.params(n=32, mask="smooth", start="parabola", t_end=0.5),
            SolverParams(), tmp_path, progress=False)
    assert -1.3 < s["wall_shift_cells_end"] < -0.8


def test_custom_stl_through_the_cli_conserves_momentum_with_the_drag(tmp_path):
    stl = g.write_stl(tmp_path / "body.stl", g.cylinder_triangles((0.5, 0.5), 0.15, 64))
    out = tmp_path / "run"
    rc = main(["run", "custom", "--stl", str(stl), "--velocity", "1,0", "--re", "100",
               "--n", "32", "--t-end", "0.05", "--out", str(out), "--quiet"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["drag_x_end"] > 0.0
    data = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True, dtype=None,
                         encoding=None)
    # every other term conserves momentum exactly: its change is minus the penalty's impulse
    impulse = np.nansum(data["drag_x"][1:] * data["dt"][1:])
    change = data["momentum_x"][-1] - data["momentum_x"][0]
    assert change == pytest.approx(-impulse, rel=1e-9, abs=1e-12)
    assert abs(data["momentum_y"][-1]) < 1e-12


@pytest.mark.parametrize(
    "args, message",
    [
        (["custom", "--n", "16"], "--stl FILE is required"),
        (["custom", "--stl", "nowhere.stl"], "no such file"),
        (["custom", "--stl", "OPEN", "--n", "16"], "not a closed surface"),
        (["custom", "--stl", "FAR", "--n", "16"], "does not overlap"),
        (["custom", "--stl", "FAR", "--velocity", "1"], "not a 2-D vector"),
        (["cavity", "--n", "33"], "an even integer"),
        (["poiseuille", "--mask", "tophat"], "mask = 'tophat'"),
        (["poiseuille", "--phi", "0"], "phi = 0.0"),
        (["acoustic-scattering", "--length", "12"], "length = 12.0"),
        (["acoustic-scattering", "--t-end", "20"], "t_end = 20.0"),
        (["acoustic-scattering", "--cylinder", "no"], "cylinder = 'no' is not known"),
    ],
)
def test_refused_inputs(tmp_path, capsys, args, message):
    tri = g.cylinder_triangles((0.5, 0.5), 0.2, 32)
    g.write_stl(tmp_path / "open.stl", tri[:-3])
    g.write_stl(tmp_path / "far.stl", tri + np.array([5.0, 5.0, 0.0]))
    args = [a.replace("OPEN", str(tmp_path / "open.stl")).replace("FAR", str(tmp_path / "far.stl"))
            for a in args]
    out = tmp_path / "out"
    assert main(["run", *args, "--out", str(out)]) == EXIT_BAD_INPUT
    assert message in capsys.readouterr().err
    assert not (out / "summary.json").exists()


def test_exact_scattering_solution_against_independent_limits():
    """The Weber-transform series (1) reproduces the initial Gaussian at t = 0 and (2) equals
    the free-space Hankel-transform solution at (0, 4) before the reflection arrives
    (c t < 2.5 + 3.5 = 6 minus the pulse's width). A wider pulse (b = ln 2 / 0.16) nearer the
    cylinder (x = 3) than the benchmark's keeps the test short: the same code, fewer orders."""
    b, src = math.log(2) / 0.16, 3.0
    x = np.array([3.1, 2.8, 3.0, 0.0])
    y = np.array([0.05, 0.1, 0.3, 4.0])
    t = np.array([0.0, 3.9, 4.3, 4.6, 4.8])
    p = ac.exact_pressure(np.hypot(x, y), np.arctan2(y, x), t, k_max=16.0, b=b, source=src)
    assert np.allclose(p[0, :3], np.exp(-b * ((x[:3] - src) ** 2 + y[:3] ** 2)), atol=1e-4)
    free = ac.free_space_pressure(0.0, 4.0, t[1:], k_max=16.0, b=b, source=src)[:, 0]
    assert np.abs(free).max() > 0.04  # the direct pulse passes by in this window
    assert np.allclose(p[1:, 3], free, atol=5e-4 * np.abs(free).max())


def test_acoustic_pulse_without_the_cylinder_is_compared_with_free_space():
    """--cylinder off: no solid on the mesh (the porous time-step limit stays, so dt is the
    cylinder run's), and the measures against the free-space solution, one pulse per point:
    a history equal to that solution has zero error, one 10 % low an error of 0.1."""
    p = ac.Params(n=40, cylinder="off")
    phys = ac.physics(p)
    pen = ac.penalty(p, phys)
    assert pen.chi.max() == 0.0
    assert ac.penalty(ac.Params(n=40), phys).chi.max() == 1.0
    t = np.linspace(0.0, 10.0, 101)
    th = np.radians(ac.SAMPLE_THETA)
    free = ac.free_space_pressure(5 * np.cos(th), 5 * np.sin(th), t)
    cols = {"t": t, **{f"p_{int(a)}": free[:, i] for i, a in enumerate(ac.SAMPLE_THETA)}}
    m = ac.measures(p, phys, cols)
    assert sorted(k for k in m if k.startswith("err")) == ["err_135_all", "err_180_all",
                                                          "err_90_all"]
    assert max(m[k] for k in m if k.startswith("err")) < 1e-12
    cols["p_90"] = 0.9 * cols["p_90"]
    assert ac.measures(p, phys, cols)["err_90_all"] == pytest.approx(0.1)

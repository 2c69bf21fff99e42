"""Lid-driven cavity at Re = 100 on a coarse grid against Ghia, Ghia & Shin (1982)."""

from __future__ import annotations

import numpy as np

from hrsph_ref.cases import CASES
from hrsph_ref.cases.cavity import ghia_column, load_ghia
from hrsph_ref.params import SolverParams
from hrsph_ref.solver import run


def test_ghia_tables_ship_with_the_package():
    header, data = load_ghia("u")
    assert header[0] == "y" and "Re100" in header and "Re10000" in header
    assert data.shape == (17, 8)
    y, u = ghia_column("u", 100)
    assert y[0] == 0.0 and y[-1] == 1.0 and u[-1] == 1.0 and u[0] == 0.0
    x, v = ghia_column("v", 1000)
    assert v.min() < -0.5 and v[0] == 0.0  # Ghia's Re = 1000 v minimum -0.52644


def test_cavity_re100_coarse_within_stated_rms(tmp_path):
    """32^2, Re = 100, t = 12: measured u RMS 0.033 and v RMS 0.010 against Ghia (at t = 15);
    stated bounds 0.045 and 0.02. The run is steady: KE changed < 1e-3 over the last unit."""
    case = CASES["cavity"]
    s = run(case, case.params(n=32, re=100.0, t_end=12.0), SolverParams(), tmp_path,
            progress=False)
    assert s["status"] == "completed"
    assert s["u_rms_diff"] < 0.045 and s["v_rms_diff"] < 0.02
    assert s["u_max_diff"] < 0.09
    assert s["steady"]
    cu = np.genfromtxt(tmp_path / "centreline_u.csv", delimiter=",", names=True)
    # the lid and the bottom wall are held by the penalty: u = 1 and 0 there (within 1 %)
    assert abs(cu["u"][-1] - 1.0) < 0.01 and abs(cu["u"][0]) < 0.01
    assert (tmp_path / "velocity.png").exists() and (tmp_path / "lid.stl").exists()


def test_steadiness_measures_tell_a_slow_oscillation_from_a_settled_run():
    """An oscillation of period 70 and amplitude 2 % that ends on its crest changes the energy
    by 0.02 (1 - cos(2 pi / 70)) = 8e-5 over the last unit: one unit's change calls it steady.
    Its range over the last 10 units is 0.02 (1 - cos(2 pi 10 / 70)) = 0.0075 of the mean.
    (The range is reported beside ``steady``; the verdict stays the one-unit test's.)"""
    from hrsph_ref.cases.cavity import measures

    p = CASES["cavity"].params(n=32, re=1e4)
    t = np.linspace(0.0, 50.0, 50001)
    osc = 1.0 + 0.02 * np.cos(2 * np.pi * (t - 50.0) / 70.0)
    m = measures(p, None, {"t": t, "ke_cavity": osc})
    assert m["ke_change_last_unit"] < 1e-3 and m["steady"]
    # over the last 10 units: 0.02 (1 - cos(2 pi 10 / 70)) / mean
    expect = 0.02 * (1 - np.cos(2 * np.pi * 10 / 70)) / osc[t >= 40].mean()
    assert abs(m["ke_range_last_span"] - expect) < 1e-6 and m["ke_span"] == 10.0
    flat = measures(p, None, {"t": t, "ke_cavity": np.full_like(t, 0.03)})
    assert flat["ke_range_last_span"] == 0.0 and flat["steady"]

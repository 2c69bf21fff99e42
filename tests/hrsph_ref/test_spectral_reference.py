"""The pseudo-spectral reference against exact solutions: Taylor-Green decay in 2-D and in 3-D
(the 2-D vortex in each coordinate plane of the 3-D solver), an ABC (Beltrami) flow, and the
exact energy conservation of the truncated inviscid 3-D Taylor-Green flow."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from hrsph_ref.cases import get_case
from hrsph_ref.cases.taylor_green_3d import initial_velocity
from hrsph_ref.reference import spectral as sp
from hrsph_ref.reference.run import ReferenceParams, run_reference


def _steps(uh, grid, nu, dt, steps):
    k, k2, mask = grid.k(), grid.k2(), grid.dealias_mask()
    for _ in range(steps):
        uh = sp.ifrk4_step(uh, dt, nu, grid, k, k2, mask)
    return uh


def test_taylor_green_2d_case_decays_exactly(tmp_path):
    case = get_case("taylor-green-2d")
    s = run_reference(case, case.params(n=16, re=100.0), ReferenceParams(), tmp_path,
                      progress=False)
    assert s["status"] == "completed"
    assert s["t"] == pytest.approx(2 * 100 / (8 * math.pi**2), rel=1e-12)
    assert s["linf_max"] < 1e-8  # max speed against U e^{bt}
    assert s["l2_max"] < 1e-8  # the whole field against the exact one
    assert {"summary.json", "timeseries.csv", "max_velocity.csv"} <= set(s["files"])


@pytest.mark.parametrize("plane", [(0, 1), (1, 2), (2, 0)])
def test_taylor_green_in_each_plane_of_the_3d_solver(plane):
    n, nu, dt, steps = 16, 0.05, 0.05, 40
    g = sp.Grid(3, n, 2 * math.pi)
    x = np.meshgrid(*[np.arange(n) * g.h] * 3, indexing="ij")
    a, b = plane
    u = np.zeros((3, n, n, n))
    u[a] = np.sin(x[a]) * np.cos(x[b])
    u[b] = -np.cos(x[a]) * np.sin(x[b])
    uh = _steps(sp.forward(u, 3), g, nu, dt, steps)
    exact = u * math.exp(-2 * nu * dt * steps)  # |k|^2 = 2
    assert np.abs(sp.inverse(uh, g) - exact).max() < 1e-8 * np.abs(exact).max()


def test_abc_beltrami_flow_decays_exactly():
    # u x omega = 0 for a Beltrami field (omega = u): the nonlinear term vanishes pointwise.
    n, nu, dt, steps = 16, 0.02, 0.1, 30
    g = sp.Grid(3, n, 2 * math.pi)
    x, y, z = np.meshgrid(*[np.arange(n) * g.h] * 3, indexing="ij")
    a, b, c = 1.0, 0.7, 0.4
    u = np.stack([a * np.sin(z) + c * np.cos(y), b * np.sin(x) + a * np.cos(z),
                  c * np.sin(y) + b * np.cos(x)])
    uh = _steps(sp.forward(u, 3), g, nu, dt, steps)
    exact = u * math.exp(-nu * dt * steps)
    assert np.abs(sp.inverse(uh, g) - exact).max() < 1e-8


def test_3d_taylor_green_initial_energy_and_enstrophy():
    g = sp.Grid(3, 16, 2 * math.pi)
    x = np.meshgrid(*[np.arange(16) * g.h] * 3, indexing="ij")
    uh = sp.forward(initial_velocity(np.stack(x)), 3)  # the case's own initial field
    assert sp.kinetic_energy_mean(uh, g) == pytest.approx(1 / 8, rel=1e-14)
    assert sp.enstrophy_mean(uh, g) == pytest.approx(3 / 8, rel=1e-14)  # |omega|^2 = 3 |u|^2
    assert sp.divergence_max(uh, g) < 1e-14


def test_truncated_inviscid_3d_taylor_green_conserves_energy():
    # The 2/3-dealiased Galerkin system conserves energy exactly; RK4 leaves O(dt^5) per step.
    g = sp.Grid(3, 16, 2 * math.pi)
    x = np.stack(np.meshgrid(*[np.arange(16) * g.h] * 3, indexing="ij"))
    uh0 = sp.forward(initial_velocity(x), 3)
    uh = _steps(uh0, g, 0.0, 0.02, 100)  # to t = 2: energy has moved to higher modes
    e0, e1 = sp.kinetic_energy_mean(uh0, g), sp.kinetic_energy_mean(uh, g)
    moved = np.abs(uh - uh0).max() / np.abs(uh0).max()
    assert moved > 0.1  # the nonlinear term did act
    assert abs(e1 / e0 - 1.0) < 1e-8
    assert sp.divergence_max(uh, g) < 1e-12


def test_3d_taylor_green_reference_run_balances_dissipation(tmp_path):
    case = get_case("taylor-green-3d")
    s = run_reference(case, case.params(n=16, re=100.0, t_end=1.0), ReferenceParams(cfl=0.2),
                      tmp_path, progress=False)
    e = np.genfromtxt(tmp_path / "energy.csv", delimiter=",", names=True)
    assert e["E_k"][0] == pytest.approx(0.125, rel=1e-9)
    assert e["enstrophy"][0] == pytest.approx(0.375, rel=1e-9)
    # -dE/dt (differences of the series) against 2 nu <|omega|^2/2>: exact for the solver.
    i = slice(2, -2)
    eps = e["dissipation"][i]
    assert np.abs(eps / (2 * 0.01 * e["enstrophy"][i]) - 1).max() < 1e-3
    assert s["effective_viscosity_ratio"] == pytest.approx(1.0, abs=1e-3)


def test_dealias_mask_keeps_the_two_thirds():
    g = sp.Grid(2, 12, 1.0)
    m = g.dealias_mask()
    assert m.shape == (12, 7)
    # |k| < 4 kept: -3..3 on the full axis (7 of 12), 0..3 on the half axis.
    assert m.sum() == 7 * 4


def test_grid_refuses_odd_n():
    with pytest.raises(ValueError, match="n = 15 is out of range"):
        sp.Grid(2, 15, 1.0)


def test_reference_command_line(tmp_path):
    out = tmp_path / "ref"
    r = subprocess.run([sys.executable, "-m", "hrsph_ref", "reference", "taylor-green-2d",
                        "--n", "16", "--quiet", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["linf_max"] < 1e-8
    bad = subprocess.run([sys.executable, "-m", "hrsph_ref", "reference", "taylor-green-2d",
                          "--cfl", "2", "--out", str(tmp_path / "bad")],
                         capture_output=True, text=True)
    assert bad.returncode == 2
    assert "cfl = 2.0 is out of range" in bad.stderr
    assert not (tmp_path / "bad").exists()


def test_interrupted_reference_resumes_to_the_straight_runs_state(tmp_path, monkeypatch):
    # The double shear layer (nonlinear) at 32^2: a run stopped after 7 steps and resumed
    # from its checkpoint ends where an uninterrupted run ends, step for step.
    case = get_case("double-shear-layer")
    cp, rp = case.params(n=32, re=1000.0, t_end=0.3), ReferenceParams()
    straight = run_reference(case, cp, rp, tmp_path / "a", progress=False)
    real_step, calls = sp.ifrk4_step, {"n": 0}

    def stop_at_8(*args, **kw):
        calls["n"] += 1
        if calls["n"] == 8:
            raise KeyboardInterrupt
        return real_step(*args, **kw)

    monkeypatch.setattr(sp, "ifrk4_step", stop_at_8)
    part = run_reference(case, cp, rp, tmp_path / "b", progress=False, checkpoint_every=1e-9)
    assert part["status"] == "interrupted" and part["steps"] == 7
    resumed_steps = {"n": 0}

    def counted(*args, **kw):
        resumed_steps["n"] += 1
        return real_step(*args, **kw)

    monkeypatch.setattr(sp, "ifrk4_step", counted)
    with pytest.raises(ValueError, match="parameter cfl"):
        run_reference(case, cp, ReferenceParams(cfl=0.4), tmp_path / "b", progress=False,
                      resume=True)
    done = run_reference(case, cp, rp, tmp_path / "b", progress=False, resume=True)
    assert done["status"] == "completed" and done["steps"] == straight["steps"] > 7
    assert resumed_steps["n"] == straight["steps"] - 7  # continued, not restarted
    assert done["t"] == straight["t"]
    a = np.genfromtxt(tmp_path / "a/timeseries.csv", delimiter=",", names=True)
    b = np.genfromtxt(tmp_path / "b/timeseries.csv", delimiter=",", names=True)
    assert a.shape == b.shape
    for col in ("t", "kinetic_energy", "enstrophy"):
        assert b[col] == pytest.approx(a[col], rel=1e-12, abs=1e-300)
    with pytest.raises(ValueError, match="no checkpoint"):
        run_reference(case, cp, rp, tmp_path / "c", progress=False, resume=True)

"""2-D Taylor-Green at Re = 100 to t = 2 Re / (8 pi^2): error bounds and observed order.

The bounds are what this code measured (benchmarks/results/hrsph_report.md) with about
10 % margin; the source claims L_inf between 0.5 % and 1.4 % at 64^2 and third order.
"""

import math

import numpy as np
import pytest

from hrsph_ref import solver
from hrsph_ref.cases import get_case
from hrsph_ref.diagnostics import fitted_order
from hrsph_ref.params import SolverParams

CASE = get_case("taylor-green-2d")
# n -> measured max L_inf over the run (Re = 100, Ma = 0.1, defaults, filter 1).
MEASURED = {16: 1.222e-2, 32: 5.18e-3, 64: 2.19e-3}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for n in (16, 32, 64):
        out[n] = solver.run(CASE, CASE.params(n=n), SolverParams(),
                            tmp_path_factory.mktemp(f"tg{n}"), progress=False)
    return out


def test_default_end_time_is_where_the_velocity_decayed_to_e_minus_2(runs):
    s = runs[32]
    assert s["t_end"] == pytest.approx(2 * 100 / (8 * math.pi**2))
    assert s["u_exact_end"] == pytest.approx(math.exp(-2.0), rel=1e-12)
    assert s["status"] == "completed" and s["binding_limit"] == "acoustic"


@pytest.mark.parametrize("n", [32, 64])
def test_error_bounds(runs, n):
    assert runs[n]["linf_max"] < 1.1 * MEASURED[n]


def test_observed_order_16_to_64(runs):
    ns = [16, 32, 64]
    order = fitted_order([1 / n for n in ns], [runs[n]["linf_max"] for n in ns])
    # Measured 1.24. The error is the compact Laplacian's too-slow decay (second order:
    # 0.66 % at 32^2, 0.17 % at 64^2) plus a compressibility error of about 0.1 % at Ma = 0.1
    # that does not shrink with h; the claimed third order is not there.
    assert 1.0 < order < 1.5


def test_mass_is_conserved_to_round_off(runs):
    for s in runs.values():
        assert s["mass_relative_change"] < 1e-13


def test_numba_and_numpy_backends_give_the_same_run(tmp_path):
    results = {}
    for backend in ("numba", "numpy"):
        s = solver.run(CASE, CASE.params(n=16, t_end=0.05), SolverParams(backend=backend),
                       tmp_path / backend, progress=False)
        results[backend] = np.load(tmp_path / backend / "checkpoint.npz")["u"]
        assert s["steps"] == 10
    np.testing.assert_allclose(results["numba"], results["numpy"], rtol=0, atol=1e-13)


def test_first_stage_acceleration_converges_to_the_exact_lagrangian_acceleration():
    # Independent of the solver's assembly: for the exact solution,
    # Du/Dt = (-grad p + mu lap u) / rho, with p and u known in closed form.
    errs = []
    for n in (16, 32, 64):
        cp = CASE.params(n=n)
        phys = CASE.physics(cp)
        x, u, m = CASE.initial(cp, phys)
        rhs = solver.stage_rhs(phys, SolverParams(), m)
        dxdt, a = rhs(0.0, [x, u])
        k = 2 * np.pi
        grad_p = 0.25 * 4 * np.pi * np.stack([np.sin(2 * k * x[0]), np.sin(2 * k * x[1])])
        rho = m / phys.h**2
        exact = (-grad_p - phys.mu * 2 * k**2 * u) / rho
        np.testing.assert_array_equal(dxdt, u)
        errs.append(np.abs(a - exact).max() / np.abs(exact).max())
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    np.testing.assert_allclose(order, 2.0, atol=0.05)


def test_remeshing_every_n_steps_and_on_distortion(tmp_path):
    def go(name, **kw):
        return solver.run(CASE, CASE.params(n=32, t_end=0.5), SolverParams(**kw),
                          tmp_path / name, progress=False)

    base = go("a")
    every2 = go("b", remesh_every=2)
    # Distortion only: sum(dt |grad u|) since the last remesh reaches 0.012; |grad u| is
    # about 2 pi exp(bt) (from 6.2 down to 4.2 here) and dt = 2.5e-3: every step at first,
    # every second step later.
    distort = go("c", remesh_every=10**6, remesh_distortion=0.012)
    assert base["remeshes"] == base["steps"] == 200
    assert every2["remeshes"] == 100
    assert 100 < distort["remeshes"] < 200
    for s in (every2, distort):
        assert s["mass_relative_change"] < 1e-13
        # Measured 5.6e-3 (every 2) against 2.1e-3 (every step). Remeshing every 3rd step or
        # less often lets grid-scale acoustic noise grow at this Ma and time step (README).
        assert s["linf_max"] < 4 * base["linf_max"]


def test_smagorinsky_dissipates_the_analytic_sgs_rate(tmp_path):
    # For the TG field 2 S:S = 4 k^2 sin^2(kx) sin^2(ky), so the sub-grid dissipation
    # <2 nu_t S:S> = (C_s h)^2 <|S|^3> = (C_s h)^2 8 k^3 (4 / (3 pi))^2. It is the difference
    # of the energy drops of a Smagorinsky and a DNS run over the first steps.
    n, steps, cs = 64, 5, 0.17
    t_end = steps * 0.8 / (n * 10.0)
    e = {}
    for model in ("dns", "smagorinsky"):
        s = solver.run(CASE, CASE.params(n=n, t_end=t_end), SolverParams(model=model, cs=cs),
                       tmp_path / model, progress=False)
        e[model] = np.genfromtxt(tmp_path / model / "timeseries.csv", delimiter=",",
                                 names=True, dtype=None, encoding=None)["kinetic_energy"]
        assert s["steps"] == steps
    k = 2 * math.pi
    rate = (cs / n) ** 2 * 8 * k**3 * (4 / (3 * math.pi)) ** 2  # per unit volume, rho = 1
    measured = (e["dns"][-1] - e["smagorinsky"][-1]) / t_end
    assert measured == pytest.approx(rate, rel=0.05)  # measured: 0.986 of the rate

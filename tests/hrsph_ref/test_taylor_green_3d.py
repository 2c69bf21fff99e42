"""3-D Taylor-Green at 16^3 for a few steps: mass to round-off, viscous energy decay."""

import math

import numpy as np
import pytest

from hrsph_ref import solver
from hrsph_ref.cases import get_case
from hrsph_ref.params import SolverParams

CASE = get_case("taylor-green-3d")
N, RE, STEPS = 16, 100.0, 3


def _run(out, filter_strength):
    dt = 0.8 * (2 * math.pi / N) / 10.0  # the acoustic limit binds
    s = solver.run(CASE, CASE.params(n=N, re=RE, t_end=STEPS * dt),
                   SolverParams(filter=filter_strength), out, progress=False)
    return s, np.genfromtxt(out / "energy.csv", delimiter=",", names=True)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The plain scheme exactly: no filter."""
    return _run(tmp_path_factory.mktemp("tg3d"), 0.0)


@pytest.fixture(scope="module")
def run_filtered(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("tg3df"), 1.0)


def test_mass_is_conserved_to_round_off(run):
    s, _ = run
    assert s["steps"] == STEPS
    assert s["mass_relative_change"] < 1e-13


def test_initial_energy_and_enstrophy(run):
    _, e = run
    h = 2 * math.pi / N
    # energy.csv keeps 10 significant digits.
    assert e["E_k"][0] == pytest.approx(0.125, rel=1e-9)
    # Central differences see sin x as (sin h / h) cos x: enstrophy 3/8 times that squared.
    assert e["enstrophy"][0] == pytest.approx(0.375 * (math.sin(h) / h) ** 2, rel=1e-9)


def test_kinetic_energy_decays_at_the_viscous_rate(run):
    s, e = run
    nu = 1.0 / RE
    # Stokes decay of the k^2 = 3 mode: E = E0 exp(-6 nu t). Measured: 6 % slower after three
    # steps, because at 16^3 the wide pressure gradient is 10 % off for the k = 2 pressure
    # mode and the imbalance trades energy with an acoustic wave.
    drop = 1.0 - e["E_k"] / e["E_k"][0]
    exact = 1.0 - np.exp(-6.0 * nu * e["t"])
    assert drop[-1] == pytest.approx(exact[-1], rel=0.08)
    # Over the first step the acoustic exchange has not started: the decay is the discrete
    # viscous one, rate 2 nu * 3 (4 / h^2) sin^2(h / 2), to 1.5 % (measured 0.7 %).
    h = 2 * math.pi / N
    discrete = 1.0 - math.exp(-2 * nu * 3 * (4 / h**2) * math.sin(h / 2) ** 2 * e["t"][1])
    assert drop[1] == pytest.approx(discrete, rel=0.015)
    assert np.all(np.diff(e["E_k"]) < 0)


def test_filter_adds_exactly_its_transfer_function(run, run_filtered):
    # Every velocity component has wavenumber 1 along each axis: the default filter multiplies
    # it by 1 - sin^6(h/2) per remesh (1/3 per axis, three axes), the energy by its square.
    _, e0 = run
    s1, e1 = run_filtered
    h = 2 * math.pi / N
    factor = (1 - math.sin(h / 2) ** 6) ** (2 * STEPS)
    # Measured extra drop 3.44e-4 against 3.31e-4: the filter also touches the k = 2
    # pressure modes, which trade a little energy with the velocity.
    assert 1 - e1["E_k"][-1] / e0["E_k"][-1] == pytest.approx(1 - factor, rel=0.1)
    assert s1["mass_relative_change"] < 1e-13

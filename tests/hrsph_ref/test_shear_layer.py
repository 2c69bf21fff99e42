"""Double shear layer: the spurious-braid-vortex criterion on constructed fields with and
without one, the initial field's energy and enstrophy against their closed forms, and the
effective viscosity on an exact viscous decay."""

import math

import numpy as np
import pytest

from hrsph_ref import solver, spectra
from hrsph_ref.cases import get_case
from hrsph_ref.cases.double_shear_layer import initial_velocity
from hrsph_ref.params import SolverParams
from hrsph_ref.reference import spectral as sp

N = 128


def _mesh(n=N):
    return np.meshgrid(np.arange(n) / n, np.arange(n) / n, indexing="ij")


def _periodic_gaussian(x, y, x0, y0, r):
    dx = (x - x0 + 0.5) % 1.0 - 0.5
    dy = (y - y0 + 0.5) % 1.0 - 0.5
    return np.exp(-(dx * dx + dy * dy) / r**2)


def _velocity_of(w):
    """Divergence-free velocity of a (zero-mean) vorticity field: psi = w / k^2."""
    g = sp.Grid(2, w.shape[0], 1.0)
    k, k2 = g.k(), g.k2()
    wh = np.fft.rfftn(w - w.mean())
    psi = np.where(k2 > 0, wh / np.where(k2 > 0, k2, 1.0), 0.0)
    return np.stack([np.fft.irfftn(1j * k[1] * psi, s=w.shape, axes=(0, 1)),
                     np.fft.irfftn(-1j * k[0] * psi, s=w.shape, axes=(0, 1))])


def _rolled_up(extra: bool):
    """Two rolled-up layers: a core of each sign, thin braids through them; optionally a
    smaller extra core of the lower layer's sign in its braid, half a period away."""
    x, y = _mesh()
    braid = lambda yc: 1.0 / np.cosh(40 * (y - yc)) ** 2  # noqa: E731
    w = (-60 * _periodic_gaussian(x, y, 0.25, 0.25, 0.05) - 25 * braid(0.25)
         + 60 * _periodic_gaussian(x, y, 0.75, 0.75, 0.05) + 25 * braid(0.75))
    if extra:
        w -= 45 * _periodic_gaussian(x, y, 0.75, 0.25, 0.02)
    return _velocity_of(w)


def test_criterion_finds_no_spurious_vortex_in_a_clean_roll_up():
    spurious, neg, pos = spectra.spurious_braid_vortex(_rolled_up(False), 1.0)
    assert (spurious, neg, pos) == (False, 1, 1)
    cores = sorted(spectra.vortex_cores(_rolled_up(False), 1.0), key=lambda c: c[2])
    assert cores[0][:2] == pytest.approx((0.25, 0.25), abs=1.5 / N)
    assert cores[1][:2] == pytest.approx((0.75, 0.75), abs=1.5 / N)


def test_criterion_finds_the_spurious_braid_vortex():
    spurious, neg, pos = spectra.spurious_braid_vortex(_rolled_up(True), 1.0)
    assert (spurious, neg, pos) == (True, 2, 1)
    extra = [c for c in spectra.vortex_cores(_rolled_up(True), 1.0)
             if abs(c[0] - 0.75) < 0.02 and abs(c[1] - 0.25) < 0.02]
    assert len(extra) == 1 and extra[0][2] < 0


def test_parallel_layers_have_no_vortex_core():
    # The initial field: shear (normalised Okubo-Weiss near 0) plus a weak perturbation.
    x, y = _mesh()
    spurious, neg, pos = spectra.spurious_braid_vortex(initial_velocity(x, y, 80.0, 0.05), 1.0)
    assert not spurious and neg <= 1 and pos <= 1


def test_criterion_refuses_bad_parameters():
    with pytest.raises(ValueError, match="min_rotation = 1.5 is out of range"):
        spectra.BraidCriterion(min_rotation=1.5)


def test_initial_energy_and_enstrophy_closed_forms():
    a, d = 80.0, 0.05
    x, y = _mesh(256)
    u = initial_velocity(x, y, a, d)
    # E = int (tanh^2 + d^2 sin^2) / 2 = (1 - (4/a) tanh(a/4)) / 2 + d^2 / 4
    e = 0.5 * (1 - 4 / a * math.tanh(a / 4)) + d * d / 4
    assert 0.5 * float(np.mean(u * u) * 2) == pytest.approx(e, rel=1e-12)
    # Z = int omega^2 / 2 = (2 a^2 int sech^4(a s) ds + (2 pi d)^2 / 2) / 2, int sech^4 = 4/(3a)
    z = 0.5 * (8 * a / 3 + 2 * math.pi**2 * d * d)
    assert spectra.enstrophy_mean(u, 1.0) == pytest.approx(z, rel=1e-8)


def test_effective_viscosity_of_an_exact_decay_is_one():
    # A single Fourier mode decays as E0 e^{-2 nu k^2 t} with enstrophy k^2 E.
    mu, k2 = 1e-3, (2 * math.pi) ** 2 * 2
    t = np.linspace(0.0, 2.0, 401)
    e = 0.25 * np.exp(-2 * mu * k2 * t)
    r = spectra.effective_viscosity_ratio(t, e, k2 * e, mu)
    assert np.abs(r - 1).max() < 1e-5
    # the quadratic least-squares slope over +-0.05 errs by O(rate^2 w^2) ~ 1e-6 here
    assert spectra.effective_viscosity_at(t, e, k2 * e, mu, 1.0) == pytest.approx(1, abs=1e-5)
    # Twice the dissipation at the same enstrophy: mu_eff = 2 mu.
    assert spectra.effective_viscosity_at(t, e, 0.5 * k2 * e, mu, 1.0) == pytest.approx(2, 1e-5)


def test_short_hrsph_run_records_and_conserves_mass(tmp_path):
    case = get_case("double-shear-layer")
    # 128^2 (a h = 0.625): the grid sum of the layer misses its integral by about
    # exp(-pi^2 / (a h)) ~ 1e-7 (trapezoidal rule on an analytic periodic function)
    s = solver.run(case, case.params(n=128, t_end=0.02), SolverParams(), tmp_path,
                   progress=False)
    assert s["status"] == "completed"
    assert s["mass_relative_change"] < 1e-13
    assert s["spurious_vortex"] is False and s["braid_checks"] >= 2
    e = np.genfromtxt(tmp_path / "energy.csv", delimiter=",", names=True)
    assert e["E_k"][0] == pytest.approx(0.5 * (1 - 0.05 * math.tanh(20)) + 0.05**2 / 4,
                                        rel=2e-6)
    assert (tmp_path / "vorticity.png").exists() and "verdict" in s
    # uniform initial density: no acoustic energy at t = 0, a little (of order Ma^2) after
    assert e["E_acoustic"][0] == 0.0 and 0 < e["E_acoustic"][-1] < 1e-3 * e["E_k"][0]

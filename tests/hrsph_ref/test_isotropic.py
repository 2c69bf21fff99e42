"""Isotropic turbulence: the random initial field is solenoidal to round-off and has the
prescribed spectrum (checked by an independent full-FFT shell sum); deliberately
under-resolved runs are detected as failed with their reason, resolved ones are not."""

import math

import numpy as np
import pytest

from hrsph_ref import solver, spectra
from hrsph_ref.cases import get_case
from hrsph_ref.cases.isotropic import grid_pile_up, initial_velocity, verdict
from hrsph_ref.params import SolverParams
from hrsph_ref.reference.run import ReferenceParams, run_reference

CASE = get_case("isotropic")
L = 2 * math.pi


def _spectrum_full_fft(u):
    """Shell sum of |u_hat|^2 / 2 over the full (complex) FFT: independent of the rfft path."""
    n = u.shape[1]
    uh = np.fft.fftn(u, axes=(1, 2, 3)) / n**3
    k = np.fft.fftfreq(n, 1 / n)
    kk = np.sqrt(k[:, None, None] ** 2 + k[None, :, None] ** 2 + k[None, None, :] ** 2)
    shell = np.rint(kk).astype(int)
    return np.bincount(shell.ravel(), weights=(0.5 * np.sum(np.abs(uh) ** 2, 0)).ravel())


@pytest.fixture(scope="module")
def field():
    return spectra.random_solenoidal_field(32, 3, L, lambda k: spectra.model_spectrum(k, 4.0),
                                           seed=7)


def test_random_field_is_solenoidal_to_round_off(field):
    n = field.shape[1]
    uh = np.fft.fftn(field, axes=(1, 2, 3))
    k = np.fft.fftfreq(n, 1 / n)
    div = (k[:, None, None] * uh[0] + k[None, :, None] * uh[1] + k[None, None, :] * uh[2])
    scale = np.abs(uh).max() * n / 2
    assert np.abs(div).max() < 1e-13 * scale
    # The Nyquist planes, where central differences are blind (sin(pi) = 0), are empty.
    assert np.abs(uh[:, n // 2]).max() < 1e-12 * np.abs(uh).max()


def test_random_field_has_the_prescribed_spectrum(field):
    e = _spectrum_full_fft(field)
    ks = np.arange(1, 16)
    want = spectra.model_spectrum(ks.astype(float), 4.0)
    assert e[1:16] == pytest.approx(want, rel=1e-10)
    assert e[0] < 1e-28 and e[16:].sum() < 1e-25  # nothing at k = 0 or beyond the last shell
    k, e2 = spectra.energy_spectrum(field, L)  # the package's own spectrum agrees
    assert e2[1:16] == pytest.approx(want, rel=1e-10)
    assert e2.sum() == pytest.approx(0.5 * np.mean(np.sum(field**2, 0)), rel=1e-12)


def test_seed_is_reproducible_and_matters(field):
    same = spectra.random_solenoidal_field(32, 3, L, lambda k: spectra.model_spectrum(k, 4.0), 7)
    other = spectra.random_solenoidal_field(32, 3, L, lambda k: spectra.model_spectrum(k, 4.0), 8)
    assert np.array_equal(same, field)
    assert np.abs(other - field).max() > 0.1 * np.abs(field).max()


def test_case_field_is_scaled_to_unit_max_speed():
    u = initial_velocity(CASE.params(n=16, k0=2.0, seed=3))
    assert math.sqrt(float(np.sum(u * u, 0).max())) == pytest.approx(1.0, rel=1e-12)


def test_tail_slope_of_power_laws():
    k = np.arange(1, 33, dtype=float)
    assert spectra.tail_slope(k, k ** (-5 / 3), 32.0) == pytest.approx(-5 / 3, rel=1e-12)
    assert spectra.tail_slope(k, k**2, 32.0) == pytest.approx(2.0, rel=1e-12)


def test_underresolved_truncated_run_piles_up_energy(tmp_path):
    # 24^3 spectral reference at Re = 1e5: the dealiased Galerkin system conserves energy,
    # so without dissipation at the cut-off its tail fills towards equipartition (k^2).
    s = run_reference(CASE, CASE.params(n=24, re=1e5, k0=2.0, t_end=8.0), ReferenceParams(),
                      tmp_path / "bad", progress=False)
    assert s["status"] == "completed" and s["pile_up"]
    assert 3.0 < s["pile_up_t"] < 8.0
    assert verdict(s).startswith("failed: energy piles up at the highest wavenumbers")
    assert s["verdict"] == verdict(s)  # summary.json and the command line say the same
    ok = run_reference(CASE, CASE.params(n=24, re=100.0, k0=2.0, t_end=8.0), ReferenceParams(),
                       tmp_path / "ok", progress=False)
    assert not ok["pile_up"] and ok["tail_slope_end"] < -2
    assert verdict(ok).startswith("stable to t = 8") and ok["verdict"] == verdict(ok)


def test_underresolved_hrsph_run_is_stopped_as_a_blow_up(tmp_path):
    # 16^3 at Re = 1e5 with the plain remeshing (no filter): kinetic energy grows in a
    # flow without a source; the solver stops the run and says why.
    sp = SolverParams(filter=0.0)
    s = solver.run(CASE, CASE.params(n=16, re=1e5, k0=2.0, t_end=3.0), sp, tmp_path / "bad",
                   progress=False)
    assert s["status"] == "unstable" and s["t"] < 3.0
    assert "kinetic energy grew" in s["reason"]
    assert verdict(s).startswith("failed: blow-up at t = ") and s["verdict"] == verdict(s)
    ok = solver.run(CASE, CASE.params(n=16, re=100.0, k0=2.0, t_end=3.0), sp, tmp_path / "ok",
                    progress=False)
    assert ok["status"] == "completed" and not ok["pile_up"] and not ok["grid_pile_up"]
    assert ok["grid_ratio_max"] < 1.0
    assert ok["E_k_end"] < ok["E_k_start"]
    assert 0 < ok["lagrangian_cfl_max"] <= 0.5  # the solver's Lagrangian limit
    assert {"spectra.csv", "spectra.png", "energy.csv"} <= set(ok["files"])


def test_grid_scale_pile_up_criterion():
    # Shells as at 64^3 (k up to 55 = 32 sqrt 3); kmax = n/3 = 21.3.
    k = np.arange(0, 56, dtype=float)
    falling = np.concatenate([[0.0], k[1:] ** (-10.0)])  # a stable run's steep tail
    assert grid_pile_up(k, falling, 64 / 3)[0] < 1.0
    # the unfiltered run's end: the same tail plus a bump at k = 49 holding about 4 %
    bump = falling + 0.05 * falling.sum() * np.exp(-0.5 * ((k - 49) / 3) ** 2) / 7.5
    ratio, frac = grid_pile_up(k, bump, 64 / 3)
    assert ratio > 1.0 and 0.01 < frac < 0.1
    # a reference's dealiased field: nothing beyond the cut-off at all
    cut = np.where(k <= 21, falling, 0.0)
    assert grid_pile_up(k, cut, 64 / 3) == (0.0, 0.0)

"""A Lamb-Oseen fit keeps its parameters only where it found a core."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.corefit import lamb_oseen_core, lamb_oseen_jacobian, review_summary
from analysis.measures import lamb_oseen

X = np.linspace(-0.9, 0.9, 181)  # the report's fitted range at a spacing of 0.01 R


def test_jacobian_against_central_differences():
    h = 1e-6
    for omega, c in ((2.0, 0.3), (-0.7, 1.4)):
        jac = lamb_oseen_jacobian(X, omega, c)
        d_om = (lamb_oseen(X, omega + h, c) - lamb_oseen(X, omega - h, c)) / (2 * h)
        d_c = (lamb_oseen(X, omega, c + h) - lamb_oseen(X, omega, c - h)) / (2 * h)
        np.testing.assert_allclose(jac[:, 0], d_om, atol=1e-8)
        np.testing.assert_allclose(jac[:, 1], d_c, atol=1e-7)


def test_core_found_with_standard_errors_that_match_the_spread_of_repeats():
    """2 % noise on Omega = 2, c = 0.3: the fit finds the core, and its standard errors are
    those of 200 repeated fits with new noise (an independent estimate) to 20 %."""
    rng = np.random.default_rng(11)
    clean = lamb_oseen(X, 2.0, 0.3)
    sigma = 0.02 * np.abs(clean).max()
    fits = [lamb_oseen_core(X, clean + sigma * rng.standard_normal(X.size)) for _ in range(200)]
    assert all(f.found and f.reason is None for f in fits)
    om = np.array([f.Omega for f in fits])
    c = np.array([f.c for f in fits])
    assert np.mean(om) == pytest.approx(2.0, rel=0.005)
    assert np.mean(c) == pytest.approx(0.3, rel=0.005)
    assert np.median([f.Omega_stderr for f in fits]) == pytest.approx(np.std(om), rel=0.2)
    assert np.median([f.c_stderr for f in fits]) == pytest.approx(np.std(c), rel=0.2)
    assert fits[0].x_max == pytest.approx(0.9) and fits[0].x_min == pytest.approx(0.01)


def test_solid_body_rotation_has_no_core():
    """V = 0.4 x with noise: the optimiser's c runs off beyond the data, and the fit is null."""
    rng = np.random.default_rng(3)
    f = lamb_oseen_core(X, 0.4 * X + 0.005 * rng.standard_normal(X.size))
    assert not f.found and f.Omega is None and f.c is None and f.rms is None
    assert f.c_fit > 0.9 and f.short == "no core in the range"
    assert f.reason.startswith("no core within the fitted range")
    # a core just wider than the range: its peak (1.12 c) lies outside the data as well
    g = lamb_oseen_core(X, lamb_oseen(X, 1.0, 1.0))
    assert not g.found and g.c_fit == pytest.approx(1.0, rel=1e-6)


def test_core_narrower_than_the_first_point_is_not_resolved():
    """c = 0.02 R sampled every 0.1 R: only the 1/x tail is seen."""
    x = np.linspace(-0.9, 0.9, 19)
    f = lamb_oseen_core(x, lamb_oseen(x, 20.0, 0.02))
    assert not f.found and f.short in ("core not resolved", "parameters not determined")


def test_noise_alone_has_undetermined_parameters():
    rng = np.random.default_rng(8)
    f = lamb_oseen_core(X, 0.05 * rng.standard_normal(X.size))
    assert not f.found and f.reason is not None


def test_review_nulls_coreless_fits_of_an_old_summary():
    prof = {"z1": (X, 0 * X, lamb_oseen(X, 2.0, 0.3)), "z5": (X, 0 * X, 0.3 * X)}
    old = {"lamb_oseen": {"z1": {"Omega": 2.0, "c": 0.3, "rms": 0.0},
                          "z5": {"Omega": 0.3, "c": 899.0, "rms": 0.0}, "z3": None},
           "better_fit": {"z1": "lamb_oseen", "z5": "lamb_oseen", "z3": None}, "notes": {}}
    new = review_summary(old, prof, r_max=0.9)
    assert new["lamb_oseen"]["z1"] == old["lamb_oseen"]["z1"]  # numbers kept as they were
    assert new["lamb_oseen"]["z5"] is None and new["better_fit"]["z5"] == "solid_body"
    assert "no core" in new["notes"]["lamb_oseen_z5"]
    assert old["lamb_oseen"]["z5"]["c"] == 899.0 and not old["notes"]  # input untouched


def test_the_choice_of_model_is_the_same_with_the_core_fit_passed_in():
    from analysis import corefit, measures

    x = np.linspace(-0.8, 0.8, 81)
    for v in (measures.lamb_oseen(x, 1.3, 0.25), 0.7 * x):  # a core, then solid-body rotation
        core = corefit.lamb_oseen_core(x, v, r_max=0.6)
        own = measures.better_fit(x, v, r_max=0.6)
        passed = measures.better_fit(x, v, r_max=0.6,
                                     lamb_oseen_fit=(core.Omega_fit, core.c_fit, core.rms_fit))
        assert passed == own


def test_axis_over_max_is_the_axis_value_over_the_peak():
    from analysis import measures

    x = np.linspace(-1, 1, 41)
    vz = 1.0 - 0.4 * np.exp(-(x / 0.2) ** 2)  # a 40 % deficit on the axis
    assert measures.axis_over_max(x + 0.01, vz) == pytest.approx(0.6 / vz.max(), rel=1e-12)

"""Resolved and modelled energy, Pope's M, the test-filter estimate and a -5/3 spectrum."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.resolution import (
    TEST_FILTER_FACTOR,
    monitor_turbulence,
    pope_m,
    resolution_stats,
    resolved_k,
    subgrid_k,
)


def test_resolved_k_in_both_tensor_orders():
    rng = np.random.default_rng(1)
    u = rng.standard_normal((5000, 3)) * [1.0, 2.0, 0.5]
    r = np.cov(u.T, bias=True)
    vtk = np.array([[r[0, 0], r[1, 1], r[2, 2], r[0, 1], r[1, 2], r[0, 2]]])
    foam = np.array([[r[0, 0], r[0, 1], r[0, 2], r[1, 1], r[1, 2], r[2, 2]]])
    want = 0.5 * np.mean(np.sum((u - u.mean(axis=0)) ** 2, axis=1))
    assert resolved_k(vtk)[0] == pytest.approx(want, rel=1e-12)
    assert resolved_k(foam, order="foam")[0] == pytest.approx(want, rel=1e-12)


def test_pope_m_and_the_volume_above_the_limit():
    k_res = np.array([1.0, 1.0, 3.0, 0.0, 0.0])
    k_sgs = np.array([0.0, 1.0, 1.0, 2.0, 0.0])  # M = 0, 1/2, 1/4, 1, undefined
    m = pope_m(k_res, k_sgs)
    np.testing.assert_allclose(m[:4], [0.0, 0.5, 0.25, 1.0])
    assert np.isnan(m[4])
    vol = np.array([1.0, 2.0, 3.0, 4.0, 10.0])
    st = resolution_stats(k_res, k_sgs, vol, "kMean")
    assert st.volume_fraction_M_above == pytest.approx((2 + 3 + 4) / 10)  # of the 10 with M
    assert st.M_volume_mean == pytest.approx((0 + 1 + 0.75 + 4) / 10)
    assert st.M_max == 1.0 and st.k_res_volume_mean == pytest.approx((1 + 2 + 9) / 20)
    assert subgrid_k([1.0], "OEM")[0] == 1.0
    assert subgrid_k([1.0], "MSM")[0] == pytest.approx(1.0 / (2 ** (2 / 3) - 1))


def test_test_filter_estimate_on_a_kolmogorov_field():
    """A periodic 1-D field with E(kappa) ~ kappa^(-5/3) from kappa = 1 to 2^14, random
    phases: grid filter (sharp) at kappa_c = 256, test filter at kappa_c / 2. The energy
    between the filters times TEST_FILTER_FACTOR estimates the energy beyond kappa_c, short
    only by the field's upper end (1 - 64^(-2/3) = 0.94 of the infinite inertial range)."""
    n = 2**15
    kap = np.arange(n // 2 + 1)
    amp = np.zeros(kap.size)
    amp[1:] = kap[1:] ** (-5 / 6)  # |u_k|^2 ~ E(kappa)
    rng = np.random.default_rng(2)
    uk = amp * np.exp(2j * np.pi * rng.random(kap.size))
    kc = 256

    def energy(mask):
        return float(np.sum(np.abs(uk[mask]) ** 2))

    k_sgs = energy(kap > kc)
    k_t = energy((kap > kc // 2) & (kap <= kc))
    upper = 1 - (kap[-1] / kc) ** (-2 / 3)
    assert TEST_FILTER_FACTOR * k_t * upper == pytest.approx(k_sgs, rel=0.02)


def test_monitor_intensity_and_minus_five_thirds_slope():
    n, dt = 2**15, 0.01
    rng = np.random.default_rng(3)
    f = np.fft.rfftfreq(n, dt)
    amp = np.zeros(f.size)
    amp[1:] = f[1:] ** (-5 / 6)
    comps = [np.fft.irfft(amp * np.exp(2j * np.pi * rng.random(f.size)), n) for _ in range(3)]
    fl = np.column_stack(comps)
    fl *= 0.1 / fl.std(axis=0)  # rms 0.1 per component
    U = fl + [2.0, 0.0, 0.0]
    t = dt * np.arange(n)
    mt = monitor_turbulence(t, U)
    assert mt.k == pytest.approx(1.5 * 0.01, rel=1e-9)
    assert mt.intensity == pytest.approx(0.1 / 2.0, rel=1e-3)
    assert mt.slope == pytest.approx(-5 / 3, abs=0.05)
    short = monitor_turbulence(t[:20], U[:20])
    assert short.slope is None and "64" in short.reason

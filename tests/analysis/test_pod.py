"""Snapshot POD of a field built from known modes."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.pod import snapshot_pod


def test_two_known_modes_are_recovered():
    rng = np.random.default_rng(4)
    f = 500
    area = rng.uniform(0.5, 1.5, f)  # unequal faces: the inner product must weigh them
    # two modes orthonormal in sum_j A_j phi . phi (Gram-Schmidt on random fields)
    raw = rng.standard_normal((2, f, 3))

    def dot(p, q):
        return float(np.sum(area[:, None] * p * q))

    phi1 = raw[0] / np.sqrt(dot(raw[0], raw[0]))
    phi2 = raw[1] - dot(raw[1], phi1) * phi1
    phi2 /= np.sqrt(dot(phi2, phi2))
    t = np.linspace(0, 10, 400, endpoint=False)  # ten periods of each coefficient
    a1, a2 = 3.0 * np.cos(2 * np.pi * t), 1.0 * np.sin(2 * np.pi * t)
    mean = rng.standard_normal((f, 3))
    U = mean + a1[:, None, None] * phi1 + a2[:, None, None] * phi2
    pod = snapshot_pod(U, area, n_modes=4)
    # energies <a^2> = 4.5 and 0.5: shares 0.9 and 0.1, nothing else
    np.testing.assert_allclose(pod.energy[:2], [4.5, 0.5], rtol=1e-10)
    np.testing.assert_allclose(pod.energy_fraction, [0.9, 0.1, 0.0, 0.0], atol=1e-12)
    for k, (phi, a) in enumerate(((phi1, a1), (phi2, a2))):
        sign = np.sign(dot(pod.modes[k], phi))
        assert abs(dot(pod.modes[k], phi)) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(sign * pod.coefficients[:, k], a, atol=1e-10)
    assert pod.summary(3) == {"energy_fraction": pytest.approx([0.9, 0.1, 0.0], abs=1e-12),
                              "samples": 400, "modes_kept": 3}

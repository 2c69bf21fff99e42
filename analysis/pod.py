"""Snapshot proper orthogonal decomposition of a plane's velocity in time.

The fluctuations u'(x, t_i) = u - <u>_t of N samples of the three components on a plane's
faces are decomposed by the method of snapshots (Sirovich 1987, Q. Appl. Math. 45, 561),
here as the singular value decomposition of the area-weighted snapshot matrix
X_ij = u'_j(t_i) sqrt(A_j): u'(x, t) = sum_k a_k(t) phi_k(x) with the modes orthonormal in
the area-weighted inner product (sum_j A_j phi_k . phi_l = delta_kl), the time coefficients
a_k = U_k s_k uncorrelated, and the energy of mode k, <a_k^2>_t = s_k^2 / N, its share of
the resolved fluctuation energy on the plane. A pair of modes of nearly equal energy whose
coefficients are a quarter period apart is a travelling (rotating) structure, such as a
precessing vortex core (Holmes, Lumley & Berkooz 1996, Turbulence, Coherent Structures,
Dynamical Systems and Symmetry, ch. 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class POD:
    energy_fraction: np.ndarray  # (K,) share of the fluctuation energy per mode, descending
    energy: np.ndarray  # (K,) <a_k^2>_t in V_b^2 times area (R^2)
    modes: np.ndarray  # (K, F, 3) orthonormal with the face areas
    coefficients: np.ndarray  # (N, K) a_k(t)

    def summary(self, n: int = 10) -> dict:
        k = min(n, self.energy_fraction.size)
        return {"energy_fraction": [float(x) for x in self.energy_fraction[:k]],
                "samples": int(self.coefficients.shape[0]), "modes_kept": k}


def snapshot_pod(U: ArrayLike, area: ArrayLike, n_modes: int = 10) -> POD:
    """POD of samples U (N, F, 3) on faces of ``area`` (F,), the first ``n_modes`` modes."""
    u = np.asarray(U, dtype=float)
    a = np.asarray(area, dtype=float)
    n, f = u.shape[0], u.shape[1]
    if n < 2:
        raise ValueError(f"{n} sample(s): POD needs at least 2")
    fluct = u - u.mean(axis=0)
    w = np.sqrt(a)[None, :, None]
    x = (fluct * w).reshape(n, -1)
    left, s, right = np.linalg.svd(x, full_matrices=False)
    k = min(n_modes, s.size)
    lam = s**2 / n
    total = float(lam.sum())
    modes = (right[:k].reshape(k, f, 3)) / np.sqrt(a)[None, :, None]
    return POD(lam[:k] / total if total > 0 else np.zeros(k), lam[:k], modes,
               left[:, :k] * s[:k])

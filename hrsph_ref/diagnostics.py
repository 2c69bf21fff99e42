"""Measures of a particle state: conserved quantities, energy, enstrophy, errors, orders."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import operators as op

Array = NDArray[np.float64]


def kinetic_energy(m: Array, u: Array) -> float:
    """Total kinetic energy sum_p m_p |u_p|^2 / 2."""
    return float(0.5 * np.einsum("p,ip,ip->", m, u, u))


def momentum(m: Array, u: Array) -> Array:
    """Total momentum sum_p m_p u_p, shape (d,)."""
    return u @ m


def max_speed(u: Array) -> float:
    """Largest particle speed |u_p|."""
    return float(np.sqrt(np.einsum("ip,ip->p", u, u).max()))


def enstrophy_mean(u_mesh: Array, h: float) -> float:
    """Volume mean of |omega|^2 / 2 on the mesh, omega from central differences."""
    w = op.vorticity(u_mesh, h)
    w2 = w * w if u_mesh.shape[0] == 2 else (w * w).sum(axis=0)  # 2-D vorticity is a scalar
    return float(0.5 * np.mean(w2))


def dissipation_rate(t: ArrayLike, e: ArrayLike) -> Array:
    """-dE/dt from a sampled series: second-order differences on the (uneven) samples."""
    t, e = np.asarray(t, dtype=float), np.asarray(e, dtype=float)
    if t.size < 3:
        return np.full_like(e, np.nan)
    return -np.gradient(e, t, edge_order=2)


def observed_order(h: ArrayLike, err: ArrayLike) -> Array:
    """Orders log(e_i / e_{i+1}) / log(h_i / h_{i+1}) between successive resolutions."""
    h, err = np.asarray(h, dtype=float), np.asarray(err, dtype=float)
    return np.log(err[:-1] / err[1:]) / np.log(h[:-1] / h[1:])


def fitted_order(h: ArrayLike, err: ArrayLike) -> float:
    """Least-squares slope of log(err) against log(h)."""
    return float(np.polyfit(np.log(np.asarray(h, float)), np.log(np.asarray(err, float)), 1)[0])

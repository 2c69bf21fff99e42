"""Particle-to-mesh, mesh-to-particle and remeshing on a periodic uniform mesh.

Conventions: positions ``x`` have shape (d, N) in physical units; mesh node ``(i, j, k)`` sits
at ``(i h, j h, k h)``; the domain is periodic, so positions may lie outside [0, L) and node
indices wrap. Particle quantities ``q`` have shape (nq, N) and mesh fields (nq, *shape).

Two implementations of the same arithmetic: a NumPy reference (short and readable) and numba
loops (the hot path, several times faster; see benchmarks/hrsph_speed_error.py). Tests check
one against the other.
"""

from __future__ import annotations

import itertools

import numba
import numpy as np
from numpy.typing import NDArray

from .filters import high_order_filter
from .kernels import KERNELS, get_kernel, stencil

Array = NDArray[np.float64]
BACKENDS = ("numba", "numpy")


def check_backend(backend: str) -> str:
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r} is not known; allowed: {', '.join(BACKENDS)}")
    return backend


# ----------------------------------------------------------------------------- NumPy reference


def _stencils(x: Array, h: float, shape: tuple[int, ...], kernel: str):
    """Per axis: wrapped node indices (support, N) and weights (support, N)."""
    out = []
    for a, n in enumerate(shape):
        base, w = stencil(x[a] / h, kernel)
        idx = (base[None, :] + np.arange(w.shape[0])[:, None]) % n
        out.append((idx, w))
    return out


def p2m_numpy(x: Array, q: Array, shape: tuple[int, ...], h: float, kernel: str = "m4") -> Array:
    """Mesh fields sum_p q_p W(x_m - x_p): one bincount per stencil offset."""
    q = np.atleast_2d(q)
    st = _stencils(x, h, shape, kernel)
    size = int(np.prod(shape))
    out = np.zeros((q.shape[0], size))
    support = st[0][0].shape[0]
    for offs in itertools.product(range(support), repeat=len(shape)):
        flat = np.ravel_multi_index(tuple(st[a][0][o] for a, o in enumerate(offs)), shape)
        w = np.prod([st[a][1][o] for a, o in enumerate(offs)], axis=0)
        for k in range(q.shape[0]):
            out[k] += np.bincount(flat, weights=w * q[k], minlength=size)
    return out.reshape((q.shape[0], *shape))


def m2p_numpy(x: Array, f: Array, h: float, kernel: str = "m4") -> Array:
    """Particle values sum_m f(x_m) W(x_m - x_p), for fields f of shape (nf, *shape)."""
    shape = f.shape[1:]
    st = _stencils(x, h, shape, kernel)
    flat_f = f.reshape(f.shape[0], -1)
    out = np.zeros((f.shape[0], x.shape[1]))
    support = st[0][0].shape[0]
    for offs in itertools.product(range(support), repeat=len(shape)):
        flat = np.ravel_multi_index(tuple(st[a][0][o] for a, o in enumerate(offs)), shape)
        w = np.prod([st[a][1][o] for a, o in enumerate(offs)], axis=0)
        out += w * flat_f[:, flat]
    return out


# ----------------------------------------------------------------------------- numba hot path


@numba.njit(cache=True, inline="always")
def _m6_inner(s: float) -> float:
    return -(s - 1.0) * ((((25.0 * s - 38.0) * s - 3.0) * s + 12.0) * s + 12.0) / 12.0


@numba.njit(cache=True, inline="always")
def _m6_middle(s: float) -> float:
    return (s - 1.0) * (s - 2.0) * (((25.0 * s - 114.0) * s + 153.0) * s - 48.0) / 24.0


@numba.njit(cache=True, inline="always")
def _m6_outer(s: float) -> float:
    return -(s - 2.0) * (s - 3.0) ** 3 * (5.0 * s - 8.0) / 24.0


@numba.njit(cache=True, inline="always")
def _weights(xi: float, kid: int, w: np.ndarray) -> int:
    """Fill w with the stencil weights of position xi (units of h); return the first node.
    kid: the kernel's Kernel.index, 0 M'4, 1 Lambda_2, 2 M'6 (the closed forms of
    kernels.stencil)."""
    if kid == 2:
        fl = np.floor(xi)
        f = xi - fl
        w[0] = _m6_outer(f + 2.0)
        w[1] = _m6_middle(f + 1.0)
        w[2] = _m6_inner(f)
        w[3] = _m6_inner(1.0 - f)
        w[4] = _m6_middle(2.0 - f)
        w[5] = _m6_outer(3.0 - f)
        return int(fl) - 2
    if kid == 0:
        fl = np.floor(xi)
        f = xi - fl
        g = 1.0 - f
        w[0] = -0.5 * f * g * g
        w[1] = 1.0 - 2.5 * f * f + 1.5 * f * f * f
        w[2] = 1.0 - 2.5 * g * g + 1.5 * g * g * g
        w[3] = -0.5 * f * f * g
        return int(fl) - 1
    near = np.floor(xi + 0.5)
    e = xi - near
    w[0] = 0.5 * e * (e - 1.0)
    w[1] = 1.0 - e * e
    w[2] = 0.5 * e * (e + 1.0)
    return int(near) - 1


@numba.njit(cache=True, inline="always")
def _wrap(i: int, n: int) -> int:
    """Periodic index for |i| < 2n without the cost of a modulo."""
    if i < 0:
        return i + n
    if i >= n:
        return i - n
    return i


@numba.njit(cache=True, inline="always")
def _stencil_axis(xi: float, kid: int, sup: int, n: int, w: np.ndarray, idx: np.ndarray):
    base = _weights(xi, kid, w)
    if base < -n or base + sup > 2 * n:  # far outside the box: fall back to a modulo
        base = base % n
    for a in range(sup):
        idx[a] = _wrap(base + a, n)


@numba.njit(cache=True, inline="always")
def _p2m_2d(x, q, out, inv_h, kid, sup, lo, hi):
    nq = q.shape[0]
    nx, ny = out.shape[1], out.shape[2]
    wx = np.empty(6)
    wy = np.empty(6)
    ix = np.empty(6, dtype=np.int64)
    iy = np.empty(6, dtype=np.int64)
    for p in range(lo, hi):
        _stencil_axis(x[0, p] * inv_h, kid, sup, nx, wx, ix)
        _stencil_axis(x[1, p] * inv_h, kid, sup, ny, wy, iy)
        for a in range(sup):
            i = ix[a]
            for k in range(nq):
                wa = wx[a] * q[k, p]
                for b in range(sup):
                    out[k, i, iy[b]] += wa * wy[b]


# The 3-D scatter writes a padded node-major mesh, mesh[i, j, k, field], with PAD ghost
# layers at the high end of every axis: a stencil's first node is wrapped into the box and the
# stencil then never wraps, so each of its (i, j) rows is sup * nq contiguous numbers that
# LLVM vectorises. With nq a compile-time constant (the specialised entry points) this is
# 1.2-1.4 times faster than wrapped per-node indices (96^3 and 128^3). _fold_3d adds the
# ghosts back. (The gather gained nothing from the same layout: it stays field-major.)
PAD = 5  # the widest stencil's (M'6) nodes beyond the first


@numba.njit(cache=True, inline="always")
def _first_node(xi: float, kid: int, n: int, w: np.ndarray) -> int:
    base = _weights(xi, kid, w)
    if base < 0 or base >= n:
        base = base % n
    return base


@numba.njit(cache=True, inline="always")
def _p2m_3d(x, q, out, inv_h, kid, sup, nq, lo, hi):
    """Scatter particles lo..hi into the padded node-major mesh out (n+PAD, ..., nq)."""
    nx, ny, nz = out.shape[0] - PAD, out.shape[1] - PAD, out.shape[2] - PAD
    flat = out.reshape(-1)
    sy, sz = ny + PAD, (nz + PAD) * nq
    row_len = sup * nq
    wx = np.empty(6)
    wy = np.empty(6)
    wz = np.empty(6)
    wq = np.empty(row_len)  # w_z[c] q_k[p], in the row's order
    for p in range(lo, hi):
        bx = _first_node(x[0, p] * inv_h, kid, nx, wx)
        by = _first_node(x[1, p] * inv_h, kid, ny, wy)
        bz = _first_node(x[2, p] * inv_h, kid, nz, wz)
        for c in range(sup):
            for k in range(nq):
                wq[c * nq + k] = wz[c] * q[k, p]
        for a in range(sup):
            for b in range(sup):
                wab = wx[a] * wy[b]
                off = ((bx + a) * sy + by + b) * sz + bz * nq
                for s in range(row_len):
                    flat[off + s] += wab * wq[s]


@numba.njit(cache=True, inline="always")
def _p2m_3d_nq(x, q, out, inv_h, kid, sup, lo, hi):
    """_p2m_3d with nq = 4 (mass and impulse, the hot path) compiled in as a constant, which
    lets LLVM unroll the rows; other field counts take the generic branch."""
    if q.shape[0] == 4:
        _p2m_3d(x, q, out, inv_h, kid, sup, 4, lo, hi)
    else:
        _p2m_3d(x, q, out, inv_h, kid, sup, q.shape[0], lo, hi)


@numba.njit(cache=True, inline="always")
def _m2p_2d(x, f, out, inv_h, kid, sup, lo, hi):
    nf = f.shape[0]
    nx, ny = f.shape[1], f.shape[2]
    wx = np.empty(6)
    wy = np.empty(6)
    ix = np.empty(6, dtype=np.int64)
    iy = np.empty(6, dtype=np.int64)
    for p in range(lo, hi):
        _stencil_axis(x[0, p] * inv_h, kid, sup, nx, wx, ix)
        _stencil_axis(x[1, p] * inv_h, kid, sup, ny, wy, iy)
        for k in range(nf):
            acc = 0.0
            for a in range(sup):
                i = ix[a]
                row = 0.0
                for b in range(sup):
                    row += wy[b] * f[k, i, iy[b]]
                acc += wx[a] * row
            out[k, p] = acc


@numba.njit(cache=True, inline="always")
def _m2p_3d(x, f, out, inv_h, kid, sup, lo, hi):
    nf = f.shape[0]
    nx, ny, nz = f.shape[1], f.shape[2], f.shape[3]
    wx = np.empty(6)
    wy = np.empty(6)
    wz = np.empty(6)
    ix = np.empty(6, dtype=np.int64)
    iy = np.empty(6, dtype=np.int64)
    iz = np.empty(6, dtype=np.int64)
    for p in range(lo, hi):
        _stencil_axis(x[0, p] * inv_h, kid, sup, nx, wx, ix)
        _stencil_axis(x[1, p] * inv_h, kid, sup, ny, wy, iy)
        _stencil_axis(x[2, p] * inv_h, kid, sup, nz, wz, iz)
        for k in range(nf):
            acc = 0.0
            for a in range(sup):
                i = ix[a]
                for b in range(sup):
                    j = iy[b]
                    row = 0.0
                    for c in range(sup):
                        row += wz[c] * f[k, i, j, iz[c]]
                    acc += wx[a] * wy[b] * row
            out[k, p] = acc


@numba.njit(cache=True, parallel=True)
def _fold_3d(priv, out):
    """out[field, i, j, k] = the sum over threads and over the ghosts that are node (i, j, k)
    of the private padded meshes priv (nt, n+PAD, ..., nq). Parallel over output planes."""
    nt = priv.shape[0]
    nq, nx, ny, nz = out.shape
    for i0 in numba.prange(nx):
        i = np.int64(i0)  # (prange's index is unsigned: mixed with int64 it becomes float)
        for src in (i, i + nx):
            if src >= nx + PAD:
                continue
            for j in range(ny + PAD):
                jj = j if j < ny else j - ny
                for k in range(nz + PAD):
                    kk = k if k < nz else k - nz
                    for c in range(nq):
                        acc = 0.0
                        for t in range(nt):
                            acc += priv[t, src, j, k, c]
                        out[c, i, jj, kk] += acc


# The kernels' index (_ID) and support (_N) as compile-time constants of the loops below (numba
# freezes a global's value when it compiles, and its cache is keyed on this file only: a
# change to kernels.KERNELS needs this file touched to recompile).
_ID_M4, _N_M4 = KERNELS["m4"].index, KERNELS["m4"].support
_ID_LAMBDA2, _N_LAMBDA2 = KERNELS["lambda2"].index, KERNELS["lambda2"].support
_ID_M6, _N_M6 = KERNELS["m6"].index, KERNELS["m6"].support


# Specialised entry points: with the kernel and its support known at compile time, LLVM
# unrolls the stencil loops, which makes the scatter about 1.6 times faster.
@numba.njit(cache=True)
def _p2m_2d_m4(x, q, out, inv_h):
    _p2m_2d(x, q, out, inv_h, _ID_M4, _N_M4, 0, x.shape[1])


@numba.njit(cache=True)
def _p2m_2d_lambda2(x, q, out, inv_h):
    _p2m_2d(x, q, out, inv_h, _ID_LAMBDA2, _N_LAMBDA2, 0, x.shape[1])


@numba.njit(cache=True)
def _p2m_2d_m6(x, q, out, inv_h):
    _p2m_2d(x, q, out, inv_h, _ID_M6, _N_M6, 0, x.shape[1])


@numba.njit(cache=True)
def _p2m_3d_m4(x, q, out, inv_h):
    _p2m_3d_nq(x, q, out, inv_h, _ID_M4, _N_M4, 0, x.shape[1])


@numba.njit(cache=True)
def _p2m_3d_lambda2(x, q, out, inv_h):
    _p2m_3d_nq(x, q, out, inv_h, _ID_LAMBDA2, _N_LAMBDA2, 0, x.shape[1])


@numba.njit(cache=True)
def _p2m_3d_m6(x, q, out, inv_h):
    _p2m_3d_nq(x, q, out, inv_h, _ID_M6, _N_M6, 0, x.shape[1])


@numba.njit(cache=True)
def _m2p_2d_m4(x, f, out, inv_h):
    _m2p_2d(x, f, out, inv_h, _ID_M4, _N_M4, 0, x.shape[1])


@numba.njit(cache=True)
def _m2p_2d_lambda2(x, f, out, inv_h):
    _m2p_2d(x, f, out, inv_h, _ID_LAMBDA2, _N_LAMBDA2, 0, x.shape[1])


@numba.njit(cache=True)
def _m2p_2d_m6(x, f, out, inv_h):
    _m2p_2d(x, f, out, inv_h, _ID_M6, _N_M6, 0, x.shape[1])


@numba.njit(cache=True)
def _m2p_3d_m4(x, f, out, inv_h):
    _m2p_3d(x, f, out, inv_h, _ID_M4, _N_M4, 0, x.shape[1])


@numba.njit(cache=True)
def _m2p_3d_lambda2(x, f, out, inv_h):
    _m2p_3d(x, f, out, inv_h, _ID_LAMBDA2, _N_LAMBDA2, 0, x.shape[1])


@numba.njit(cache=True)
def _m2p_3d_m6(x, f, out, inv_h):
    _m2p_3d(x, f, out, inv_h, _ID_M6, _N_M6, 0, x.shape[1])


# Parallel entry points: one contiguous range of particles per thread. The scatter writes into
# a private mesh per thread (no two threads write one node), summed after.
@numba.njit(cache=True, parallel=True)
def _p2m_2d_m4_par(x, q, priv, inv_h):
    nt, n = priv.shape[0], x.shape[1]
    for t in numba.prange(nt):
        _p2m_2d(x, q, priv[t], inv_h, _ID_M4, _N_M4, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _p2m_2d_lambda2_par(x, q, priv, inv_h):
    nt, n = priv.shape[0], x.shape[1]
    for t in numba.prange(nt):
        _p2m_2d(x, q, priv[t], inv_h, _ID_LAMBDA2, _N_LAMBDA2, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _p2m_2d_m6_par(x, q, priv, inv_h):
    nt, n = priv.shape[0], x.shape[1]
    for t in numba.prange(nt):
        _p2m_2d(x, q, priv[t], inv_h, _ID_M6, _N_M6, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _p2m_3d_m4_par(x, q, priv, inv_h):
    nt, n = priv.shape[0], x.shape[1]
    for t in numba.prange(nt):
        _p2m_3d_nq(x, q, priv[t], inv_h, _ID_M4, _N_M4, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _p2m_3d_lambda2_par(x, q, priv, inv_h):
    nt, n = priv.shape[0], x.shape[1]
    for t in numba.prange(nt):
        _p2m_3d_nq(x, q, priv[t], inv_h, _ID_LAMBDA2, _N_LAMBDA2, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _p2m_3d_m6_par(x, q, priv, inv_h):
    nt, n = priv.shape[0], x.shape[1]
    for t in numba.prange(nt):
        _p2m_3d_nq(x, q, priv[t], inv_h, _ID_M6, _N_M6, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _m2p_2d_m4_par(x, f, out, inv_h, nt):
    n = x.shape[1]
    for t in numba.prange(nt):
        _m2p_2d(x, f, out, inv_h, _ID_M4, _N_M4, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _m2p_2d_lambda2_par(x, f, out, inv_h, nt):
    n = x.shape[1]
    for t in numba.prange(nt):
        _m2p_2d(x, f, out, inv_h, _ID_LAMBDA2, _N_LAMBDA2, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _m2p_2d_m6_par(x, f, out, inv_h, nt):
    n = x.shape[1]
    for t in numba.prange(nt):
        _m2p_2d(x, f, out, inv_h, _ID_M6, _N_M6, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _m2p_3d_m4_par(x, f, out, inv_h, nt):
    n = x.shape[1]
    for t in numba.prange(nt):
        _m2p_3d(x, f, out, inv_h, _ID_M4, _N_M4, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _m2p_3d_lambda2_par(x, f, out, inv_h, nt):
    n = x.shape[1]
    for t in numba.prange(nt):
        _m2p_3d(x, f, out, inv_h, _ID_LAMBDA2, _N_LAMBDA2, t * n // nt, (t + 1) * n // nt)


@numba.njit(cache=True, parallel=True)
def _m2p_3d_m6_par(x, f, out, inv_h, nt):
    n = x.shape[1]
    for t in numba.prange(nt):
        _m2p_3d(x, f, out, inv_h, _ID_M6, _N_M6, t * n // nt, (t + 1) * n // nt)


_FNS = {(op, d, k): (globals()[f"_{op}_{d}d_{k}"], globals()[f"_{op}_{d}d_{k}_par"])
        for op in ("p2m", "m2p") for d in (2, 3) for k in KERNELS}
# below this many particles the threads' start-up and the private meshes cost more than
# they save
PARALLEL_MIN_PARTICLES = 20_000


def kernel_threads(n_particles: int) -> int:
    return numba.get_num_threads() if n_particles >= PARALLEL_MIN_PARTICLES else 1


def p2m_numba(x: Array, q: Array, shape: tuple[int, ...], h: float, kernel: str = "m4") -> Array:
    q = np.ascontiguousarray(np.atleast_2d(q), dtype=np.float64)
    x = np.ascontiguousarray(x, dtype=np.float64)
    get_kernel(kernel)
    fns = _FNS.get(("p2m", len(shape), kernel))
    if fns is None:
        return p2m_numpy(x, q, shape, h, kernel)  # 1-D and 4-D are for tests only
    nt = kernel_threads(x.shape[1])
    if len(shape) == 3:
        # memory nt x mesh: fine on a few cores, a limit on many
        priv = np.zeros((nt, *(n + PAD for n in shape), q.shape[0]))
        if nt == 1:
            fns[0](x, q, priv[0], 1.0 / h)
        else:
            fns[1](x, q, priv, 1.0 / h)
        out = np.zeros((q.shape[0], *shape))
        _fold_3d(priv, out)
        return out
    if nt == 1:
        out = np.zeros((q.shape[0], *shape))
        fns[0](x, q, out, 1.0 / h)
        return out
    priv = np.zeros((nt, q.shape[0], *shape))
    fns[1](x, q, priv, 1.0 / h)
    return priv.sum(axis=0)


def m2p_numba(x: Array, f: Array, h: float, kernel: str = "m4") -> Array:
    x = np.ascontiguousarray(x, dtype=np.float64)
    f = np.ascontiguousarray(f, dtype=np.float64)
    get_kernel(kernel)
    fns = _FNS.get(("m2p", f.ndim - 1, kernel))
    if fns is None:
        return m2p_numpy(x, f, h, kernel)
    out = np.empty((f.shape[0], x.shape[1]))
    nt = kernel_threads(x.shape[1])
    if nt == 1:
        fns[0](x, f, out, 1.0 / h)
    else:
        fns[1](x, f, out, 1.0 / h, nt)
    return out


# ----------------------------------------------------------------------------- dispatch


def p2m(
    x: Array, q: Array, shape: tuple[int, ...], h: float, kernel: str = "m4", backend: str = "numba"
) -> Array:
    """Particle to mesh: field(x_m) = sum_p q_p W(x_m - x_p), shape (nq, *shape)."""
    if check_backend(backend) == "numba":
        return p2m_numba(x, q, shape, h, kernel)
    return p2m_numpy(x, q, shape, h, kernel)


def m2p(x: Array, f: Array, h: float, kernel: str = "m4", backend: str = "numba") -> Array:
    """Mesh to particle: q_p = sum_m f(x_m) W(x_m - x_p), shape (nf, N)."""
    if check_backend(backend) == "numba":
        return m2p_numba(x, f, h, kernel)
    return m2p_numpy(x, f, h, kernel)


def node_positions(shape: tuple[int, ...], h: float) -> Array:
    """Positions (d, N) of the mesh nodes, in C order of the mesh arrays."""
    grids = np.meshgrid(*[np.arange(n) * h for n in shape], indexing="ij")
    return np.stack([g.ravel() for g in grids])


def remesh(
    x: Array,
    m: Array,
    u: Array,
    shape: tuple[int, ...],
    h: float,
    backend: str = "numba",
    filter_strength: float = 0.0,
    filter_order: int = 6,
    kernel: str = "m4",
) -> tuple[Array, Array, Array]:
    """New particles at every mesh node from the M'4 (or M'6) mass and impulse of the old ones.

    Mass and momentum are conserved exactly (the kernels' zeroth and first moments). Every node gets
    a particle: in the weakly compressible flows here the mesh mass is positive everywhere.
    ``filter_strength`` > 0 filters the remeshed mass and impulse (hrsph_ref.filters: the
    odd-even mode loses that fraction; conservative). Returns (x, m, u) of the new particles.
    """
    q = np.concatenate([m[None, :], m[None, :] * u])
    mesh = p2m(x, q, shape, h, kernel, backend)
    if filter_strength > 0.0:
        # sigma / d per axis: the mode that is odd-even along every axis loses sigma.
        mesh = high_order_filter(mesh, filter_strength / len(shape), filter_order,
                                 axes=tuple(range(1, mesh.ndim)), backend=backend)
    mesh = mesh.reshape(q.shape[0], -1)
    m_new = mesh[0]
    u_new = mesh[1:] / m_new
    return node_positions(shape, h), m_new, u_new

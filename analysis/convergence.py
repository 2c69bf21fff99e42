"""Discretisation error of a measure over mesh levels: the grid convergence index (GCI) of
Celik et al. (2008), "Procedure for Estimation and Reporting of Uncertainty Due to
Discretization in CFD Applications", J. Fluids Eng. 130, 078001. Plain functions on numbers.

Levels are numbered from the finest: h_1 < h_2 < h_3, with h = (V / N)^(1/3) the
representative cell size of N cells filling the volume V, and r_21 = h_2 / h_1,
r_32 = h_3 / h_2. With e_21 = phi_2 - phi_1, e_32 = phi_3 - phi_2 and s = sign(e_32 / e_21):

    p = |ln|e_32 / e_21| + q(p)| / ln r_21,   q(p) = ln((r_21^p - s) / (r_32^p - s))

solved by fixed-point iteration from q = 0 (Celik's step 3);

    phi_ext = (r_21^p phi_1 - phi_2) / (r_21^p - 1)
    e_a = |(phi_1 - phi_2) / phi_1|,   e_ext = |(phi_ext - phi_1) / phi_ext|
    GCI_fine = 1.25 e_a / (r_21^p - 1)

What is done where the procedure does not hold (docs/convergence.md says why):
- s < 0, oscillatory convergence: Celik's p and GCI with s = -1, flagged; the GCI is at least
  the data-range estimate 3 max|phi_i - phi_j| / |phi_1| (Eca and Hoekstra 2014, J. Comput.
  Phys. 262, 104).
- p outside [0.5, 4]: the order is not credible (the levels are not in the asymptotic range);
  flagged, and the GCI is the larger of Celik's and the one with the schemes' formal order 2
  and the safety factor 3 (Roache's for an order that is not confirmed).
- a difference between two levels within the standard error of that difference (sampling):
  "not resolved by sampling", no order.
- a level without a value, two equal values, or phi_1 = 0: undefined, with the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

P_RANGE = (0.5, 4.0)
FORMAL_ORDER = 2.0  # second-order central differences in space, backward in time
FS = 1.25  # Celik's safety factor for three or more levels
FS_UNCONFIRMED = 3.0
MIN_RATIO = 1.3  # Celik: refinement ratios below this are not recommended


class ConvergenceError(ValueError):
    """Input the convergence analysis refuses; the message names the parameter."""


def cell_size(volume: float, cells: int) -> float:
    """Representative cell size h = (V / N)^(1/3)."""
    if not volume > 0:
        raise ConvergenceError(f"volume must be > 0, got {volume}")
    if not cells >= 1:
        raise ConvergenceError(f"cells must be >= 1, got {cells}")
    return (volume / cells) ** (1.0 / 3.0)


def observed_order(r21: float, r32: float, e21: float, e32: float,
                   tol: float = 1e-12, max_iter: int = 500) -> float | None:
    """Celik's observed order p by fixed-point iteration; where that does not settle (or
    starts at p = 0, as for equal differences on unequal ratios), the root of p - g(p) on
    (0, 50] by bisection. None if there is none."""
    s = math.copysign(1.0, e32 / e21)
    ratio = math.log(abs(e32 / e21))
    lr = math.log(r21)

    def g(p: float) -> float:
        return abs(ratio + math.log((r21**p - s) / (r32**p - s))) / lr

    p = abs(ratio) / lr
    if p > 1e-3:
        for _ in range(max_iter):
            try:
                nxt = g(p)
            except (ValueError, OverflowError, ZeroDivisionError):
                break
            if abs(nxt - p) <= tol * max(1.0, p):
                return nxt
            p = nxt
            if p < 1e-9:  # r^p - 1 -> 0: q is 0/0
                break
    grid = [1e-6 * 1.25**k for k in range(100) if 1e-6 * 1.25**k <= 50.0]
    f = []
    for x in grid:
        try:
            f.append(x - g(x))
        except (ValueError, OverflowError, ZeroDivisionError):
            f.append(math.nan)
    for i in range(len(grid) - 1):
        a, fa, b, fb = grid[i], f[i], grid[i + 1], f[i + 1]
        if math.isfinite(fa) and math.isfinite(fb) and fa * fb <= 0.0:
            for _ in range(200):
                m = 0.5 * (a + b)
                fm = m - g(m)
                if fa * fm <= 0.0:
                    b = m
                else:
                    a, fa = m, fm
            return 0.5 * (a + b)
    return None


def gci(phi1: float, phi2: float, r21: float, p: float, fs: float = FS) -> float:
    """GCI_fine = fs e_a / (r_21^p - 1)."""
    return fs * abs((phi1 - phi2) / phi1) / (r21**p - 1.0)


def extrapolated(phi1: float, phi2: float, r21: float, p: float) -> float:
    """Richardson's extrapolated value phi_ext^21."""
    return (r21**p * phi1 - phi2) / (r21**p - 1.0)


@dataclass(frozen=True)
class Triplet:
    """The GCI of one measure on three levels (1 finest)."""

    h: tuple[float, float, float]
    phi: tuple[float | None, float | None, float | None]
    sem: tuple[float | None, float | None, float | None]
    status: str  # monotone | oscillatory | not resolved by sampling | undefined
    reason: str | None = None  # why undefined or unresolved, or what a flag means
    flags: tuple[str, ...] = ()
    r21: float | None = None
    r32: float | None = None
    p: float | None = None  # observed order
    phi_ext: float | None = None
    e_a: float | None = None
    e_ext: float | None = None
    gci_fine: float | None = None
    sampling_rel: float | None = None  # standard error of phi_1 / |phi_1|
    notes: list[str] = field(default_factory=list)


def triplet(h: tuple[float, float, float], phi: tuple[float | None, ...],
            sem: tuple[float | None, ...] = (None, None, None),
            absent: str | None = None) -> Triplet:
    """Celik's procedure on one triplet, h ascending (finest first), with the rules of the
    module's doc where it does not hold. sem: each level's standard error (None: unknown).
    absent: what a None value means for this measure, for the reason (e.g. "no zone")."""
    h1, h2, h3 = h
    if not h1 < h2 < h3:
        raise ConvergenceError(f"cell sizes must grow from level 1 to 3, got {h}")
    r21, r32 = h2 / h1, h3 / h2
    flags = tuple(f"refinement ratio r_{k} = {r:.3g} below {MIN_RATIO}"
                  for k, r in (("21", r21), ("32", r32)) if r < MIN_RATIO)
    phi = tuple(phi)
    sem = tuple(sem)
    sampling = (sem[0] / abs(phi[0]) if sem[0] is not None and phi[0] not in (None, 0.0)
                else None)
    base = dict(h=h, phi=phi, sem=sem, r21=r21, r32=r32, flags=flags, sampling_rel=sampling)
    missing = [i + 1 for i, v in enumerate(phi) if v is None or not math.isfinite(v)]
    if missing:
        what = absent or "no value"
        return Triplet(**base, status="undefined",
                       reason=f"level {', '.join(map(str, missing))}: {what}")
    phi1, phi2, phi3 = (float(v) for v in phi)
    e21, e32 = phi2 - phi1, phi3 - phi2
    if phi1 == 0.0:
        return Triplet(**base, status="undefined",
                       reason="phi_1 = 0: relative errors undefined")
    # sampling: a difference within the standard error of that difference is not resolved
    for (a, b), e in (((0, 1), e21), ((1, 2), e32)):
        if sem[a] is not None and sem[b] is not None:
            se = math.hypot(sem[a], sem[b])
            if abs(e) <= se:
                return Triplet(**base, status="not resolved by sampling",
                               reason=f"phi_{b + 1} - phi_{a + 1} = {e:.3g} is within its "
                               f"standard error {se:.3g}")
    if e21 == 0.0 or e32 == 0.0:
        return Triplet(**base, status="undefined",
                       reason="two levels give the same value: no order")
    p = observed_order(r21, r32, e21, e32)
    if p is None:
        return Triplet(**base, status="undefined", reason="the order iteration did not settle")
    status = "oscillatory" if e32 / e21 < 0 else "monotone"
    out_of_range = not P_RANGE[0] <= p <= P_RANGE[1]
    g = gci(phi1, phi2, r21, p)
    notes = []
    if out_of_range:
        flags += (f"order p = {p:.3g} outside {P_RANGE[0]:g}-{P_RANGE[1]:g}",)
        g_formal = gci(phi1, phi2, r21, FORMAL_ORDER, FS_UNCONFIRMED)
        if g_formal > g:
            notes.append(f"GCI with the formal order {FORMAL_ORDER:g} and Fs = "
                         f"{FS_UNCONFIRMED:g}")
        g = max(g, g_formal)
    if status == "oscillatory":
        flags += ("oscillatory convergence (the differences change sign)",)
        g_range = 3.0 * (max(phi1, phi2, phi3) - min(phi1, phi2, phi3)) / abs(phi1)
        if g_range > g:
            notes.append("GCI from the data range, 3 (max - min of phi) / abs(phi_1)")
        g = max(g, g_range)
    ext = extrapolated(phi1, phi2, r21, p)
    base["flags"] = flags
    return Triplet(**base, status=status, p=p, phi_ext=ext, e_a=abs(e21 / phi1),
                   e_ext=abs((ext - phi1) / ext) if ext != 0.0 else None, gci_fine=g,
                   notes=notes)


def series(h: list[float], phi: list[float | None], sem: list[float | None] | None = None,
           absent: str | None = None) -> list[Triplet]:
    """Every triplet of consecutive levels, h ascending: the first (the three finest) is the
    one whose GCI is the result; the others show how the order changes with refinement."""
    if len(h) < 3:
        raise ConvergenceError(f"levels: need at least 3, got {len(h)}")
    sem = sem if sem is not None else [None] * len(h)
    return [triplet(tuple(h[i:i + 3]), tuple(phi[i:i + 3]), tuple(sem[i:i + 3]), absent)
            for i in range(len(h) - 2)]

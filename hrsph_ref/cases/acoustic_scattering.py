"""Acoustic pulse scattered by a rigid cylinder (Tam & Hardin, NASA
CP-3352, 1997, category 1 problem 2, as used by Liu & Vasilyev 2007).

Sound speed 1, a penalised cylinder of radius 0.5 at the origin, initial
p' = eps exp(-ln 2 ((x - 4)^2 + y^2) / 0.04), rho = 1 + p' / c^2, zero velocity. The
periodic square is [-L/2, L/2)^2 with L = ``length`` = 22 by default: the sample points at
r = 5 (theta = 90, 135, 180 degrees) lie inside and no periodic image of the pulse reaches them
before c t = 10 (the nearest image path to (-5, 0) is L - 9 = 13 long). The flow is inviscid
up to Re = 1e8 (based on c and the cylinder diameter). The problem is linear: p' / eps is
compared with the exact solution at equal c t.

Exact solution (implemented here): for the wave equation outside a rigid cylinder r > a with
dp/dr = 0 at r = a, p(r, theta, 0) = f, p_t(r, theta, 0) = 0,
    p = sum_n cos(n theta) int_0^inf cos(k t) Zt_n(k r) F_n(k) k dk,
    F_n(k) = int_a^inf f_n(s) Zt_n(k s) s ds,
    Zt_n(k r) = [J_n(k r) Y_n'(k a) - Y_n(k r) J_n'(k a)] / sqrt(J_n'(k a)^2 + Y_n'(k a)^2),
the Weber transform over the rigid-wall eigenfunctions, with the Fourier coefficients of the
Gaussian f_n(s) = e_n exp(-b (s - 4)^2) ive(n, 8 b s) (e_0 = 1, e_n = 2; b = ln 2 / 0.04;
the addition theorem exp(8 b s cos theta) = sum e_n I_n(8 b s) cos(n theta)). Integrals by
the trapezoidal rule on k <= 26 (the pulse's spectrum exp(-k^2 / 4b) is 6e-5 there) and on
|s - 4| <= 1 (the Gaussian is 3e-8 there); orders up to n with I_n / I_0 ~ 1e-6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import output
from ..geometry import cylinder_triangles, write_stl
from ..interpolation import m2p, node_positions
from ..params import Physics, check_n, check_positive
from ..penalisation import Penalty, PenaltyParams, cached_solids
from .base import Case, Snapshot

Array = np.ndarray
RADIUS = 0.5
SOURCE = 4.0
B = math.log(2.0) / 0.04
EPS = 1e-3
SAMPLE_THETA = (90.0, 135.0, 180.0)
SAMPLE_R = 5.0
U_REF = 0.1  # a nominal velocity scale: Ma = U_REF / c = 0.1 with c = 1


def gaussian(x: Array, y: Array) -> Array:
    return np.exp(-B * ((x - SOURCE) ** 2 + y**2))


def _zt(n: int, k: Array, r: Array) -> Array:
    """Zt_n(k r) for k (K,) and r (R,): (K, R), normalised so it stays finite as k -> 0."""
    from scipy import special as sp

    ka = k * RADIUS
    jp, yp = sp.jvp(n, ka), sp.yvp(n, ka)
    with np.errstate(all="ignore"):
        ratio = jp / yp  # -> 0 as k -> 0; Y_n' < 0 there
        norm = np.sqrt(1.0 + ratio**2)
        kr = k[:, None] * r[None, :]
        z = (sp.jv(n, kr) * np.sign(yp)[:, None] - sp.yv(n, kr) * (ratio * np.sign(yp))[:, None]
             ) / norm[:, None]
    # where Y_n(kr) overflows (k r << n) the true value is negligible
    return np.where(np.isfinite(z), z, 0.0)


def exact_pressure(r: Array, theta: Array, t: Array, n_max: int | None = None,
                   k_max: float = 26.0, dk: float = 0.05, b: float = B,
                   source: float = SOURCE) -> Array:
    """p' / eps at points (r, theta) (P,) and times t (T,): (T, P). ``b`` and ``source``
    (the Gaussian's exp(-b d^2) and its x) default to the benchmark's."""
    from scipy import special as sp

    r, theta, t = (np.atleast_1d(np.asarray(v, float)) for v in (r, theta, t))
    k = np.arange(1, int(k_max / dk) + 1) * dk  # the integrand vanishes at k = 0
    # The integrands are smooth and vanish at both ends, so the trapezoidal rule converges
    # spectrally: in k it is exact up to aliasing at c t +- r +- s = 2 pi / dk (126).
    half = 4.2 / math.sqrt(b)  # exp(-b half^2) = 2e-8
    s = np.linspace(max(RADIUS, source - half), source + half, 81)
    ds = s[1] - s[0]
    if n_max is None:
        # I_n(z) / I_0(z) ~ exp(-n^2 / 2z): below 1e-6 beyond n ~ sqrt(28 z), z = 8 b s
        n_max = int(math.sqrt(28.0 * 2.0 * source * b * s[-1])) + 5
    w_s = np.full(s.size, ds)
    w_s[[0, -1]] *= 0.5
    cos_kt = np.cos(np.outer(t, k))  # (T, K)
    out = np.zeros((t.size, r.size))
    for n in range(n_max + 1):
        fn = (1.0 if n == 0 else 2.0) * np.exp(-b * (s - source) ** 2) * sp.ive(
            n, 2.0 * source * b * s)
        if np.abs(fn).max() < 1e-14:
            break
        big_f = _zt(n, k, s) @ (fn * s * w_s)  # (K,)
        zr = _zt(n, k, r)  # (K, P)
        out += (cos_kt @ (zr * (big_f * k * dk)[:, None])) * np.cos(n * theta)[None, :]
    return out


def free_space_pressure(x: Array, y: Array, t: Array, k_max: float = 32.0,
                        dk: float = 0.005, b: float = B, source: float = SOURCE) -> Array:
    """The same pulse without the cylinder (independent check):
    p / eps = int_0^inf exp(-k^2 / 4b) / (2b) J_0(k d) cos(k t) k dk, d the distance to the
    source (the 2-D Hankel transform of the Gaussian)."""
    from scipy import special as sp

    d = np.hypot(np.asarray(x, float) - source, np.asarray(y, float))
    k = np.arange(1, int(k_max / dk) + 1) * dk
    g = np.exp(-k * k / (4 * b)) / (2 * b) * k * dk
    jd = sp.j0(np.outer(k, np.atleast_1d(d)))
    return np.cos(np.outer(np.atleast_1d(t), k)) @ (g[:, None] * jd)


@dataclass
class Params(PenaltyParams):
    n: int = field(default=300, metadata={"help": "particles (and mesh nodes) per side, >= 8"})
    length: float = field(default=22.0, metadata={
        "help": "side of the periodic square centred on the cylinder, >= 20 (see docstring)"})
    t_end: float = field(default=10.0, metadata={"help": "end time c t, in (0, length - 9]"})
    re: float = field(default=1e8, metadata={"help": "Reynolds number c D / nu (inviscid: large)"})
    phi: float = field(default=0.02, metadata={"help": "porosity phi of the solid, in (0, 1]"})
    alpha: float = field(default=0.05, metadata={"help": "alpha in eta = alpha phi, in (0, 1]"})
    porosity: str = field(default="on", metadata={
        "help": "porosity factor (1/phi - 1) chi in continuity: on, off"})
    cylinder: str = field(default="on", metadata={
        "help": "on; off: the free pulse, against the free-space solution (the core's own "
                "error, without the wall's)"})

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.cylinder not in ("on", "off"):
            raise ValueError(f"cylinder = {self.cylinder!r} is not known; allowed: on, off")
        check_n(self.n)
        check_positive("length", self.length, allow_none=False)
        if self.length < 20.0:
            raise ValueError(f"length = {self.length!r} is out of range: >= 20 so that the "
                             "sample points at r = 5 are inside and free of periodic images")
        check_positive("t_end", self.t_end, allow_none=False)
        if self.t_end > self.length - 9.0:
            raise ValueError(f"t_end = {self.t_end!r} is out of range: (0, length - 9 = "
                             f"{self.length - 9.0:g}] (a periodic image reaches r = 5 then)")
        check_positive("re", self.re, allow_none=False)


def physics(p: Params) -> Physics:
    # c = U_REF / Ma = 1; mu = rho0 U_REF l_ref / Re with l_ref = 10 D gives c D / nu = Re
    return Physics(dim=2, n=p.n, length=p.length, re=p.re, ma=0.1, u_ref=U_REF, l_ref=10.0)


def t_end(p: Params) -> float:
    return p.t_end


def _shift(p: Params) -> float:
    return p.length / 2.0  # mesh coordinates are [0, L): the cylinder sits at (L/2, L/2)


def triangles(p: Params) -> Array:
    return cylinder_triangles((_shift(p), _shift(p)), RADIUS, 256)


def _solids(p: Params, phys: Physics):
    return cached_solids(("acoustic",), p, phys,
                         lambda: [(triangles(p), (0.0, 0.0), "cylinder")])


def penalty(p: Params, phys: Physics) -> Penalty:
    chi, u_o, _ = _solids(p, phys)
    if p.cylinder == "off":  # no solid; the porous time-step limit stays, so dt is the same
        chi = np.zeros_like(chi)
    return Penalty.from_params(p, chi, u_o)


def initial(p: Params, phys: Physics) -> tuple[Array, Array, Array]:
    x = node_positions(phys.shape, phys.h)
    pp = EPS * gaussian(x[0] - _shift(p), x[1] - _shift(p))
    rho = phys.rho0 + pp / phys.c**2
    return x, np.zeros_like(x), rho * phys.h**2


def sample_points(p: Params) -> Array:
    th = np.radians(SAMPLE_THETA)
    return np.stack([SAMPLE_R * np.cos(th), SAMPLE_R * np.sin(th)]) + _shift(p)


def record(p: Params, phys: Physics, s: Snapshot) -> dict[str, float]:
    # p' = c^2 (rho - rho0), interpolated from the mesh at the sample points with M'4
    rho = m2p(sample_points(p), s.rho_mesh[None], phys.h, "m4", "numpy")[0]
    return {f"p_{int(th)}": float(phys.c**2 * (r - phys.rho0) / EPS)
            for th, r in zip(SAMPLE_THETA, rho, strict=True)}


_EXACT: dict[bytes, Array] = {}


def _compare(p: Params, cols: dict[str, Array]) -> tuple[Array, Array, dict[str, float]]:
    t = cols["t"]
    th = np.radians(SAMPLE_THETA)
    key = t.tobytes() + p.cylinder.encode()
    if key not in _EXACT:  # about 20 s: once for the summary and the files
        _EXACT.clear()
        if p.cylinder == "off":
            _EXACT[key] = free_space_pressure(SAMPLE_R * np.cos(th), SAMPLE_R * np.sin(th), t)
        else:
            _EXACT[key] = exact_pressure(np.full(3, SAMPLE_R), th, t)
    ex = _EXACT[key]
    out: dict[str, float] = {}
    for i, name in enumerate(SAMPLE_THETA):
        num = cols[f"p_{int(name)}"]
        # direct pulse: arrives first (d = distance to the source), the reflected later; the
        # split is at the time half-way between the two arrivals
        d_dir = math.hypot(SAMPLE_R * math.cos(th[i]) - SOURCE, SAMPLE_R * math.sin(th[i]))
        d_ref = (SOURCE - RADIUS) + (SAMPLE_R - RADIUS)
        peak = np.abs(ex[:, i]).max()
        for part, sel in (("direct", t < 0.5 * (d_dir + d_ref)),
                          ("reflected", t >= 0.5 * (d_dir + d_ref))):
            if name == 180.0 or p.cylinder == "off":  # one pulse: diffracted, or free
                part, sel = "all", np.ones_like(t, bool)
            if sel.any():
                err = np.abs(num[sel] - ex[sel, i]).max() / peak
                out[f"err_{int(name)}_{part}"] = float(err)
        out[f"peak_exact_{int(name)}"] = float(peak)
    return t, ex, out


def measures(p: Params, phys: Physics, cols: dict[str, Array]) -> dict[str, float]:
    return _compare(p, cols)[2]


def write(p: Params, phys: Physics, cols: dict[str, Array], s: Snapshot, out: Path) -> list[str]:
    from .. import figures

    t, ex, _ = _compare(p, cols)
    data = {"t": t}
    for i, th in enumerate(SAMPLE_THETA):
        data[f"p_{int(th)}"] = cols[f"p_{int(th)}"]
        data[f"exact_{int(th)}"] = ex[:, i]
    output.write_csv(out / "pressure_histories.csv", data)
    write_stl(out / "cylinder.stl", triangles(p))
    fig, axes = figures.plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for ax, th in zip(axes, SAMPLE_THETA, strict=True):
        ax.plot(t, data[f"exact_{int(th)}"], "k-", label="exact (Fourier-Bessel)")
        ax.plot(t, data[f"p_{int(th)}"], "r--", label=f"hrSPH {p.n}$^2$")
        ax.set_ylabel(f"p'/eps, theta = {th:g}")
        ax.legend(loc="upper left")
    axes[-1].set_xlabel("c t")
    fig.tight_layout()
    fig.savefig(out / "pressure_histories.png", dpi=100)
    figures.plt.close(fig)
    return ["pressure_histories.csv", "pressure_histories.png", "cylinder.stl"]


CASE = Case(
    name="acoustic-scattering",
    summary="acoustic pulse scattered by a penalised rigid cylinder (Tam & Hardin 1997, "
            "CAA workshop 2 cat. 1 pr. 2); pressure histories against the exact solution",
    params=Params,
    physics=physics,
    t_end=t_end,
    initial=initial,
    record=record,
    measures=measures,
    write=write,
    energy_rise_limit=None,
    penalty=penalty,
)

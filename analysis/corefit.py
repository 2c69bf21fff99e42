"""Whether a Lamb-Oseen fit found a vortex core, and its parameters' standard errors.

A least-squares Lamb-Oseen fit always returns numbers. On a profile that rises across the
whole fitted range (solid-body rotation) the core radius c runs off to the bound of the
optimiser (about 900 R here) and means nothing; on one that is flat or noisy, Omega and c
trade against each other. ``lamb_oseen_core`` keeps the fit only where the core is inside
the data and both parameters are determined, and otherwise says why. No I/O here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from analysis.measures import FloatArray, _fit_points, fit_lamb_oseen, lamb_oseen

# A parameter is taken as determined when its standard error is below this fraction of it:
# with a larger one the 95 % interval reaches from about zero to twice the value.
MAX_RELATIVE_STDERR = 0.5


@dataclass(frozen=True)
class CoreFit:
    """A Lamb-Oseen fit and its verdict. ``Omega``, ``c`` and ``rms`` are None when no core
    was found (``reason`` then says why); the optimiser's raw values are kept in
    ``Omega_fit``, ``c_fit`` and ``rms_fit`` for the record."""

    Omega: float | None
    c: float | None
    rms: float | None
    Omega_stderr: float | None
    c_stderr: float | None
    x_min: float  # smallest |x| > 0 of the fitted points
    x_max: float  # largest |x| of the fitted points
    Omega_fit: float
    c_fit: float
    rms_fit: float
    reason: str | None
    short: str | None  # the reason in a few words, for a table cell

    @property
    def found(self) -> bool:
        return self.reason is None


def lamb_oseen_jacobian(x: ArrayLike, Omega: float, c: float) -> FloatArray:
    """d V / d (Omega, c) of ``measures.lamb_oseen`` at the points x, shape (n, 2).

    V = Omega c^2 (1 - e) / x with e = exp(-x^2 / c^2), so dV/dOmega = V / Omega and
    dV/dc = Omega (2 c (1 - e) / x - 2 x e / c); both are odd in x and 0 at x = 0.
    """
    xs = np.asarray(x, dtype=float)
    d_omega = lamb_oseen(xs, 1.0, c)
    e = np.exp(-((xs / c) ** 2))
    safe = np.where(xs == 0.0, 1.0, xs)
    d_c = np.where(xs == 0.0, 0.0, Omega * (2.0 * c * (-np.expm1(-((xs / c) ** 2))) / safe
                                            - 2.0 * xs * e / c))
    return np.column_stack([d_omega, d_c])


def parameter_stderr(x: ArrayLike, residual: ArrayLike, Omega: float,
                     c: float) -> tuple[float, float]:
    """Standard errors of (Omega, c) from the linearised least squares: the diagonal of
    s^2 (J^T J)^-1 with s^2 = SSR / (n - 2). inf where J^T J is singular to round-off."""
    jac = lamb_oseen_jacobian(x, Omega, c)
    res = np.asarray(residual, dtype=float)
    n = res.size
    s2 = float(np.sum(res**2)) / max(n - 2, 1)
    jtj = jac.T @ jac
    if np.linalg.cond(jtj) > 1e14:
        return float("inf"), float("inf")
    cov = s2 * np.linalg.inv(jtj)
    return float(np.sqrt(max(cov[0, 0], 0.0))), float(np.sqrt(max(cov[1, 1], 0.0)))


def lamb_oseen_core(
    x: ArrayLike, Vtheta: ArrayLike, r_max: float | None = None, odd: bool = True,
    max_relative_stderr: float = MAX_RELATIVE_STDERR,
) -> CoreFit:
    """Lamb-Oseen fit (``measures.fit_lamb_oseen``) of the points with |x| <= r_max, kept
    only if it found a core: c between the smallest and the largest |x| fitted (a core
    narrower than the first point off the centre is not resolved, one wider than the data
    is solid-body rotation over the whole range), and Omega and c each with a standard
    error below ``max_relative_stderr`` of its value."""
    xs, vs = _fit_points(x, Vtheta, r_max, odd)
    omega, c, rms = fit_lamb_oseen(xs, vs, odd=True)
    ax = np.abs(xs)
    x_min = float(np.min(ax[ax > 1e-12 * ax.max()]))
    x_max = float(ax.max())
    res = lamb_oseen(xs, omega, c) - vs
    se_omega, se_c = parameter_stderr(xs, res, omega, c)
    reason = short = None
    if c > x_max:
        short = "no core in the range"
        reason = (f"no core within the fitted range: c = {c:.3g} R lies beyond |x| <= "
                  f"{x_max:.3g} R (the profile rises across the range, as in solid-body "
                  "rotation)")
    elif c < x_min:
        short = "core not resolved"
        reason = (f"core not resolved: c = {c:.3g} R lies inside the first point off the "
                  f"centre, |x| = {x_min:.3g} R")
    else:
        for name, value, se in (("Omega", omega, se_omega), ("c", c, se_c)):
            if not se < max_relative_stderr * abs(value):
                short = "parameters not determined"
                reason = (f"parameters not determined: the standard error of {name} is "
                          f"{se:.3g}, more than {max_relative_stderr:g} of {name} = {value:.3g}")
                break
    found = reason is None
    return CoreFit(
        Omega=omega if found else None, c=c if found else None, rms=rms if found else None,
        Omega_stderr=se_omega if np.isfinite(se_omega) else None,
        c_stderr=se_c if np.isfinite(se_c) else None,
        x_min=x_min, x_max=x_max, Omega_fit=omega, c_fit=c, rms_fit=rms, reason=reason,
        short=short)


def summary_entry(core: CoreFit) -> dict | None:
    """The fit as summary.json holds it under ``lamb_oseen``: None when no core was found."""
    if not core.found:
        return None
    return {"Omega": core.Omega, "c": core.c, "rms": core.rms,
            "Omega_stderr": core.Omega_stderr, "c_stderr": core.c_stderr}


def review_summary(summary: dict, profiles: dict[str, tuple], r_max: float) -> dict:
    """A summary written before the core check, with the check applied to its profiles
    (x, V_z, V_theta shifted to the centre, as the report writes them): each fit without a
    core becomes None, its reason goes into ``notes`` and the better fit becomes solid-body
    rotation (the only model left). Fits with a core keep the numbers they had."""
    out = {**summary, "lamb_oseen": dict(summary["lamb_oseen"]),
           "better_fit": dict(summary["better_fit"]), "notes": dict(summary.get("notes", {}))}
    for key, (x, _, vt) in profiles.items():
        if out["lamb_oseen"].get(key) is None:
            continue
        core = lamb_oseen_core(x, vt, r_max=r_max)
        if not core.found:
            out["lamb_oseen"][key] = None
            out["better_fit"][key] = "solid_body"
            out["notes"][f"lamb_oseen_{key}"] = core.reason
    return out

"""Figures of the flow-feature measures (analysis.features), in the style of
``analysis.figures``: a bare matplotlib Figure per PNG, returned so a test can inspect it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure

from .figures import STYLE, _colours, _save


def plot_streamline_rotation(path: str | Path, lines_by_case: Mapping[str, Sequence[np.ndarray]],
                             radii: Sequence[float], z_range: tuple[float, float]) -> Figure:
    """Unwrapped azimuth / 2 pi of each streamline (points (M, 3)) against z, one panel per
    case, one colour per seed radius; the part beyond z_range[1] is not drawn."""
    cases = list(lines_by_case)
    colour = _colours(len(radii))
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=(10.0, 3.2 * len(cases) + 0.6), layout="constrained")
        axes = np.atleast_1d(fig.subplots(len(cases), 1, sharex=True, squeeze=False)[:, 0])
        for ax, case in zip(axes, cases, strict=True):
            for k, (r0, pts) in enumerate(zip(radii, lines_by_case[case], strict=True)):
                if pts.shape[0] < 2:
                    continue
                keep = pts[:, 2] <= z_range[1]
                th = np.unwrap(np.arctan2(pts[:, 1], pts[:, 0]))
                ax.plot(pts[keep, 2], (th[keep] - th[0]) / (2 * np.pi), color=colour[k],
                        lw=1.5, label=f"r = {r0:g} R")
            ax.set_title(case)
            ax.set_ylabel("revolutions")
            ax.set_xlim(*z_range)
        axes[-1].set_xlabel("z / R")
        axes[0].legend(loc="upper left")
    return _save(fig, path)


def plot_wall_layer(path: str | Path,
                    profiles_by_case: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray]]],
                    yplus_by_case: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray]]],
                    delta_estimate: float | None = None) -> Figure:
    """Left: the liner's profiles V / V_b against the wall distance y / R (log axis), one
    line per plane, one panel row per case, the estimate delta dotted. Right: the
    area-weighted cumulative distribution of y+ on each wall patch, with 1, 5 and 30 marked."""
    cases = list(profiles_by_case)
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=(10.0, 3.4 * len(cases) + 0.6), layout="constrained")
        axes = fig.subplots(len(cases), 2, squeeze=False)
        for row, case in zip(axes, cases, strict=True):
            left, right = row
            prof = profiles_by_case[case]
            for (name, (y, v)), c in zip(prof.items(), _colours(len(prof)), strict=True):
                left.semilogx(y, v, "o-", ms=3, lw=1.2, color=c, label=name)
            if delta_estimate is not None:
                left.axvline(delta_estimate, color="k", ls=":", lw=1.2,
                             label="0.37 Re^-1/5")
            left.set_title(f"{case}: liner layer")
            left.set_xlabel("y / R")
            left.set_ylabel("V / V_b")
            if prof:
                left.legend(loc="lower right", fontsize=8, ncols=2)
            yp = yplus_by_case.get(case, {})
            for (name, (a, y)), c in zip(yp.items(), _colours(len(yp)), strict=True):
                order = np.argsort(y)
                right.semilogx(y[order], np.cumsum(a[order]) / np.sum(a), color=c, lw=1.5,
                               label=name)
            for t in (1.0, 5.0, 30.0):
                right.axvline(t, color="0.5", ls=":", lw=1)
            right.set_title(f"{case}: y+ of the wall faces")
            right.set_xlabel("y+")
            right.set_ylabel("area fraction below")
            if yp:
                right.legend(loc="lower right", fontsize=8)
    return _save(fig, path)

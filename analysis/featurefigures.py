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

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


def plot_vortex_motion(path: str | Path, by_plane: Mapping[str, Mapping], case: str) -> Figure:
    """Per plane: the centre's path (x_c, y_c) coloured by time, and the Welch spectrum of
    its motion against St (two-sided: positive St is precession with the swirl)."""
    planes = list(by_plane)
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=(10.0, 3.8 * len(planes) + 0.4), layout="constrained")
        axes = fig.subplots(len(planes), 2, squeeze=False)
        for (left, right), name in zip(axes, planes, strict=True):
            d = by_plane[name]
            sc = left.scatter(d["xc"], d["yc"], c=d["t"], s=10, cmap="viridis")
            left.plot(d["xc"], d["yc"], color="0.6", lw=0.6)
            left.plot([0.0], [0.0], "k+", ms=10)
            left.set_aspect("equal", adjustable="datalim")
            left.set_title(f"{case}, {name}: vortex centre")
            left.set_xlabel("x_c / R")
            left.set_ylabel("y_c / R")
            fig.colorbar(sc, ax=left, label="t V_b / R", shrink=0.8)
            if d["spectrum"] is not None:
                st, psd, _ = d["spectrum"]
                right.semilogy(st, psd, lw=1.4)
            else:
                right.text(0.5, 0.5, "too few samples for a spectrum", ha="center",
                           transform=right.transAxes)
            right.set_title(f"{name}: spectrum of the centre's motion")
            right.set_xlabel("St = f 2R / V_b")
            right.set_ylabel("PSD")
    return _save(fig, path)


def plot_pod(path: str | Path, by_plane: Mapping[str, Mapping], case: str,
             n_modes: int = 4) -> Figure:
    """Per plane: the first modes (axial component in colour, in-plane arrows) and the time
    coefficients of the first pair."""
    planes = [p for p in by_plane if by_plane[p]["pod"] is not None]
    with mpl.rc_context(STYLE | {"axes.grid": False}):
        fig = Figure(figsize=(12.0, 3.2 * len(planes) + 0.4), layout="constrained")
        axes = fig.subplots(len(planes), n_modes + 1, squeeze=False)
        for row, name in zip(axes, planes, strict=True):
            d = by_plane[name]
            dec, xyz = d["pod"], d["xyz"]
            for k in range(n_modes):
                ax = row[k]
                ax.set_aspect("equal")
                ax.set_xticks([])
                ax.set_yticks([])
                if k >= dec.modes.shape[0]:
                    continue
                m = dec.modes[k]
                # flat shading and few arrows: a mode is noisy, and Gouraud shading of noise
                # makes a PNG of most of a megabyte
                ax.tripcolor(xyz[:, 0], xyz[:, 1], m[:, 2], cmap="RdBu_r", shading="flat")
                step = max(xyz.shape[0] // 100, 1)
                ax.quiver(xyz[::step, 0], xyz[::step, 1], m[::step, 0], m[::step, 1],
                          color="k", width=0.004)
                ax.set_title(f"{name} mode {k + 1}: {100 * dec.energy_fraction[k]:.1f} %")
            ax = row[-1]
            a = dec.coefficients
            ax.plot(d["t"], a[:, 0], label="a_1")
            if a.shape[1] > 1:
                ax.plot(d["t"], a[:, 1], label="a_2")
            ax.set_xlabel("t V_b / R")
            ax.set_title(f"{case}, {name}: first pair")
            ax.legend(loc="upper right", fontsize=8)
    fig.savefig(path, dpi=80)  # small panels of noisy fields: a lower resolution suffices
    return fig


def plot_plane_maps(path: str | Path, maps: Mapping[str, tuple[np.ndarray, np.ndarray]],
                    case: str, label: str = "M", vmin: float = 0.0, vmax: float = 1.0) -> Figure:
    """A field on each cross-section (face centres xyz, values), one panel per plane."""
    names = list(maps)
    cols = min(len(names), 4)
    rows = -(-len(names) // cols)
    with mpl.rc_context(STYLE | {"axes.grid": False}):
        fig = Figure(figsize=(10.0, 2.8 * rows + 0.6), layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False).ravel())
        mappable = None
        for ax, name in zip(axes, names, strict=False):
            xyz, v = maps[name]
            ok = np.isfinite(v)
            if ok.sum() >= 3:
                mappable = ax.tripcolor(xyz[ok, 0], xyz[ok, 1], v[ok], cmap="magma",
                                        vmin=vmin, vmax=vmax, shading="flat")
            ax.set_aspect("equal")
            ax.set_title(f"{case}, {name}")
            ax.set_xticks([])
            ax.set_yticks([])
        for ax in axes[len(names):]:
            ax.set_visible(False)
        if mappable is not None:
            fig.colorbar(mappable, ax=list(axes), label=label, shrink=0.8)
    return _save(fig, path)


def plot_monitor_spectra(path: str | Path, by_case: Mapping[str, tuple]) -> Figure:
    """Spectrum E(f) of each case's monitor point, with a -5/3 line through the fitted band."""
    cases = list(by_case)
    colour = dict(zip(cases, _colours(len(cases)), strict=True))
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=(10.0, 5.0), layout="constrained")
        ax = fig.subplots()
        for case in cases:
            (f, e), mt = by_case[case]
            keep = f > 0
            ax.loglog(f[keep], e[keep], color=colour[case], lw=1.3, label=case)
            if mt.f_lo is not None:
                band = (f >= mt.f_lo) & (f <= mt.f_hi) & (e > 0)
                if band.any():
                    f0 = float(np.exp(np.mean(np.log(f[band]))))
                    e0 = float(np.exp(np.mean(np.log(e[band]))))
                    fb = np.array([mt.f_lo, mt.f_hi])
                    ax.loglog(fb, e0 * (fb / f0) ** (-5 / 3), "k--", lw=1.2)
        ax.plot([], [], "k--", label="-5/3")
        ax.set_xlabel("f R / V_b")
        ax.set_ylabel("E(f) / (V_b R)")
        ax.legend(loc="best")
    return _save(fig, path)

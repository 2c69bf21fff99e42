"""Figures of the in-cylinder study with matplotlib, Agg only.

Each function draws from arrays, saves one PNG to ``path`` and returns the Figure (so that a
test can count what was drawn). No pyplot: a bare ``Figure`` keeps no global state, needs no
closing and cannot pick up an interactive backend. Sizes are chosen for 100 % zoom:
about 10 in wide at 120 dpi, fonts of 11 pt.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.tri import Triangulation
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

DPI = 120
STYLE = {
    "font.size": 11,
    "axes.titlesize": 11,
    "axes.labelsize": 11,
    "legend.fontsize": 10,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
}
# (x, V_z, V_theta) of one profile; V_theta as U_y on y = 0 (odd in x)
Profile = tuple[ArrayLike, ArrayLike, ArrayLike]
Curve = tuple[ArrayLike, ArrayLike]


def _colours(n: int) -> list[tuple[float, float, float, float]]:
    cmap = mpl.colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def _save(fig: Figure, path: str | Path) -> Figure:
    fig.savefig(path, dpi=DPI)
    return fig


def plot_profiles(
    path: str | Path,
    profiles_by_case: Mapping[str, Mapping[str, Profile]],
    fits: Mapping[str, Mapping[str, Curve]] | None = None,
    planes: Sequence[str] | None = None,
    fit_label: str = "Lamb-Oseen fit",
) -> Figure:
    """Mean V_z/V_b (top row) and V_theta/V_b (bottom row) against x/R, one column per plane.

    ``profiles_by_case[case][plane] = (x, V_z, V_theta)``; every case is drawn in every panel
    in its own colour. ``fits[case][plane] = (x, V_theta_fit)`` is overlaid dashed in the
    case's colour. ``planes`` orders the columns (default: the first case's order).
    """
    cases = list(profiles_by_case)
    if planes is None:
        planes = list(next(iter(profiles_by_case.values()))) if cases else []
    colour = dict(zip(cases, _colours(len(cases)), strict=True))
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=(max(4.0 * len(planes), 8.0), 7.5), layout="constrained")
        axes = fig.subplots(2, max(len(planes), 1), sharex=True, sharey="row", squeeze=False)
        for j, plane in enumerate(planes):
            top, bottom = axes[0, j], axes[1, j]
            for case in cases:
                if plane not in profiles_by_case[case]:
                    continue
                x, vz, vt = (np.asarray(a, dtype=float) for a in profiles_by_case[case][plane])
                top.plot(x, vz, color=colour[case], lw=1.6, label=case)
                bottom.plot(x, vt, color=colour[case], lw=1.6, label=case)
            for case in cases:  # after the data, so that the legend lists cases first
                if fits and plane in fits.get(case, {}):
                    xf, vf = (np.asarray(a, dtype=float) for a in fits[case][plane])
                    bottom.plot(
                        xf, vf, "--", color=colour[case], lw=1.3, label=f"{case}, {fit_label}"
                    )
            top.set_title(plane)
            bottom.set_xlabel("x / R")
        axes[0, 0].set_ylabel("V_z / V_b")
        axes[1, 0].set_ylabel("V_theta / V_b")
        # one legend below the panels: inside, it would hide the profiles near the wall
        entries: dict[str, Artist] = {}
        for ax in axes[1]:  # every case and fit, even one missing from some plane
            for handle, name in zip(*ax.get_legend_handles_labels(), strict=True):
                entries.setdefault(name, handle)
        fits_last = sorted(entries, key=lambda name: name.endswith(fit_label))
        fig.legend(
            [entries[n] for n in fits_last],
            fits_last,
            loc="outside lower center",
            ncols=max(min(len(entries), 6), 1),
        )
    return _save(fig, path)


def plot_swirl(
    path: str | Path,
    z_over_R: ArrayLike | Mapping[str, ArrayLike],
    S_by_case: Mapping[str, ArrayLike],
    Fzz_by_case: Mapping[str, ArrayLike],
    Ftz_by_case: Mapping[str, ArrayLike],
    S_d: float | None = None,
) -> Figure:
    """S, F_zz/(rho V_b^2 pi R^2) and F_theta_z/(rho V_b^2 pi R^3) against z/R, three panels.

    ``z_over_R`` is one array for all cases or one per case. With ``S_d`` the design swirl
    number is drawn as a dotted line in the S panel.
    """
    cases = list(S_by_case)
    colour = dict(zip(cases, _colours(len(cases)), strict=True))
    panels = [
        (S_by_case, "S"),
        (Fzz_by_case, "F_zz / (rho V_b^2 pi R^2)"),
        (Ftz_by_case, "F_theta_z / (rho V_b^2 pi R^3)"),
    ]
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=(12.0, 4.0), layout="constrained")
        axes = fig.subplots(1, 3, sharex=True)
        for ax, (values, ylabel) in zip(axes, panels, strict=True):
            for case in cases:
                z = z_over_R[case] if isinstance(z_over_R, Mapping) else z_over_R
                ax.plot(z, values[case], "o-", color=colour[case], lw=1.5, ms=5, label=case)
            ax.set_xlabel("z / R")
            ax.set_ylabel(ylabel)
        if S_d is not None:
            axes[0].axhline(S_d, color="k", ls=":", lw=1.2, label=f"S_d = {S_d:.3g}")
        axes[0].legend(loc="best")
    return _save(fig, path)


def plot_series(
    path: str | Path,
    t: ArrayLike,
    u: ArrayLike | Mapping[str, ArrayLike],
    ylabel: str = "U / V_b",
    t_label: str = "T = t V_b / L_c",
    window: tuple[float, float] | None = None,
    title: str | None = None,
) -> Figure:
    """A monitor-point time series (one array or several by label), averaging window shaded.

    Within ``window = (T1, T2)`` the mean of each series is drawn as a dotted line.
    """
    series = dict(u) if isinstance(u, Mapping) else {ylabel: u}
    ts = np.asarray(t, dtype=float)
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=(10.0, 4.0), layout="constrained")
        ax = fig.subplots()
        for (label, values), colour in zip(series.items(), _colours(len(series)), strict=True):
            v = np.asarray(values, dtype=float)
            ax.plot(ts, v, color=colour, lw=0.8, label=label)
            if window is not None:
                inside = (ts >= window[0]) & (ts <= window[1])
                mean = float(np.mean(v[inside]))
                ax.plot(window, [mean, mean], ":", color=colour, lw=1.5, label=f"mean {mean:.3g}")
        if window is not None:
            ax.axvspan(*window, color="0.85", alpha=0.5, lw=0, label="averaging window")
        ax.set_xlabel(t_label)
        ax.set_ylabel(ylabel)
        if title:
            ax.set_title(title)
        fig.legend(loc="outside right upper")  # outside: a series fills its whole panel
    return _save(fig, path)


def _height(aspect: float, rows: int) -> float:
    """Figure height (in) for ``rows`` equal-aspect panels of height/width ``aspect`` in a
    10 in wide figure: about 8 in of plot width, 0.5 in per row for title and ticks, 0.5 in
    for the z label, so that the panels fill the width without empty bands between rows."""
    row = min(8.0 * aspect, 5.0) + 0.5
    return max(row * rows + 0.5, 2.0)


def _triangulation(x: np.ndarray, z: np.ndarray, max_ratio: float | None) -> Triangulation:
    """Delaunay triangles in the (z, x) plane, without those that bridge across walls.

    A Delaunay triangulation fills the convex hull, so it spans non-convex corners (cylinder
    head, exhaust pipe, inlet annulus). The local spacing at a point is its mean distance to
    its 6 nearest neighbours; a triangle whose longest edge exceeds ``max_ratio`` (default 4)
    times the largest local spacing of its corners is masked. Relative to the local spacing,
    so that a mesh graded towards the walls keeps its coarse core; from neighbours, not from
    the triangles, so that a corner point's long bridging edges do not excuse themselves.
    """
    tri = Triangulation(z, x)
    t = tri.triangles
    pts = np.column_stack([z, x])
    k = min(7, z.size)
    dist, _ = cKDTree(pts).query(pts, k=k)
    spacing = dist[:, 1:].mean(axis=1)
    length = np.hypot(z[t] - z[np.roll(t, 1, axis=1)], x[t] - x[np.roll(t, 1, axis=1)])
    ratio = 4.0 if max_ratio is None else max_ratio
    tri.set_mask(length.max(axis=1) > ratio * spacing[t].max(axis=1))
    return tri


def plot_meridional_map(
    path: str | Path,
    x: ArrayLike,
    z: ArrayLike,
    values: ArrayLike | Mapping[str, ArrayLike],
    title: str = "",
    label: str = "|U| / V_b",
    cmap: str = "viridis",
    vmin: float | None = None,
    vmax: float | None = None,
    max_ratio: float | None = None,
    zero_contour: ArrayLike | None = None,
) -> Figure:
    """Colour map of a field on the meridional plane y = 0, z/R across and x/R up.

    Scattered points (1-D x, z, values: cell centres of a cut) are drawn with ``tripcolor``
    on their Delaunay triangles; gridded ones (2-D arrays, NaN outside the fluid) with
    ``pcolormesh``. ``values`` may map titles to fields: one row each, on a common colour
    scale so that, say, mean and instantaneous |U| can be compared. With ``zero_contour``
    (a field at the same points, say V_z) its zero contour is drawn in white on every row.
    """
    fields = dict(values) if isinstance(values, Mapping) else {title: values}
    xs, zs = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    arrays = {k: np.asarray(v, dtype=float) for k, v in fields.items()}
    finite = np.concatenate([a[np.isfinite(a)].ravel() for a in arrays.values()])
    lo = float(finite.min()) if vmin is None else vmin
    hi = float(finite.max()) if vmax is None else vmax
    aspect = (np.nanmax(xs) - np.nanmin(xs)) / max(np.nanmax(zs) - np.nanmin(zs), 1e-12)
    tri = _triangulation(xs.ravel(), zs.ravel(), max_ratio) if xs.ndim == 1 else None
    with mpl.rc_context(STYLE | {"axes.grid": False}):
        fig = Figure(figsize=(10.0, _height(aspect, len(arrays))), layout="constrained")
        axes = np.atleast_1d(fig.subplots(len(arrays), 1, sharex=True, squeeze=False)[:, 0])
        for ax, (name, a) in zip(axes, arrays.items(), strict=True):
            if tri is not None:
                mappable = ax.tripcolor(
                    tri, a.ravel(), cmap=cmap, vmin=lo, vmax=hi, shading="gouraud"
                )
            else:
                mappable = ax.pcolormesh(
                    zs, xs, np.ma.masked_invalid(a), cmap=cmap, vmin=lo, vmax=hi, shading="auto"
                )
            if zero_contour is not None:
                zc = np.asarray(zero_contour, dtype=float)
                if tri is not None and np.nanmin(zc) < 0.0 < np.nanmax(zc):
                    ax.tricontour(tri, zc.ravel(), levels=[0.0], colors="white",
                                  linewidths=0.9)
                elif tri is None and np.nanmin(zc) < 0.0 < np.nanmax(zc):
                    ax.contour(zs, xs, np.ma.masked_invalid(zc), levels=[0.0], colors="white",
                               linewidths=0.9)
            ax.set_aspect("equal")
            ax.margins(0.01)
            ax.set_ylabel("x / R")
            if name:
                ax.set_title(name)
        axes[-1].set_xlabel("z / R")
        fig.colorbar(mappable, ax=list(axes), label=label, shrink=0.9)
    return _save(fig, path)


def _grid_axes(
    X: ArrayLike, Z: ArrayLike, Ux: ArrayLike, Uz: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x, z, Ux, Uz) with 1-D axes and fields shaped (nz, nx), from 1-D or meshgrid input."""
    Xa, Za = np.asarray(X, dtype=float), np.asarray(Z, dtype=float)
    ux, uz = np.asarray(Ux, dtype=float), np.asarray(Uz, dtype=float)
    if Xa.ndim == 1:
        return Xa, Za, ux, uz
    if Xa.shape[1] > 1 and Xa[0, 1] != Xa[0, 0]:  # np.meshgrid(x, z): X[i, j] = x_j
        return Xa[0, :], Za[:, 0], ux, uz
    return Xa[:, 0], Za[0, :], ux.T, uz.T  # indexing="ij": X[i, j] = x_i


def plot_streamlines(
    path: str | Path,
    X: ArrayLike,
    Z: ArrayLike,
    Ux: ArrayLike,
    Uz: ArrayLike,
    title: str = "Mean flow, y = 0",
    label: str = "in-plane speed / V_b",
    density: float = 1.6,
) -> Figure:
    """Streamlines of the in-plane (U_x, U_z) field on a regular grid over its speed
    (U_x^2 + U_z^2)^(1/2).

    ``X, Z`` are 1-D axes (fields shaped (nz, nx)) or meshgrid arrays of either indexing;
    NaN marks points outside the fluid, where streamlines stop.
    """
    x, z, ux, uz = _grid_axes(X, Z, Ux, Uz)
    speed = np.hypot(ux, uz)
    aspect = (x.max() - x.min()) / max(z.max() - z.min(), 1e-12)
    with mpl.rc_context(STYLE | {"axes.grid": False}):
        fig = Figure(figsize=(10.0, _height(aspect, 1)), layout="constrained")
        ax = fig.subplots()
        mesh = ax.pcolormesh(z, x, np.ma.masked_invalid(speed.T), cmap="viridis", shading="auto")
        # streamplot wants rows along its y axis (here x) and masked, not NaN, gaps
        ax.streamplot(
            z,
            x,
            np.ma.masked_invalid(uz.T),
            np.ma.masked_invalid(ux.T),
            color="white",
            linewidth=0.8,
            density=density,
            arrowsize=0.9,
        )
        ax.set_aspect("equal")
        ax.set_xlim(z.min(), z.max())
        ax.set_ylim(x.min(), x.max())
        ax.set_xlabel("z / R")
        ax.set_ylabel("x / R")
        ax.set_title(title)
        fig.colorbar(mesh, ax=ax, label=label, shrink=0.9)
    return _save(fig, path)

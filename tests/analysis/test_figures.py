"""Each figure writes a non-empty PNG of the intended size and draws what it was given."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.image import imread

from analysis.figures import (
    DPI,
    _triangulation,
    plot_meridional_map,
    plot_profiles,
    plot_series,
    plot_streamlines,
    plot_swirl,
)
from analysis.measures import lamb_oseen

PLANES = ("z_1 = 1.72 R", "z_3 = 3.82 R", "z_5 = 5.93 R")
CASES = ("OEM", "DOEM", "LDOEM", "MSM")


def check_png(path: Path, fig) -> np.ndarray:
    """The file is a PNG of exactly figsize * dpi pixels with more than one colour in it."""
    assert path.stat().st_size > 10_000
    img = imread(path)
    w, h = fig.get_size_inches() * DPI
    assert img.shape[:2] == (round(h), round(w))
    assert 600 <= img.shape[1] <= 2000 and 200 <= img.shape[0] <= 1400
    assert img[..., :3].std() > 0.05  # not blank
    return img


def profiles() -> dict[str, dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    x = np.linspace(-1, 1, 81)
    out: dict[str, dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
    for i, case in enumerate(CASES):
        out[case] = {}
        for j, plane in enumerate(PLANES):
            vz = (1.3 - 0.1 * i) * (1 - x**8) - 0.4 * np.exp(-((x / 0.25) ** 2)) * (1 - 0.2 * j)
            vt = lamb_oseen(x, 1.0 + 0.1 * i, 0.3 + 0.05 * j) * (1 - x**10)
            out[case][plane] = (x, vz, vt)
    return out


def test_plot_profiles(tmp_path: Path):
    data = profiles()
    fits = {
        c: {p: (x, lamb_oseen(x, 1.0, 0.3)) for p, (x, _, _) in data[c].items()} for c in CASES[:2]
    }
    path = tmp_path / "profiles.png"
    fig = plot_profiles(path, data, fits=fits)
    check_png(path, fig)
    axes = np.array(fig.axes[:6]).reshape(2, 3)
    for j, plane in enumerate(PLANES):
        assert axes[0, j].get_title() == plane
        assert len(axes[0, j].get_lines()) == len(CASES)  # V_z: one line per case
        assert len(axes[1, j].get_lines()) == len(CASES) + len(fits)  # V_theta + fits
        dashed = [ln for ln in axes[1, j].get_lines() if ln.get_linestyle() == "--"]
        assert len(dashed) == len(fits)
    assert axes[1, 0].get_xlabel() == "x / R" and axes[0, 0].get_ylabel() == "V_z / V_b"
    assert axes[1, 0].get_ylabel() == "V_theta / V_b"
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[: len(CASES)] == list(CASES) and len(labels) == len(CASES) + len(fits)


def test_plot_swirl(tmp_path: Path):
    z = np.array([0.0, 1.72, 2.77, 3.82, 4.87, 5.93, 6.98])
    S = {c: 0.3 * np.exp(-z / (8 + i)) for i, c in enumerate(CASES)}
    Fzz = {c: 1.0 + 0.05 * np.exp(-z / 3) * (i + 1) for i, c in enumerate(CASES)}
    Ftz = {c: S[c] * Fzz[c] for c in CASES}
    path = tmp_path / "swirl.png"
    fig = plot_swirl(path, z, S, Fzz, Ftz, S_d=0.22)
    check_png(path, fig)
    assert len(fig.axes) == 3
    assert [len(ax.get_lines()) for ax in fig.axes] == [len(CASES) + 1, len(CASES), len(CASES)]
    np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_ydata(), S["OEM"])
    assert all(ax.get_xlabel() == "z / R" for ax in fig.axes)
    # per-case z
    fig = plot_swirl(tmp_path / "swirl2.png", {c: z for c in CASES}, S, Fzz, Ftz)
    assert [len(ax.get_lines()) for ax in fig.axes] == [len(CASES)] * 3


def test_plot_series(tmp_path: Path):
    t = np.linspace(20, 30, 3000)
    rng = np.random.default_rng(0)
    u = {
        "U_x / V_b": 0.3 + 0.1 * rng.standard_normal(t.size),
        "U_z / V_b": 1.1 + 0.1 * np.sin(5 * t),
    }
    path = tmp_path / "series.png"
    fig = plot_series(path, t, u, window=(25.0, 30.0), title="monitor (0.27 R, 0, 0.55 R)")
    check_png(path, fig)
    ax = fig.axes[0]
    assert len(ax.get_lines()) == 2 * len(u)  # series + its window mean
    mean_line = ax.get_lines()[1]
    assert mean_line.get_ydata()[0] == pytest.approx(np.mean(u["U_x / V_b"][t >= 25.0]))
    assert ax.get_xlabel() == "T = t V_b / L_c"
    assert len(fig.legends[0].get_texts()) == 2 * len(u) + 1  # + the window
    fig = plot_series(tmp_path / "one.png", t, u["U_z / V_b"])
    assert len(fig.axes[0].get_lines()) == 1


def meridional_points(n: int = 4000, seed: int = 0):
    """Scattered points in a non-convex domain: cylinder |x| < 1 (0 < z < 10), exhaust
    |x| < 0.5 (10 < z < 14), with a swirl-like field."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(-0.5, 14, n)
    x = rng.uniform(-1, 1, n) * np.where(z > 10, 0.5, 1.0)
    speed = np.sqrt((1 - x**2) + 0.3 * np.exp(-(x**2) / 0.1))
    return x, z, speed


def test_plot_meridional_map_scattered_and_gridded(tmp_path: Path):
    x, z, speed = meridional_points()
    path = tmp_path / "map.png"
    fig = plot_meridional_map(path, x, z, speed, "mean |U|", "|U| / V_b")
    check_png(path, fig)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "z / R" and ax.get_ylabel() == "x / R"
    assert ax.collections and ax.collections[0].get_array().size == x.size  # gouraud: per point
    # no drawn triangle bridges the void beside the exhaust (z > 10, |x| > 0.5), and few
    # triangles of the fluid are lost (slivers along the boundary only)
    tri = _triangulation(x, z, None)
    kept = tri.triangles[~tri.mask]
    zc, xc = z[kept].mean(axis=1), x[kept].mean(axis=1)
    assert not np.any((zc > 10.1) & (np.abs(xc) > 0.6))
    assert 0 < tri.mask.sum() < 0.03 * tri.mask.size
    full = _triangulation(x, z, np.inf)  # the test can fail: unmasked, the void is filled
    zc, xc = z[full.triangles].mean(axis=1), x[full.triangles].mean(axis=1)
    assert np.any((zc > 10.1) & (np.abs(xc) > 0.6))
    # two fields on one scale
    fig = plot_meridional_map(
        tmp_path / "map2.png", x, z, {"mean |U|": speed, "instantaneous |U|": 1.2 * speed}
    )
    clims = [ax.collections[0].get_clim() for ax in fig.axes[:2]]
    assert len(clims) == 2 and clims[0] == clims[1]
    # gridded input, NaN outside the fluid
    zg, xg = np.meshgrid(np.linspace(0, 14, 141), np.linspace(-1, 1, 41), indexing="ij")
    field = np.where((zg > 10) & (np.abs(xg) > 0.5), np.nan, 1 - xg**2)
    path = tmp_path / "map3.png"
    fig = plot_meridional_map(path, xg, zg, field, "vorticity", "|omega| R / V_b")
    check_png(path, fig)


def test_plot_streamlines(tmp_path: Path):
    x = np.linspace(-1, 1, 41)
    z = np.linspace(0, 8, 161)
    X, Z = np.meshgrid(x, z)  # shape (nz, nx)
    # a recirculation cell near the wall on top of plug flow
    ux = -0.5 * np.sin(np.pi * X) * np.cos(np.pi * Z / 2) * 0.3
    uz = 1 - X**2 + 0.3 * np.cos(np.pi * X) * np.sin(np.pi * Z / 2)
    path = tmp_path / "stream.png"
    fig = plot_streamlines(path, X, Z, ux, uz)
    check_png(path, fig)
    ax = fig.axes[0]
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert lines and len(lines[0].get_segments()) > 50
    assert ax.get_xlim() == (0.0, 8.0) and ax.get_ylim() == (-1.0, 1.0)
    # the same field given as 1-D axes or with ij indexing gives the same background
    fig_1d = plot_streamlines(tmp_path / "s1.png", x, z, ux, uz)
    fig_ij = plot_streamlines(tmp_path / "s2.png", X.T, Z.T, ux.T, uz.T)
    ref = fig.axes[0].collections[0].get_array()
    for f in (fig_1d, fig_ij):
        np.testing.assert_allclose(f.axes[0].collections[0].get_array(), ref)

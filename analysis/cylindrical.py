"""Cylindrical components about an axis parallel to z, and the vortex centre (docs/analysis.md).

Conventions shared with the readers: a plane is face centres ``xyz`` (N, 3), face areas
``area`` (N,) and Cartesian velocity ``U`` (N, 3); a profile line is ``x`` (M,) along y = 0
with ``U`` (M, 3). Lengths are in units of R, velocities in units of V_b. No I/O here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def to_cylindrical(
    xyz: ArrayLike, U: ArrayLike, centre: tuple[float, float] = (0.0, 0.0)
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """(r, theta, V_r, V_theta, V_z) about the axis through ``centre`` parallel to z.

    theta is measured from +x towards +y, so V_theta > 0 is an anticlockwise rotation seen
    from +z. On the line y = 0 this gives V_theta = U_y for x > 0 and -U_y for x < 0.
    """
    p = np.asarray(xyz, dtype=float)
    u = np.asarray(U, dtype=float)
    dx = p[:, 0] - centre[0]
    dy = p[:, 1] - centre[1]
    r = np.hypot(dx, dy)
    theta = np.arctan2(dy, dx)
    c, s = np.cos(theta), np.sin(theta)
    v_r = u[:, 0] * c + u[:, 1] * s
    v_theta = -u[:, 0] * s + u[:, 1] * c
    return r, theta, v_r, v_theta, u[:, 2].copy()


def _linear_zero(
    dx: FloatArray, dy: FloatArray, ux: FloatArray, uy: FloatArray, w: FloatArray
) -> tuple[float, float] | None:
    """Zero of the weighted least-squares linear fit (u_x, u_y) = a + B (dx, dy), or None."""
    sw = np.sqrt(w)
    design = np.column_stack([np.ones_like(dx), dx, dy]) * sw[:, None]
    coef, *_ = np.linalg.lstsq(design, np.column_stack([ux, uy]) * sw[:, None], rcond=None)
    a = coef[0]  # in-plane velocity at the expansion point
    b = coef[1:].T  # b[i, j] = d u_i / d x_j
    if abs(np.linalg.det(b)) < 1e-12 * max(np.abs(b).max(), 1e-300) ** 2:
        return None
    shift = np.linalg.solve(b, -a)
    return float(shift[0]), float(shift[1])


def vortex_centre_plane(
    xyz: ArrayLike,
    area: ArrayLike,
    U: ArrayLike,
    search_radius: float = 0.5,
    fit_radius: float = 0.15,
    max_iter: int = 20,
    tol: float = 1e-6,
) -> tuple[float, float]:
    """Vortex centre (x_c, y_c) on a cross-sectional plane: the zero of the in-plane velocity.

    The in-plane velocity (U_x, U_y) is fitted by area-weighted linear least squares on the
    faces within ``fit_radius`` of the current estimate, and the estimate moves to the zero of
    that fit; repeated until it moves less than ``tol``. For an axisymmetric vortex the cubic
    and higher terms are odd about the true centre, so a disc centred on it has no bias apart
    from the mesh's own asymmetry. The first estimate is the area-weighted centroid of the
    slowest 2 % (in in-plane speed) of the faces within ``search_radius`` of the axis: the
    wall, where the in-plane speed also vanishes, is kept out by that radius.
    """
    p = np.asarray(xyz, dtype=float)
    a = np.asarray(area, dtype=float)
    u = np.asarray(U, dtype=float)
    x, y, ux, uy = p[:, 0], p[:, 1], u[:, 0], u[:, 1]
    inside = np.hypot(x, y) <= search_radius
    if inside.sum() < 3:
        raise ValueError("fewer than 3 faces within search_radius of the axis")
    speed = np.hypot(ux, uy)
    cut = np.quantile(speed[inside], 0.02)
    slow = inside & (speed <= cut)
    xc = float(np.average(x[slow], weights=a[slow]))
    yc = float(np.average(y[slow], weights=a[slow]))
    for _ in range(max_iter):
        radius = fit_radius
        near = np.hypot(x - xc, y - yc) <= radius
        while near.sum() < 6 and radius < 4 * search_radius:
            # too few faces on a coarse mesh: widen the disc rather than fit noise
            radius *= 1.5
            near = np.hypot(x - xc, y - yc) <= radius
        step = _linear_zero(x[near] - xc, y[near] - yc, ux[near], uy[near], a[near])
        if step is None:
            break
        # keep each move within the fit disc: the linear model is not valid beyond it
        length = np.hypot(*step)
        if length > radius:
            step = (step[0] * radius / length, step[1] * radius / length)
        xc, yc = xc + step[0], yc + step[1]
        if np.hypot(*step) < tol:
            break
    return xc, yc


def vortex_centre_line(
    x: ArrayLike, Uy: ArrayLike, search: float = 0.5, half_width: float = 0.1, max_iter: int = 20
) -> float:
    """Vortex centre x_c on the line y = 0: the zero crossing of U_y nearest to the axis.

    U_y vanishes at the walls too, so only |x| <= ``search`` is considered. The crossing is
    refined by a linear least-squares fit of U_y over |x - x_c| <= ``half_width`` (repeated as
    x_c moves), which averages the noise of a mean LES profile. For a vortex centred off the
    line at (x_c, y_c), U_y = Omega (x - x_c) near it, so the line still gives x_c.
    """
    xs = np.asarray(x, dtype=float)
    v = np.asarray(Uy, dtype=float)
    order = np.argsort(xs)
    xs, v = xs[order], v[order]
    keep = np.abs(xs) <= search
    xk, vk = xs[keep], v[keep]
    if xk.size < 2:
        raise ValueError("fewer than 2 points within search of the axis")
    flips = np.nonzero(np.signbit(vk[:-1]) != np.signbit(vk[1:]))[0]
    if flips.size:
        i = flips[np.argmin(np.abs(xk[flips]))]
        # linear interpolation between the two samples that bracket the sign change
        xc = float(xk[i] - vk[i] * (xk[i + 1] - xk[i]) / (vk[i + 1] - vk[i]))
    else:
        xc = float(xk[np.argmin(np.abs(vk))])
    for _ in range(max_iter):
        near = np.abs(xs - xc) <= half_width
        if near.sum() < 2:
            break
        slope, intercept = np.polyfit(xs[near] - xc, v[near], 1)
        if slope == 0.0:
            break
        step = float(np.clip(-intercept / slope, -half_width, half_width))
        xc += step
        if abs(step) < 1e-9:
            break
    return xc


def shift_profile(
    x: ArrayLike, values: ArrayLike, x0: float, onto: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """Move a profile so that the vortex centre ``x0`` is at x = 0 (the experiment's frame).

    Returns (x - x0, values); with ``onto`` the values are linearly interpolated onto that
    grid instead (NaN outside the shifted range), so that several cases share one x axis.
    """
    xs = np.asarray(x, dtype=float) - x0
    v = np.asarray(values, dtype=float)
    if onto is None:
        return xs, v.copy()
    order = np.argsort(xs)
    grid = np.asarray(onto, dtype=float)
    return grid, np.interp(grid, xs[order], v[order], left=np.nan, right=np.nan)

"""How many revolutions the mean-flow streamlines make about the axis from z_0 to z_6.

Seeds on the plane z_0 along the +x half-line at r = 0.2, 0.4, 0.6, 0.8 R. Each streamline
of the 3-D mean field is traced by VTK's stream tracer (Runge-Kutta 4-5 with error control,
the field interpolated within each cell); its revolutions are the unwrapped change of its
azimuth theta up to where it first reaches z_6, over 2 pi. A streamline that turns back
(meets reversed mean flow, V_z < 0) or ends before z_6 has no count, and says why.

Cross-check, independent of the tracer: the same count from the azimuthal means of the mean
field on an (r, z) grid, integrating dtheta/dz = V_theta / (r V_z) with dr/dz = V_r / V_z
along z (scipy's solve_ivp): exact for an axisymmetric mean field, and a measure of how far
the real one is from it. Lengths in R, velocities in V_b.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp
from scipy.interpolate import RegularGridInterpolator

from outdirs.interrupts import deferred

SEED_RADII = (0.2, 0.4, 0.6, 0.8)


@dataclass(frozen=True)
class StreamlineRotation:
    """One seed's streamline: ``revolutions`` from z_start to z_end (None with ``reason``
    when it did not get there), and the axisymmetric cross-check ``revolutions_profile``
    (None with ``reason_profile``)."""

    r_seed: float
    revolutions: float | None
    r_end: float | None  # its radius at z_end
    z_reached: float  # the largest z it reached
    reason: str | None
    revolutions_profile: float | None
    reason_profile: str | None

    def as_dict(self) -> dict:
        return asdict(self)


def revolutions_along(points: ArrayLike, z_end: float) -> tuple[float | None, float | None,
                                                                str | None]:
    """(revolutions, r at z_end, reason) of one streamline, points (M, 3) in the order of
    integration. The azimuth is unwrapped point to point (so steps must turn by less than
    pi: the tracer's are far shorter) and interpolated linearly in z where the line first
    reaches z_end. A line whose z falls back before it gets there met reversed flow."""
    p = np.asarray(points, dtype=float)
    z = p[:, 2]
    theta = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    r = np.hypot(p[:, 0], p[:, 1])
    reach = np.nonzero(z >= z_end)[0]
    stop = int(reach[0]) if reach.size else z.size - 1
    back = np.nonzero(np.diff(z[: stop + 1]) < 0.0)[0]
    if back.size:
        return None, None, f"meets reversed flow (V_z < 0) at z = {z[back[0]]:.3g} R"
    if not reach.size:
        return None, None, f"ends at z = {z.max():.3g} R, before z = {z_end:.3g} R"
    k = stop
    if k == 0:
        return 0.0, float(r[0]), None
    w = (z_end - z[k - 1]) / (z[k] - z[k - 1])
    th = theta[k - 1] + w * (theta[k] - theta[k - 1])
    rr = r[k - 1] + w * (r[k] - r[k - 1])
    return float((th - theta[0]) / (2.0 * np.pi)), float(rr), None


def trace(mesh, radii: ArrayLike, z_start: float, z_end: float, field: str = "UMean",
          step: float = 0.02) -> list[np.ndarray]:
    """The streamlines (points in order) from the seeds (r, 0, z_start), traced forward
    through the point field ``field`` of a pyvista grid with VTK's RK45 tracer."""
    with deferred():
        import pyvista as pv

    seeds = pv.PolyData(np.array([[r, 0.0, z_start] for r in radii], dtype=float))
    with deferred():
        lines = mesh.streamlines_from_source(
            seeds, vectors=field, integrator_type=45, integration_direction="forward",
            initial_step_length=step, min_step_length=step / 20, max_step_length=step * 5,
            step_unit="l", max_steps=200000, max_length=100.0 * (z_end - z_start),
            terminal_speed=1e-8, compute_vorticity=False)
    out: list[np.ndarray] = [np.empty((0, 3)) for _ in radii]
    if lines.n_cells == 0:
        return out
    seed_ids = np.asarray(lines.cell_data["SeedIds"])
    for i in range(lines.n_cells):
        pts = np.asarray(lines.get_cell(i).points, dtype=float)
        out[int(seed_ids[i])] = pts
    return out


def azimuthal_means(centres: ArrayLike, volumes: ArrayLike, U: ArrayLike, r_edges: ArrayLike,
                    z_edges: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Volume-weighted means of (V_r, V_theta / r, V_z) of cells binned on r and z: the bin
    centres in r and z and an array (n_r, n_z, 3), NaN in empty bins. The angular velocity
    V_theta / r rather than V_theta: it is smooth through the axis, so a bin's mean is its
    value at the bin's centre to second order."""
    c = np.asarray(centres, dtype=float)
    u = np.asarray(U, dtype=float)
    w = np.asarray(volumes, dtype=float)
    r = np.hypot(c[:, 0], c[:, 1])
    th = np.arctan2(c[:, 1], c[:, 0])
    comp = np.column_stack([u[:, 0] * np.cos(th) + u[:, 1] * np.sin(th),
                            (-u[:, 0] * np.sin(th) + u[:, 1] * np.cos(th)) / np.maximum(r, 1e-9),
                            u[:, 2]])
    re, ze = np.asarray(r_edges, dtype=float), np.asarray(z_edges, dtype=float)
    i = np.digitize(r, re) - 1
    j = np.digitize(c[:, 2], ze) - 1
    ok = (i >= 0) & (i < re.size - 1) & (j >= 0) & (j < ze.size - 1)
    shape = (re.size - 1, ze.size - 1)
    wsum = np.zeros(shape)
    np.add.at(wsum, (i[ok], j[ok]), w[ok])
    mean = np.zeros((*shape, 3))
    for k in range(3):
        np.add.at(mean[..., k], (i[ok], j[ok]), w[ok] * comp[ok, k])
    with np.errstate(invalid="ignore", divide="ignore"):
        mean /= wsum[..., None]
    mean[wsum == 0] = np.nan
    return 0.5 * (re[1:] + re[:-1]), 0.5 * (ze[1:] + ze[:-1]), mean


def profile_revolutions(r_mid: ArrayLike, z_mid: ArrayLike, mean: np.ndarray, r0: float,
                        z_start: float, z_end: float) -> tuple[float | None, str | None]:
    """Revolutions of the axisymmetric mean streamline from (r0, z_start) to z_end:
    theta(z_end) / 2 pi with dtheta/dz = V_theta / (r V_z) and dr/dz = V_r / V_z, the means of
    ``azimuthal_means`` interpolated linearly in (r, z) (beyond the outer bin centres,
    extrapolated). None with the reason where V_z <= 0 is met."""
    rm, zm = np.asarray(r_mid, dtype=float), np.asarray(z_mid, dtype=float)
    mean = fill_radially(rm, mean)
    interp = [RegularGridInterpolator((rm, zm), mean[..., k], bounds_error=False,
                                      fill_value=None) for k in range(3)]
    # beyond the outer bin centres the means are extrapolated linearly (fill_value None)

    def rhs(z, y):
        q = np.array([[min(max(y[0], rm[0]), rm[-1]), z]])
        vr, vt, vz = (float(f(q)[0]) for f in interp)
        if not np.isfinite(vz) or vz <= 0.0:
            return [0.0, 0.0]
        return [vr / vz, vt / vz]  # vt is V_theta / r

    def reversed_flow(z, y):
        q = np.array([[min(max(y[0], rm[0]), rm[-1]), z]])
        vz = float(interp[2](q)[0])
        return vz if np.isfinite(vz) else -1.0

    reversed_flow.terminal = True
    sol = solve_ivp(rhs, (z_start, z_end), [r0, 0.0], events=reversed_flow, rtol=1e-8,
                    atol=1e-10, max_step=(zm[1] - zm[0]) if zm.size > 1 else np.inf)
    if sol.t_events[0].size:
        return None, (f"meets reversed mean flow (azimuthal mean V_z <= 0) at z = "
                      f"{sol.t_events[0][0]:.3g} R")
    if sol.status != 0 or sol.t[-1] < z_end - 1e-9:
        # dtheta/dz grows without bound as V_z -> 0: the step size collapses before it
        return None, (f"stalls at z = {sol.t[-1]:.3g} R, where the azimuthal mean V_z falls "
                      "to 0 (reversed mean flow ahead)")
    return float(sol.y[1, -1] / (2.0 * np.pi)), None


def fill_radially(r_mid: np.ndarray, mean: np.ndarray) -> np.ndarray:
    """The means with each empty (NaN) bin filled by linear interpolation along r within its
    z column (held constant beyond the outermost filled bins): a mesh coarser than the bins
    leaves some of them empty."""
    out = mean.copy()
    for j in range(out.shape[1]):
        for k in range(out.shape[2]):
            col = out[:, j, k]
            ok = np.isfinite(col)
            if ok.any() and not ok.all():
                out[:, j, k] = np.interp(r_mid, r_mid[ok], col[ok])
    return out


def layer_edges(z: ArrayLike, z_lo: float, z_hi: float, min_width: float = 1e-6) -> np.ndarray:
    """Bin edges in z halfway between the distinct z of cell centres within [z_lo, z_hi]: on
    an extruded mesh each bin then holds exactly one layer of cells."""
    zs = np.unique(np.round(np.asarray(z, dtype=float) / min_width) * min_width)
    zs = zs[(zs >= z_lo) & (zs <= z_hi)]
    if zs.size < 2:
        raise ValueError(f"fewer than 2 layers of cells in z = {z_lo:g}..{z_hi:g}")
    mid = 0.5 * (zs[1:] + zs[:-1])
    return np.concatenate([[2 * zs[0] - mid[0]], mid, [2 * zs[-1] - mid[-1]]])

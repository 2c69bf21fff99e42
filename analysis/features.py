"""The flow-feature measures of a case, for the report: each read once, measured by its own
module, stored in the summary under its key (null with the reason in notes when an input is
missing), then tabulated and drawn.

The report calls three functions: ``measure`` (per case, into its summary), ``sections``
(markdown) and ``draw`` (figures), and ``compare`` for a coarser copy against a finer case.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from . import boundarylayer, featurefigures, measures, recirculation, streamrotation, walls
from .readers import MissingData, latest_sample_time, read_full_field, read_plane

KEYS = ("recirculation", "streamline_rotation")  # from the 3-D mean field
PLANE_KEYS = ("liner_boundary_layer", "wall_stats")


def _mean_field(case: Path, R: float, V_b: float):
    """The 3-D mean field (cell and point UMean) of the latest written time, in R and V_b."""
    mesh, t = read_full_field(case, fields=("UMean",))
    if "UMean" not in mesh.cell_data:
        raise MissingData(f"{case}: the latest written time ({t:g}) has no UMean (averaging "
                          "not started)")
    if R != 1.0:
        mesh = mesh.scale(1.0 / R)
    if V_b != 1.0:
        mesh.cell_data["UMean"] = np.asarray(mesh.cell_data["UMean"]) / V_b
        mesh.point_data["UMean"] = np.asarray(mesh.point_data["UMean"]) / V_b
    return mesh


def measure(case: Path, rec: dict, s: dict, notes: dict, why: dict, extra: dict,
            full_field: bool = True) -> None:
    """Every feature measure of one case into its summary ``s``; ``why`` gets the short
    reason of each null, ``extra`` what the figures need."""
    spec, der = rec["spec"], rec["derived"]
    R, V_b = spec["R"], der["V_b"]
    for key in KEYS + PLANE_KEYS:
        s[key] = None
    try:
        ws = walls.read_wall_stats(Path(case), V_b)
        s["wall_stats"], extra["yplus"] = ws.as_dict(), ws.faces
    except MissingData as exc:
        notes["wall_stats"], why["wall_stats"] = str(exc), "not written"
    try:
        s["liner_boundary_layer"], extra["bl_profiles"] = _boundary_layer(case, rec)
    except MissingData as exc:
        notes["liner_boundary_layer"], why["liner_boundary_layer"] = str(exc), "no UMean"
    if not full_field:
        for key in KEYS:
            notes[key] = "needs the 3-D mean field (UMean): not read (--no-full-field)"
            why[key] = "not read"
        return
    try:
        mesh = _mean_field(case, R, V_b)
    except MissingData as exc:
        for key in KEYS:
            notes[key] = f"needs the 3-D mean field UMean: {exc}"
            why[key] = "no UMean field"
        return
    geo = recirculation.Geometry(R=1.0, L_c=der["L_c"] / R, z_piston=der["z_piston"] / R)
    zones = recirculation.recirculation_zones(mesh, geo)
    s["recirculation"] = zones.as_dict()
    extra["recirculation"] = zones
    planes = rec["planes_z_over_R"]
    s["streamline_rotation"], extra["streamlines"] = _rotation(mesh, planes[0], planes[-1])


def _boundary_layer(case: Path, rec: dict) -> tuple[dict, dict]:
    """delta_99 and delta* of the liner's layer on z_1..z_6 from the planes' UMean, and the
    profiles (y, V) by plane."""
    spec, der = rec["spec"], rec["derived"]
    R, V_b = spec["R"], der["V_b"]
    t = latest_sample_time(case, "planes", need="UMean")
    planes, profiles = [], {}
    for k, z in enumerate(rec["planes_z_over_R"]):
        if k == 0:
            continue  # z_0 is the port edge: the liner starts there
        p = read_plane(case, f"z{k}", t)
        y, v = boundarylayer.ring_profile(p.xyz / R, p.area / R**2, p.fields["UMean"] / V_b)
        planes.append(boundarylayer.thickness(y, v, z=z).as_dict())
        profiles[f"z{k}"] = (y, v)
    return {"planes": planes, "estimate_delta_over_R": measures.boundary_layer_delta(spec["Re"]),
            "sample_time": float(t)}, profiles


def _rotation(mesh, z0: float, z6: float) -> tuple[dict, list[np.ndarray]]:
    """Streamline rotation from z0 to z6, traced and from the azimuthal means."""
    lines = streamrotation.trace(mesh, streamrotation.SEED_RADII, z0, z6)
    sized = mesh.compute_cell_sizes(length=False, area=False, volume=True)
    centres = np.asarray(mesh.cell_centers().points)
    # one bin per layer of cells in z (blockMesh extrudes the O-grid along z); in r, bins of
    # about the tiny mesh's radial cells (empty ones are filled along r)
    z_edges = streamrotation.layer_edges(centres[:, 2], z0 - 0.5, z6 + 0.5)
    r_mid, z_mid, mean = streamrotation.azimuthal_means(
        centres, np.abs(sized.cell_data["Volume"]), mesh.cell_data["UMean"],
        np.linspace(0.0, 1.0, 11), z_edges)
    out = []
    for r0, pts in zip(streamrotation.SEED_RADII, lines, strict=True):
        if pts.shape[0] < 2:
            rev, r_end, why = None, None, "no streamline from this seed (outside the mesh)"
        else:
            rev, r_end, why = streamrotation.revolutions_along(pts, z6)
        prof, why_prof = streamrotation.profile_revolutions(r_mid, z_mid, mean, r0, z0, z6)
        out.append(streamrotation.StreamlineRotation(
            r0, rev, r_end, float(pts[:, 2].max()) if pts.size else z0, why, prof,
            why_prof).as_dict())
    return {"z_start": z0, "z_end": z6, "lines": out}, lines


def sections(results, fmt: Callable[..., str]) -> list[str]:
    """Markdown sections of the feature measures, one table each."""
    lines = ["", "## Recirculation zones (mean V_z < 0)", "",
             "Connected regions of reversed mean axial flow in the 3-D mean field, largest "
             "first; lengths in R, volumes in R^3; the V_z = 0 contour is drawn on the mean "
             "meridional maps.", "",
             "| case | kind | volume | z (min-max) | r (min-max) | centroid (r, z) | "
             "circumference | min V_z |", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        rc = r.summary.get("recirculation")
        if rc is None:
            lines.append(f"| {r.name} | {fmt(None, why=r.why_null.get('recirculation'))} "
                         "| | | | | | |")
            continue
        for z in rc["zones"]:
            lines.append(
                f"| {r.name} | {z['kind']} | {fmt(z['volume'])} | {fmt(z['z_min'])} to "
                f"{fmt(z['z_max'])} | {fmt(z['r_min'])} to {fmt(z['r_max'])} | "
                f"({fmt(z['r_centroid'])}, {fmt(z['z_centroid'])}) | "
                f"{fmt(z['circumference_fraction'], 2)} | {fmt(z['Vz_min'])} |")
        lines.append(f"| {r.name} | total ({rc['small_zones']} zones under "
                     f"{fmt(rc['min_volume'])} not listed) | {fmt(rc['total_volume'])} "
                     "| | | | | |")
    lines += _wall_sections(results, fmt)
    lines += ["", "## Streamline rotation", "",
              "Revolutions about the axis of mean-flow streamlines from z_0 to z_6, seeded on "
              "z_0 at y = 0, x = r (VTK's RK45 tracer through the 3-D mean field), and the "
              "same from the azimuthal means (dtheta/dz = V_theta / (r V_z), dr/dz = "
              "V_r / V_z).", "",
              "| case | seed r | revolutions | r at z_6 | revolutions (azimuthal means) |",
              "|---|---|---|---|---|"]
    for r in results:
        sr = r.summary.get("streamline_rotation")
        if sr is None:
            lines.append(f"| {r.name} | {fmt(None, why=r.why_null.get('streamline_rotation'))}"
                         " | | | |")
            continue
        for ln in sr["lines"]:
            lines.append(
                f"| {r.name} | {fmt(ln['r_seed'])} | {fmt(ln['revolutions'], why=ln['reason'])}"
                f" | {fmt(ln['r_end'], why='-' if ln['reason'] else None)} | "
                f"{fmt(ln['revolutions_profile'], why=ln['reason_profile'])} |")
    return lines


def _wall_sections(results, fmt: Callable[..., str]) -> list[str]:
    lines = ["", "## Liner boundary layer", "",
             "delta_99 and displacement thickness delta* of the ring-averaged mean wall-parallel "
             "speed against the wall distance, in R; the estimate is 0.37 Re^(-1/5).", "",
             "| case | z/R | delta_99 | delta* | U_e | first cell y | delta_99 / estimate |",
             "|---|---|---|---|---|---|---|"]
    for r in results:
        bl = r.summary.get("liner_boundary_layer")
        if bl is None:
            lines.append(f"| {r.name} | {fmt(None, why=r.why_null.get('liner_boundary_layer'))}"
                         " | | | | | |")
            continue
        est = bl["estimate_delta_over_R"]
        for p in bl["planes"]:
            short = p["reason"].split(":")[0] if p["reason"] else None
            ratio = p["delta_99"] / est if p["delta_99"] is not None else None
            lines.append(f"| {r.name} | {fmt(p['z'])} | {fmt(p['delta_99'], why=short)} | "
                         f"{fmt(p['delta_star'], why=short)} | {fmt(p['U_e'])} | "
                         f"{fmt(p['y_first'])} | {fmt(ratio, why=short)} |")
    lines += ["", "## Wall shear stress and y+ of the first cells", "",
              "Area-weighted over each wall patch's faces; tau_w: the magnitude of the wall shear "
              "stress over V_b^2 (kinematic), "
              "c_f = 2 tau_w / V_b^2.", "",
              "| case | patch | y+ mean | y+ max | y+ > 1 | y+ > 5 | y+ > 30 | "
              "tau_w mean | tau_w max | c_f | fields |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        ws = r.summary.get("wall_stats")
        if ws is None:
            lines.append(f"| {r.name} | {fmt(None, why=r.why_null.get('wall_stats'))} "
                         "| | | | | | | | | |")
            continue
        for p in [*ws["patches"].values(), ws["all_walls"]]:
            f = p["yplus_fraction_above"] or {}
            lines.append(
                f"| {r.name} | {p['patch']} | {fmt(p['yplus_mean'])} | {fmt(p['yplus_max'])} | "
                f"{fmt(f.get('1'), 2)} | {fmt(f.get('5'), 2)} | {fmt(f.get('30'), 2)} | "
                f"{fmt(p['tau_mean'])} | {fmt(p['tau_max'])} | {fmt(p['cf_mean'])} | "
                f"{ws['source']} |")
    return lines


def draw(out: Path, results) -> list[tuple[str, str]]:
    """The feature measures' figures; (file name, caption) of each."""
    figs = []
    walled = {r.name: r for r in results if "bl_profiles" in r.extra or "yplus" in r.extra}
    if walled:
        featurefigures.plot_wall_layer(
            out / "wall_layer.png", {n: r.extra.get("bl_profiles", {}) for n, r in walled.items()},
            {n: r.extra.get("yplus", {}) for n, r in walled.items()},
            delta_estimate=next(iter(walled.values())).summary["boundary_layer_delta_over_R"])
        figs.append(("wall_layer.png", "Liner boundary layer (ring-averaged mean speed against "
                     "wall distance) and the distribution of y+ on each wall patch"))
    traced = {r.name: r.extra["streamlines"] for r in results if "streamlines" in r.extra}
    if traced:
        z = next(r.summary["streamline_rotation"] for r in results if r.name in traced)
        featurefigures.plot_streamline_rotation(out / "streamline_rotation.png", traced,
                                                streamrotation.SEED_RADII,
                                                (z["z_start"], z["z_end"]))
        figs.append(("streamline_rotation.png", "Azimuth of the mean-flow streamlines from "
                     "z_0 (revolutions) against z, by seed radius"))
    return figs


def compare(coarse, fine) -> dict:
    """Differences of the feature measures of a coarser copy against the finer case."""
    d: dict = {}
    a, b = coarse.summary.get("recirculation"), fine.summary.get("recirculation")
    if a and b:
        d["recirculation_volume_diff"] = a["total_volume"] - b["total_volume"]
    a, b = coarse.summary.get("streamline_rotation"), fine.summary.get("streamline_rotation")
    if a and b:
        for la, lb in zip(a["lines"], b["lines"], strict=True):
            if la["revolutions"] is not None and lb["revolutions"] is not None:
                d[f"revolutions_diff_r{la['r_seed']:g}"] = la["revolutions"] - lb["revolutions"]
    return d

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

from . import (
    boundarylayer,
    featurefigures,
    measures,
    planeseries,
    pod,
    recirculation,
    resolution,
    streamrotation,
    vortexmotion,
    walls,
)
from .readers import MissingData, latest_sample_time, read_full_field, read_plane, read_probe

KEYS = ("recirculation", "streamline_rotation", "resolution")  # from the 3-D mean field
PLANE_KEYS = ("liner_boundary_layer", "wall_stats", "vortex_core_motion", "pod",
              "resolution_planes", "monitor_turbulence")
CENTRE_METHOD = ("centroid of the axial vorticity at or above half its peak within 0.5 R of "
                 "the axis, weighted by vorticity times area")


def _mean_field(case: Path, R: float, V_b: float):
    """The 3-D mean field (cell and point UMean) of the latest written time, in R and V_b."""
    mesh, t = read_full_field(case, fields=("UMean", "UPrime2Mean", "kMean"))
    if "UMean" not in mesh.cell_data:
        raise MissingData(f"{case}: the latest written time ({t:g}) has no UMean (averaging "
                          "not started)")
    if R != 1.0:
        mesh = mesh.scale(1.0 / R)
    if V_b != 1.0:
        mesh.cell_data["UMean"] = np.asarray(mesh.cell_data["UMean"]) / V_b
        mesh.point_data["UMean"] = np.asarray(mesh.point_data["UMean"]) / V_b
        for name in ("UPrime2Mean", "kMean"):
            if name in mesh.cell_data:
                mesh.cell_data[name] = np.asarray(mesh.cell_data[name]) / V_b**2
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
    try:
        s["resolution_planes"], extra["resolution_planes"] = _resolution_planes(case, rec)
    except (MissingData, KeyError) as exc:
        notes["resolution_planes"], why["resolution_planes"] = str(exc), "no UPrime2Mean"
    try:
        s["monitor_turbulence"], extra["monitor"] = _monitor(case, rec)
    except (MissingData, ValueError) as exc:
        notes["monitor_turbulence"], why["monitor_turbulence"] = str(exc), "no window"
    try:
        s["vortex_core_motion"], s["pod"] = _series_measures(case, rec, extra)
    except MissingData as exc:
        for key in ("vortex_core_motion", "pod"):
            notes[key], why[key] = str(exc), "no plane series"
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
    try:
        s["resolution"] = _resolution_volume(mesh, rec)
    except MissingData as exc:
        notes["resolution"], why["resolution"] = str(exc), "no UPrime2Mean or kMean"


# how k_sgs is had, for the table (docs/measures.md and analysis.resolution say why)
SGS_HOW = {"MSM": "1.70 k_t (test-filter energy)"}


def _k_pair(fields: dict, model: str) -> tuple[np.ndarray, np.ndarray, str]:
    """(k_res, k_sgs, how) from sampled or cell fields holding UPrime2Mean and kMean."""
    for name in ("UPrime2Mean", "kMean"):
        if name not in fields:
            raise MissingData(f"no {name} (averaging not started, or not sampled)")
    k_res = resolution.resolved_k(fields["UPrime2Mean"])
    return (k_res, resolution.subgrid_k(fields["kMean"], model),
            SGS_HOW.get(model, "kMean (k equation)"))


def _resolution_volume(mesh, rec: dict) -> dict:
    """Pope's M over the cells of the whole domain and of the cylinder (r <= R, 0..L_c)."""
    model = rec["spec"]["model"]
    k_res, k_sgs, how = _k_pair(dict(mesh.cell_data), model)
    vol = np.abs(np.asarray(mesh.compute_cell_sizes(length=False, area=False)
                            .cell_data["Volume"]))
    c = np.asarray(mesh.cell_centers().points)
    cyl = (np.hypot(c[:, 0], c[:, 1]) <= 1.0) & (c[:, 2] >= 0) & (
        c[:, 2] <= rec["derived"]["L_c"] / rec["spec"]["R"])
    return {"domain": resolution.resolution_stats(k_res, k_sgs, vol, how).as_dict(),
            "cylinder": resolution.resolution_stats(k_res[cyl], k_sgs[cyl], vol[cyl],
                                                    how).as_dict()}


def _resolution_planes(case: Path, rec: dict) -> tuple[dict, dict]:
    """Pope's M on the sampled planes z_0..z_6 and the meridional plane (their faces)."""
    spec, der = rec["spec"], rec["derived"]
    R, V_b = spec["R"], der["V_b"]
    t = latest_sample_time(case, "planes", need="UMean")
    out, maps = {}, {}
    names = [f"z{k}" for k in range(len(rec["planes_z_over_R"]))] + ["meridional"]
    for name in names:
        p = read_plane(case, name, t)
        f = {k: v / V_b**2 for k, v in p.fields.items() if k in ("UPrime2Mean", "kMean")}
        k_res, k_sgs, how = _k_pair(f, spec["model"])
        out[name] = resolution.resolution_stats(k_res, k_sgs, p.area / R**2, how).as_dict()
        maps[name] = (p.xyz / R, resolution.pope_m(k_res, k_sgs))
    return out, maps


def _monitor(case: Path, rec: dict) -> tuple[dict, tuple]:
    """Turbulence intensity and spectrum of the monitor point over the averaging window."""
    spec, der = rec["spec"], rec["derived"]
    t, u = read_probe(case, "U")
    t_scale = spec["L_c"] / spec["V_b"]
    T = t / t_scale
    inside = (T >= spec["T_1"]) & (T <= spec["T_2"] + 1e-9)
    if inside.sum() < 4:
        raise MissingData(f"only {int(inside.sum())} monitor samples in the averaging window")
    tt = t[inside] * der["V_b"] / spec["R"]
    uu = u[inside] / der["V_b"]
    mt = resolution.monitor_turbulence(tt, uu)
    spectrum = resolution.monitor_spectrum(tt, uu) if mt.slope is not None else None
    return mt.as_dict(), (spectrum, mt)


def _series_measures(case: Path, rec: dict, extra: dict) -> tuple[dict, dict]:
    """Vortex-core motion and POD of the plane series z_1 and z_3."""
    spec, der = rec["spec"], rec["derived"]
    R, V_b = spec["R"], der["V_b"]
    motion: dict = {"method": CENTRE_METHOD}
    modes: dict = {}
    extra["series"] = {}
    for name in planeseries.SERIES_PLANES:
        ps = planeseries.read_plane_series(case, name)
        xyz, area, U = ps.xyz / R, ps.area / R**2, ps.U / V_b
        t = ps.t * V_b / R
        xc, yc = vortexmotion.centres(xyz, area, U)
        w = vortexmotion.wander(t, xc, yc)
        motion[name] = w.as_dict()
        decomposition = pod.snapshot_pod(U, area) if t.size >= 2 else None
        modes[name] = decomposition.summary() if decomposition else None
        spectrum = (vortexmotion.precession_spectrum(t, xc, yc) if w.St is not None
                    else None)
        extra["series"][name] = {"t": t, "xc": xc, "yc": yc, "spectrum": spectrum,
                                 "pod": decomposition, "xyz": xyz}
    return motion, modes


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
    lines += _series_sections(results, fmt)
    lines += _resolution_sections(results, fmt)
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


def _resolution_sections(results, fmt: Callable[..., str]) -> list[str]:
    lines = ["", "## Resolution: Pope's M = k_sgs / (k_res + k_sgs)", "",
             "k_res = tr(UPrime2Mean) / 2 resolved, k_sgs modelled (how: last column); the "
             "share of the volume (or plane area) with M above 0.2, where less than 80 % of the "
             "energy is resolved (Pope 2004). Energies in V_b^2.", "",
             "| case | region | M > 0.2 | M mean | M max | k_res mean | k_sgs mean | k_sgs |",
             "|---|---|---|---|---|---|---|---|"]

    def row(name, region, d):
        lines.append(f"| {name} | {region} | {fmt(d['volume_fraction_M_above'], 2)} | "
                     f"{fmt(d['M_volume_mean'], 2)} | {fmt(d['M_max'], 2)} | "
                     f"{fmt(d['k_res_volume_mean'])} | {fmt(d['k_sgs_volume_mean'])} | "
                     f"{d['sgs_estimate']} |")

    for r in results:
        vol, pl = r.summary.get("resolution"), r.summary.get("resolution_planes")
        if vol is None:
            lines.append(f"| {r.name} | volume | {fmt(None, why=r.why_null.get('resolution'))}"
                         " | | | | | |")
        else:
            row(r.name, "whole domain", vol["domain"])
            row(r.name, "cylinder", vol["cylinder"])
        if pl is None:
            lines.append(f"| {r.name} | planes | "
                         f"{fmt(None, why=r.why_null.get('resolution_planes'))} | | | | | |")
        else:
            for name, d in pl.items():
                row(r.name, f"plane {name}", d)
    lines += ["", "## Monitor point: turbulence", "",
              "Over the averaging window: k = (sum of the components' variances) / 2, "
              "intensity (2 k / 3)^(1/2) / |<U>|, and the log-log slope of the Welch spectrum "
              "of k over 0.1-0.5 of the Nyquist frequency (Kolmogorov: -5/3).", "",
              "| case | samples | k | intensity | spectral slope | band (V_b / R) |",
              "|---|---|---|---|---|---|"]
    for r in results:
        mt = r.summary.get("monitor_turbulence")
        if mt is None:
            lines.append(f"| {r.name} | {fmt(None, why=r.why_null.get('monitor_turbulence'))}"
                         " | | | | |")
            continue
        band = (f"{fmt(mt['f_lo'])}-{fmt(mt['f_hi'])}" if mt["f_lo"] is not None else "-")
        lines.append(f"| {r.name} | {mt['samples']} | {fmt(mt['k'])} | {fmt(mt['intensity'])}"
                     f" | {fmt(mt['slope'], why=mt['reason'])} | {band} |")
    return lines


def _series_sections(results, fmt: Callable[..., str]) -> list[str]:
    lines = ["", "## Vortex-core motion", "",
             f"Vortex centre of each plane sample: the {CENTRE_METHOD}. Wander about the mean "
             "centre (in R) and the dominant frequency of the centre's motion from a Welch "
             "spectrum, as St = f 2R / V_b (positive: precession in the sense of the swirl).",
             "", "| case | plane | samples | mean centre (x, y) | mean offset | rms wander | "
             "max wander | St | St resolution |", "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        vm = r.summary.get("vortex_core_motion")
        if vm is None:
            lines.append(f"| {r.name} | {fmt(None, why=r.why_null.get('vortex_core_motion'))}"
                         " | | | | | | | |")
            continue
        for name in planeseries.SERIES_PLANES:
            w = vm[name]
            lines.append(
                f"| {r.name} | {name} | {w['samples']} | ({fmt(w['mean_centre'][0])}, "
                f"{fmt(w['mean_centre'][1])}) | {fmt(w['mean_offset'])} | "
                f"{fmt(w['rms_radius'])} | {fmt(w['max_radius'])} | "
                f"{fmt(w['St'], why=w['reason'])} | {fmt(w['St_resolution'], why='-')} |")
    lines += ["", "## POD of the plane series", "",
              "Snapshot POD of the velocity fluctuations (three components) on z_1 and z_3: "
              "each mode's share of the fluctuation energy on the plane.", "",
              "| case | plane | samples | mode 1 | 2 | 3 | 4 | 5 | 6 | first 6 |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        pd = r.summary.get("pod")
        if pd is None:
            lines.append(f"| {r.name} | {fmt(None, why=r.why_null.get('pod'))} | | | | | | | "
                         "| |")
            continue
        for name in planeseries.SERIES_PLANES:
            d = pd[name]
            if d is None:
                lines.append(f"| {r.name} | {name} | {fmt(None, why='under 2 samples')} | "
                             "| | | | | | |")
                continue
            e = (d["energy_fraction"] + [None] * 6)[:6]
            lines.append(f"| {r.name} | {name} | {d['samples']} | "
                         + " | ".join(fmt(x, 2) for x in e)
                         + f" | {fmt(sum(x for x in e if x is not None), 3)} |")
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
    for r in results:
        maps = r.extra.get("resolution_planes")
        if maps:
            from . import figures

            xyz, m = maps["meridional"]
            fn = f"{r.name}_meridional_pope_M.png"
            figures.plot_meridional_map(out / fn, xyz[:, 0], xyz[:, 2], m, cmap="magma",
                                        title=f"{r.name}: Pope's M, y = 0", label="M",
                                        vmin=0.0, vmax=1.0)
            figs.append((fn, f"{r.name}: Pope's M = k_sgs / (k_res + k_sgs) on the meridional "
                         "plane"))
            fn = f"{r.name}_planes_pope_M.png"
            featurefigures.plot_plane_maps(out / fn, {k: v for k, v in maps.items()
                                                     if k != "meridional"}, r.name)
            figs.append((fn, f"{r.name}: Pope's M on the planes z_0..z_6"))
    mon = {r.name: r.extra["monitor"] for r in results
           if r.extra.get("monitor") and r.extra["monitor"][0] is not None}
    if mon:
        featurefigures.plot_monitor_spectra(out / "monitor_spectrum.png", mon)
        figs.append(("monitor_spectrum.png", "Spectrum of the monitor point's fluctuation "
                     "energy, with a -5/3 line"))
    series = {r.name: r.extra["series"] for r in results if r.extra.get("series")}
    for name, by_plane in series.items():
        for plane, d in by_plane.items():
            _csv(out / f"{name}_vortex_centre_{plane}.csv", ["t", "x_c", "y_c"],
                 zip(d["t"], d["xc"], d["yc"], strict=True))
            if d["pod"] is not None:
                a = d["pod"].coefficients
                _csv(out / f"{name}_pod_{plane}.csv", ["t", "a_1", "a_2"],
                     zip(d["t"], a[:, 0], a[:, 1] if a.shape[1] > 1 else 0 * a[:, 0],
                         strict=True))
        featurefigures.plot_vortex_motion(out / f"{name}_vortex_motion.png", by_plane, name)
        figs.append((f"{name}_vortex_motion.png", f"{name}: vortex centre in time on z_1 and "
                     "z_3, and the spectrum of its motion"))
        if any(d["pod"] is not None for d in by_plane.values()):
            featurefigures.plot_pod(out / f"{name}_pod.png", by_plane, name)
            figs.append((f"{name}_pod.png", f"{name}: POD modes 1-4 on z_1 and z_3 (axial "
                         "component in colour, in-plane arrows) and the first pair's time "
                         "coefficients"))
    traced = {r.name: r.extra["streamlines"] for r in results if "streamlines" in r.extra}
    if traced:
        z = next(r.summary["streamline_rotation"] for r in results if r.name in traced)
        featurefigures.plot_streamline_rotation(out / "streamline_rotation.png", traced,
                                                streamrotation.SEED_RADII,
                                                (z["z_start"], z["z_end"]))
        figs.append(("streamline_rotation.png", "Azimuth of the mean-flow streamlines from "
                     "z_0 (revolutions) against z, by seed radius"))
    return figs


def _csv(path: Path, header: list[str], rows) -> None:
    import csv

    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in rows:
            w.writerow([f"{float(v):.8g}" for v in row])


def compare(coarse, fine) -> dict:
    """Differences of the feature measures of a coarser copy against the finer case."""
    d: dict = {}
    a, b = coarse.summary.get("recirculation"), fine.summary.get("recirculation")
    if a and b:
        d["recirculation_volume_diff"] = a["total_volume"] - b["total_volume"]
    a, b = coarse.summary.get("resolution"), fine.summary.get("resolution")
    if a and b and None not in (a["cylinder"]["volume_fraction_M_above"],
                                b["cylinder"]["volume_fraction_M_above"]):
        d["M_above_0.2_cylinder_diff"] = (a["cylinder"]["volume_fraction_M_above"]
                                          - b["cylinder"]["volume_fraction_M_above"])
    a, b = coarse.summary.get("wall_stats"), fine.summary.get("wall_stats")
    if a and b and "liner" in a["patches"] and "liner" in b["patches"]:
        ya, yb = a["patches"]["liner"]["yplus_mean"], b["patches"]["liner"]["yplus_mean"]
        if ya is not None and yb is not None:
            d["yplus_liner_mean_diff"] = ya - yb
    a, b = coarse.summary.get("vortex_core_motion"), fine.summary.get("vortex_core_motion")
    if a and b:
        for name in planeseries.SERIES_PLANES:
            if a[name]["St"] is not None and b[name]["St"] is not None:
                d[f"St_{name}_diff"] = a[name]["St"] - b[name]["St"]
    a, b = coarse.summary.get("streamline_rotation"), fine.summary.get("streamline_rotation")
    if a and b:
        for la, lb in zip(a["lines"], b["lines"], strict=True):
            if la["revolutions"] is not None and lb["revolutions"] is not None:
                d[f"revolutions_diff_r{la['r_seed']:g}"] = la["revolutions"] - lb["revolutions"]
    return d

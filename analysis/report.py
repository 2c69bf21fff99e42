"""Measure every case of a report, then write summary.json, CSV files, figures and report.md.

Each measure is taken from the latest sampled time that holds the mean fields (UMean); a
measure whose input is missing is null in summary.json with its reason in `notes`, never a
made-up number.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import outdirs

from . import corefit, facelayers, features, figures, measures
from .cylindrical import vortex_centre_line
from .readers import (
    DamagedData,
    MissingData,
    case_record,
    damaged,
    fluid_volume,
    latest_sample_time,
    read_line,
    read_plane,
    read_probe,
    run_record,
    sample_times,
)

PROFILE_LINES = ("z1", "z3", "z5")
# Fits use the profile within this radius of the vortex centre (the wall layer is left out).
FIT_RADIUS = 0.9
CENTRE_HALF_WIDTH = 0.15


class ReportError(RuntimeError):
    pass


@dataclass
class CaseResult:
    name: str
    path: Path
    summary: dict
    profiles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=dict)
    fits: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    series: tuple[np.ndarray, np.ndarray] | None = None
    meridional: dict[str, np.ndarray] | None = None
    # the reason of a null value in a few words, for its table cell (the full one is in notes)
    why_null: dict[str, str] = field(default_factory=dict)
    extra: dict = field(default_factory=dict)  # the feature measures' records, for figures


def _finite(x: float | None) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def measure_case(case: Path, name: str | None = None, full_field: bool = True) -> CaseResult:
    case = Path(case)
    rec = case_record(case)
    spec, der = rec["spec"], rec["derived"]
    R, V_b = spec["R"], der["V_b"]
    t_scale = spec["L_c"] / spec["V_b"]
    name = name or case.name
    notes: dict[str, str] = {}
    s: dict = {
        "path": str(case.resolve()),
        "opening": spec["opening"],
        "model": spec["model"],
        "mesh": spec["mesh"] if spec.get("resolution") is None else "custom",
        "cells": der["cells"],
        "fluid_volume": fluid_volume(rec),  # with cells, the mean cell size of a mesh
        "Re": spec["Re"],
        "S_d": der["S_d"],
        "planes_z_over_R": rec["planes_z_over_R"],
        "swirl_number": None,
        "F_zz_norm": None,
        "F_theta_z_norm": None,
        "lamb_oseen": {k: None for k in PROFILE_LINES},
        "solid_body": {k: None for k in PROFILE_LINES},
        "better_fit": {k: None for k in PROFILE_LINES},
        "vortex_centre_x_over_R": {k: None for k in PROFILE_LINES},
        "centre_slope": {k: None for k in PROFILE_LINES},
        "axial_vorticity_centre": {k: None for k in PROFILE_LINES},
        "Vz_axis_over_max": {k: None for k in PROFILE_LINES},  # V_z on the vortex axis / max
        "swirl_number_sem": None,
        "F_theta_z_turb_norm": None,  # the resolved fluctuations' share of F_theta_z
        "plane_area_norm": None,  # cut area / pi R^2 per plane
        "volume_flux_norm": None,  # mean field's volume flux / (pi R^2 V_b) per plane
        "nut_over_nu": None,  # area mean of the averaged subgrid viscosity per plane / nu
        "nut_over_nu_regions": None,  # the same on the meridional plane, by region
        "separation_length_over_R": None,
        "separation_zone_over_R": None,
        "stat_error": None,
        "boundary_layer_delta_over_R": measures.boundary_layer_delta(spec["Re"]),
        "averaging_window": None,
        "sample_time": None,
        "cost": None,
        "notes": notes,
    }
    result = CaseResult(name, case, s)

    # -- the mean field's sample time and the averaging window actually covered
    try:
        t_mean = latest_sample_time(case, "planes", need="UMean")
        s["sample_time"] = float(t_mean)
        t1 = spec["T_1"]
        s["averaging_window"] = {"T_1": t1, "T_2": float(t_mean) / t_scale}
    except MissingData as exc:
        t_mean = None
        notes["averaging_window"] = str(exc)

    # -- planes: S(z) and fluxes from the mean field
    if t_mean is not None:
        S, fzz, ftz, nut, ftz_turb, qn, an = [], [], [], [], [], [], []
        for k in range(len(rec["planes_z_over_R"])):
            try:
                p = read_plane(case, f"z{k}", t_mean)
                U = p.fields["UMean"]
                # self-checks of the cut: its area and the mean field's volume flux, both 1
                # for an exact cut (continuity); their error bounds that of the fluxes
                an.append(_finite(float(np.sum(p.area)) / (np.pi * R**2)))
                qn.append(_finite(float(np.sum(U[:, 2] * p.area)) / (np.pi * R**2 * V_b)))
                if "UPrime2Mean" in p.fields:
                    ftz_turb.append(_finite(measures.flux_thetaz_resolved_turbulent_norm(
                        p.xyz, p.area, p.fields["UPrime2Mean"], R=R, V_b=V_b)))
                if "nutMean" in p.fields:  # the subgrid viscosity the model carried
                    nut.append(_finite(float(np.sum(p.fields["nutMean"] * p.area)
                                             / np.sum(p.area) / der["nu"])))
                S.append(_finite(measures.swirl_number(p.xyz, p.area, U, R=R)))
                fzz.append(_finite(measures.flux_zz_norm(p.xyz, p.area, U, R=R, V_b=V_b)))
                ftz.append(_finite(measures.flux_thetaz_norm(p.xyz, p.area, U, R=R, V_b=V_b)))
            except (MissingData, KeyError) as exc:
                S.append(None)
                fzz.append(None)
                ftz.append(None)
                notes[f"plane_z{k}"] = str(exc)
        s["swirl_number"], s["F_zz_norm"], s["F_theta_z_norm"] = S, fzz, ftz
        s["nut_over_nu"] = nut if len(nut) == len(S) else None
        s["F_theta_z_turb_norm"] = ftz_turb if len(ftz_turb) == len(S) else None
        s["plane_area_norm"] = an if len(an) == len(S) else None
        s["volume_flux_norm"] = qn if len(qn) == len(S) else None
        s["swirl_number_sem"] = swirl_sampling_error(case, rec, spec, t_scale, notes)
        faces = face_layer_fluxes(case, rec, spec, der, t_mean, t_scale, notes)
        if faces is not None:
            # The face layers keep continuity (their volume flux is the inflow's to a
            # fraction of a per cent), the cuts do not: the layers' fluxes are the measure,
            # the cuts' are kept under "cut" for comparison.
            s["cut"] = {k: s[k] for k in ("swirl_number", "F_zz_norm", "F_theta_z_norm",
                                          "volume_flux_norm", "plane_area_norm",
                                          "swirl_number_sem", "F_theta_z_turb_norm")}
            s.update(faces)
            s["flux_source"] = "face layers"
        else:
            s["flux_source"] = "cuts"
    else:
        for key in ("swirl_number", "F_zz_norm", "F_theta_z_norm"):
            notes[key] = "no mean field sampled yet (the run has not reached T_1)"

    # -- profiles at z1, z3, z5: vortex centre, shift, fits
    t_line = None
    try:
        t_line = latest_sample_time(case, "lines", need="UMean")
    except MissingData as exc:
        notes["profiles"] = str(exc)
    for key in PROFILE_LINES:
        if t_line is None:
            continue
        try:
            ln = read_line(case, key, t_line)
            x = ln.coord / R
            U = ln.fields["UMean"] / V_b
            vz, uy = U[:, 2], U[:, 1]
            try:
                x0 = vortex_centre_line(x, uy)
            except Exception as exc:  # no zero crossing near the axis
                x0 = 0.0
                notes[f"vortex_centre_{key}"] = f"not found ({exc}); profile not shifted"
            s["vortex_centre_x_over_R"][key] = _finite(x0)
            xs = x - x0
            result.profiles[key] = (xs, vz, uy)
            core = corefit.lamb_oseen_core(xs, uy, r_max=FIT_RADIUS)
            fit = measures.better_fit(xs, uy, r_max=FIT_RADIUS,
                                      lamb_oseen_fit=(core.Omega_fit, core.c_fit, core.rms_fit))
            s["lamb_oseen"][key] = corefit.summary_entry(core)
            s["solid_body"][key] = {"Omega": _finite(fit.Omega_solid_body),
                                    "rms": _finite(fit.rms_solid_body)}
            # without a core the Lamb-Oseen fit is no candidate: solid-body rotation is left
            s["better_fit"][key] = fit.better if core.found else "solid_body"
            if core.found:
                xf = np.linspace(-FIT_RADIUS, FIT_RADIUS, 181)
                result.fits[key] = (xf, measures.lamb_oseen(xf, fit.Omega_lamb_oseen, fit.c))
            else:
                notes[f"lamb_oseen_{key}"] = core.reason or ""
                result.why_null[f"lamb_oseen_{key}"] = core.short or ""
            slope = measures.centre_slope(xs, uy, CENTRE_HALF_WIDTH)
            s["centre_slope"][key] = _finite(slope)
            s["axial_vorticity_centre"][key] = _finite(measures.axial_vorticity_from_slope(slope))
            s["Vz_axis_over_max"][key] = _finite(measures.axis_over_max(xs, vz))
        except (MissingData, KeyError, ValueError) as exc:
            notes[f"profile_{key}"] = str(exc)

    # -- separation zone next to the liner
    if t_line is not None:
        try:
            wl = read_line(case, "wall", t_line)
            zone = measures.separation_length(wl.coord / R, wl.fields["UMean"][:, 2])
            s["separation_length_over_R"] = _finite(zone.length)
            s["separation_zone_over_R"] = {"start": _finite(zone.start), "end": _finite(zone.end)}
        except (MissingData, KeyError, ValueError) as exc:
            notes["separation_length_over_R"] = str(exc)

    # -- statistical error of the mean from the monitor point (axial component)
    try:
        t, u = read_probe(case, "U")
        T = t / t_scale
        result.series = (T, u)
        if s["averaging_window"] is None:
            raise MissingData("no averaging window yet")
        a, b = s["averaging_window"]["T_1"], min(s["averaging_window"]["T_2"], T[-1])
        inside = (T >= a) & (T <= b)
        if inside.sum() < 20 or b <= a:
            raise MissingData(f"only {int(inside.sum())} monitor samples in T = [{a:g}, {b:g}]")
        eps, tau = measures.statistical_error(T, u[:, 2], a, b)
        s["stat_error"] = {"eps": _finite(eps), "tau": _finite(tau), "tau_units": "T",
                           "signal": "U_z at the monitor point", "samples": int(inside.sum())}
    except (MissingData, ValueError) as exc:
        notes["stat_error"] = str(exc)

    # -- the meridional plane, instantaneous and mean
    try:
        t_any = latest_sample_time(case, "planes")
        mp = read_plane(case, "meridional", t_any)
        result.meridional = {"x": mp.xyz[:, 0] / R, "z": mp.xyz[:, 2] / R,
                             "U": mp.fields.get("U"), "UMean": mp.fields.get("UMean")}
        if "nutMean" in mp.fields:
            s["nut_over_nu_regions"] = nut_regions(mp.xyz / R, mp.area,
                                                   mp.fields["nutMean"] / der["nu"])
    except MissingData as exc:
        notes["meridional"] = str(exc)

    # -- flow features: recirculation zones, ... (analysis.features)
    features.measure(case, rec, s, notes, result.why_null, result.extra, full_field)

    # -- cost
    try:
        run = run_record(case)
    except DamagedData as exc:
        run = None
        notes["cost"] = str(exc)
    if run is not None:
        tot = run.get("total", run)
        s["cost"] = {"steps": tot["steps"], "cpu_s": tot["cpu_s"], "wall_s": tot["wall_s"],
                     "ranks": run["ranks"]}
    elif "cost" not in notes:
        notes["cost"] = "no run.json (the case was not run with `python -m foamcases run`)"
    return result


# Regions of the meridional plane (x, z in R): where the swirl enters, and the cylinder.
NUT_REGIONS = {
    "inlet_r_gt_R": lambda r, z: r > 1.0,
    "liner_band_z_0_3": lambda r, z: (r > 0.9) & (r <= 1.0) & (z > 0.0) & (z < 3.0),
    "cylinder_z_0_2": lambda r, z: (r <= 1.0) & (z > 0.0) & (z < 2.0),
    "cylinder_z_gt_2": lambda r, z: (r <= 1.0) & (z >= 2.0),
}


def nut_regions(xyz: np.ndarray, area: np.ndarray, nut: np.ndarray) -> dict[str, float | None]:
    """Area means of nu_t / nu over the regions of NUT_REGIONS on the meridional plane."""
    r, z = np.abs(xyz[:, 0]), xyz[:, 2]
    out: dict[str, float | None] = {}
    for name, sel in NUT_REGIONS.items():
        m = sel(r, z)
        out[name] = _finite(float(np.sum(nut[m] * area[m]) / np.sum(area[m]))) if m.any() else None
    return out


def swirl_sampling_error(case: Path, rec: dict, spec: dict, t_scale: float,
                         notes: dict) -> dict | None:
    """Standard error of the mean S per plane from the instantaneous S of the plane samples
    written inside the averaging window (one per write interval, taken as independent: the
    write interval is checked against the monitor point's integral time in the report)."""
    R = spec["R"]
    times = [t for t in sample_times(case, "planes")
             if spec["T_1"] < float(t) / t_scale <= spec["T_2"] + 1e-9]
    if len(times) < 3:
        notes["swirl_number_sem"] = f"only {len(times)} plane samples in the window (need 3)"
        return None
    sem, mean_inst, r1s = [], [], []
    skipped: list[str] = []
    for k in range(len(rec["planes_z_over_R"])):
        vals = []
        for t in times:
            try:
                p = read_plane(case, f"z{k}", t)
                vals.append(measures.swirl_number(p.xyz, p.area, p.fields["U"], R=R))
            except DamagedData as exc:
                skipped.append(str(exc))
            except (MissingData, KeyError):
                continue
        v = np.array([x for x in vals if np.isfinite(x)])
        ok = len(v) >= 3
        e, r1 = measures.mean_standard_error(v) if ok else (None, None)
        sem.append(_finite(e) if ok else None)
        r1s.append(_finite(r1) if ok else None)
        mean_inst.append(_finite(float(v.mean())) if ok else None)
    if skipped:
        notes["swirl_number_sem_skipped"] = "; ".join(skipped)
    return {"sem": sem, "lag1_correlation": r1s, "mean_of_samples": mean_inst,
            "samples": len(times), "interval_T": (float(times[1]) - float(times[0])) / t_scale}


def _damaged(path: Path, exc: Exception) -> DamagedData:
    """The reader's error naming the file (facelayers' own messages may not)."""
    if str(path) in str(exc) or (isinstance(exc, MissingData) and not path.exists()):
        return DamagedData(str(exc) if str(path) in str(exc) else f"{path} missing")
    return damaged(path, exc)


def face_layer_fluxes(case: Path, rec: dict, spec: dict, der: dict, t_mean: str,
                      t_scale: float, notes: dict) -> dict | None:
    """S, the momentum fluxes and the volume flux on the layer of mesh faces nearest each
    plane (analysis.facelayers), from the reconstructed fields of the case's time folders;
    None (with the reason in notes) where the case has no such fields."""
    R, V_b = spec["R"], der["V_b"]
    where = Path(case) / "constant/polyMesh"
    try:
        mesh = facelayers.read_polymesh(case)
        ncell = mesh.cell_centres.shape[0]
        layers = [facelayers.face_layer(mesh, z * R) for z in rec["planes_z_over_R"]]
        where = Path(case) / t_mean / "UMean"
        U = facelayers.read_internal_field(where, ncell)
    except (MissingData, OSError, ValueError, KeyError) as exc:
        # not written (a decomposed-only case), or cut short or damaged: named either way
        notes["face_layers"] = f"fluxes from the cuts: {_damaged(where, exc)}"
        return None
    out: dict = {"face_layer_z_over_R": [lay.z / R for lay in layers]}
    S, fzz, ftz, qn, an = [], [], [], [], []
    for lay in layers:
        p = facelayers.layer_plane(mesh, lay, {"UMean": U})
        Um = p.fields["UMean"]
        an.append(_finite(float(np.sum(p.area)) / (np.pi * R**2)))
        qn.append(_finite(float(np.sum(Um[:, 2] * p.area)) / (np.pi * R**2 * V_b)))
        S.append(_finite(measures.swirl_number(p.xyz, p.area, Um, R=R)))
        fzz.append(_finite(measures.flux_zz_norm(p.xyz, p.area, Um, R=R, V_b=V_b)))
        ftz.append(_finite(measures.flux_thetaz_norm(p.xyz, p.area, Um, R=R, V_b=V_b)))
    out.update(swirl_number=S, F_zz_norm=fzz, F_theta_z_norm=ftz, volume_flux_norm=qn,
               plane_area_norm=an)
    # Sampling error from the instantaneous U of every time folder in the window.
    times = [t for t in sample_times(case, "planes")
             if spec["T_1"] < float(t) / t_scale <= spec["T_2"] + 1e-9
             and (Path(case) / t / "U").exists()]
    if len(times) < 3:
        notes["swirl_number_sem"] = (f"only {len(times)} time folders with U in the window "
                                     "(need 3)")
        out["swirl_number_sem"] = None
        return out
    inst = np.full((len(times), len(layers)), np.nan)
    skipped = []
    for i, t in enumerate(times):
        try:
            u = facelayers.read_internal_field(Path(case) / t / "U", ncell)
        except (MissingData, OSError, ValueError, KeyError) as exc:
            # a folder being written, or damaged: its sample is left out, with the reason
            skipped.append(str(_damaged(Path(case) / t / "U", exc)))
            continue
        for k, lay in enumerate(layers):
            p = facelayers.layer_plane(mesh, lay, {"U": u})
            inst[i, k] = measures.swirl_number(p.xyz, p.area, p.fields["U"], R=R)
    if skipped:
        notes["swirl_number_sem_skipped"] = "; ".join(skipped)
    sem, r1s, mean_inst = [], [], []
    for k in range(len(layers)):
        v = inst[:, k][np.isfinite(inst[:, k])]
        ok = len(v) >= 3
        e, r1 = measures.mean_standard_error(v) if ok else (None, None)
        sem.append(_finite(e) if ok else None)
        r1s.append(_finite(r1) if ok else None)
        mean_inst.append(_finite(float(v.mean())) if ok else None)
    out["swirl_number_sem"] = {
        "sem": sem, "lag1_correlation": r1s, "mean_of_samples": mean_inst,
        "samples": len(times), "interval_T": (float(times[1]) - float(times[0])) / t_scale}
    return out


# ---------------------------------------------------------------------------------------
def _write_csv(path: Path, header: list[str], rows) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow(["" if v is None else (f"{v:.8g}" if isinstance(v, float) else v)
                        for v in r])


def _fmt(v, nd: int = 3, why: str | None = None) -> str:
    """A number for a table; a missing one as null, with its reason where it has one."""
    if v is None:
        return f"null ({why})" if why else "null"
    if isinstance(v, float):
        return f"{v:.{nd}g}"
    return str(v)


def compare(results: list[CaseResult]) -> list[dict]:
    """For each case that is a coarser copy of another (same opening and model, fewer cells),
    the difference of S(z) and of the profiles against the finest such case."""
    out = []
    for r in results:
        s = r.summary
        peers = [q for q in results if q is not r and q.summary["opening"] == s["opening"]
                 and q.summary["model"] == s["model"] and q.summary["cells"] > s["cells"]]
        if not peers:
            continue
        fine = max(peers, key=lambda q: q.summary["cells"])
        d: dict = {"case": r.name, "against": fine.name}
        a, b = s["swirl_number"], fine.summary["swirl_number"]
        if a and b:
            diffs = [abs(x - y) for x, y in zip(a, b, strict=True)
                     if x is not None and y is not None]
            d["S_max_abs_diff"] = max(diffs) if diffs else None
        for key in PROFILE_LINES:
            if key in r.profiles and key in fine.profiles:
                xc, vzc, vtc = r.profiles[key]
                xf, vzf, vtf = fine.profiles[key]
                grid = np.linspace(max(xc.min(), xf.min()), min(xc.max(), xf.max()), 101)
                d[f"{key}_Vz_rms_diff"] = float(np.sqrt(np.mean(
                    (np.interp(grid, xc, vzc) - np.interp(grid, xf, vzf)) ** 2)))
                d[f"{key}_Vtheta_rms_diff"] = float(np.sqrt(np.mean(
                    (np.interp(grid, xc, vtc) - np.interp(grid, xf, vtf)) ** 2)))
        d.update(features.compare(r, fine))
        out.append(d)
    return out


def write_report(cases: list[Path], out: Path, force: bool = False,
                 full_field: bool = True) -> dict:
    """Measure the cases and write the report into out. Everything is written into a
    temporary sibling that takes out's place at the end (outdirs.replacing), so a failure
    part-way leaves an old report whole and no partial one. An existing out is replaced only
    with force and only if it is an analysis report; a directory holding a case never."""
    target = Path(out).expanduser().resolve()
    for c in cases:
        c = Path(c).resolve()
        if c == target or target in c.parents:
            raise ReportError(f"--out {out} holds the case {c} that the report is on: choose "
                              "another directory")
    try:
        with outdirs.replacing(out, "--out", "analysis", force) as tmp:
            return write_report_into(cases, tmp, full_field)
    except outdirs.OutDirError as exc:
        raise ReportError(str(exc)) from None


def write_report_into(cases: list[Path], out: Path, full_field: bool = True) -> dict:
    """The report's files in the existing directory out, its marker first."""
    out = Path(out)
    (out / outdirs.REPORT_MARKER).write_text(json.dumps(
        {"tool": "analysis", "cases": [str(Path(c).resolve()) for c in cases]}) + "\n")
    names = [Path(c).resolve().name for c in cases]
    if len(set(names)) != len(names):  # same folder name in two places: make them unique
        names = [f"{Path(c).resolve().parent.name}_{Path(c).resolve().name}" for c in cases]
    results = [measure_case(Path(c), n, full_field=full_field)
               for c, n in zip(cases, names, strict=True)]
    summary = {r.name: r.summary for r in results}
    comparison = compare(results)

    # -- CSV
    for r in results:
        s = r.summary
        if s["swirl_number"] is not None:
            # where the fluxes were integrated: the face layer's z, else the plane's
            zs = s.get("face_layer_z_over_R") or s["planes_z_over_R"]
            _write_csv(out / f"{r.name}_swirl.csv",
                       ["plane_z_over_R", "z_over_R", "S", "F_zz_norm", "F_theta_z_norm"],
                       zip(s["planes_z_over_R"], zs, s["swirl_number"], s["F_zz_norm"],
                           s["F_theta_z_norm"], strict=True))
        for key, (x, vz, vt) in r.profiles.items():
            _write_csv(out / f"{r.name}_profile_{key}.csv",
                       ["x_over_R_shifted", "Vz_over_Vb", "Vtheta_over_Vb"], zip(x, vz, vt,
                                                                              strict=True))
        if r.series is not None:
            T, u = r.series
            _write_csv(out / f"{r.name}_monitor_U.csv", ["T", "Ux", "Uy", "Uz"],
                       ([t, *row] for t, row in zip(T, u, strict=True)))

    # -- figures
    figs: list[tuple[str, str]] = []
    prof = {r.name: r.profiles for r in results if r.profiles}
    if prof:
        figures.plot_profiles(out / "profiles.png", prof,
                              fits={r.name: r.fits for r in results if r.fits},
                              planes=[k for k in PROFILE_LINES if any(k in p for p in
                                                                      prof.values())])
        figs.append(("profiles.png", "Mean axial and tangential profiles at z_1, z_3, z_5 "
                                     "(shifted to the vortex centre), Lamb-Oseen fits dashed"))
    sw = [r for r in results if r.summary["swirl_number"] is not None]
    if sw:
        def arr(v):
            return np.array([np.nan if x is None else x for x in v], dtype=float)

        figures.plot_swirl(out / "swirl.png",
                           {r.name: r.summary.get("face_layer_z_over_R")
                            or r.summary["planes_z_over_R"] for r in sw},
                           {r.name: arr(r.summary["swirl_number"]) for r in sw},
                           {r.name: arr(r.summary["F_zz_norm"]) for r in sw},
                           {r.name: arr(r.summary["F_theta_z_norm"]) for r in sw},
                           S_d=sw[0].summary["S_d"])
        figs.append(("swirl.png", "Swirl number and normalised momentum fluxes against z/R"))
    ser = {r.name: r for r in results if r.series is not None}
    if ser:
        for name, r in ser.items():
            T, u = r.series
            win = r.summary["averaging_window"]
            figures.plot_series(out / f"{name}_monitor.png", T,
                                {"U_x": u[:, 0], "U_y": u[:, 1], "U_z": u[:, 2]},
                                window=(win["T_1"], win["T_2"]) if win else None,
                                title=f"{name}: monitor point (0.27 R, 0, 0.55 R)")
            figs.append((f"{name}_monitor.png", f"{name}: velocity at the monitor point"))
    for r in results:
        m = r.meridional
        if m is None:
            continue
        for key, title in (("UMean", "mean |U|"), ("U", "instantaneous |U|")):
            if m.get(key) is None:
                continue
            fn = f"{r.name}_meridional_{key}.png"
            figures.plot_meridional_map(out / fn, m["x"], m["z"],
                                        np.linalg.norm(m[key], axis=1),
                                        title=f"{r.name}: {title}, y = 0", label="|U| / V_b",
                                        # the edges of the recirculation zones
                                        zero_contour=m[key][:, 2] if key == "UMean" else None)
            figs.append((fn, f"{r.name}: {title} on the meridional plane"))
        if m.get("UMean") is not None:
            X, Z, Ux, Uz = _regular_grid(m["x"], m["z"], m["UMean"][:, 0], m["UMean"][:, 2])
            fn = f"{r.name}_streamlines.png"
            figures.plot_streamlines(out / fn, X, Z, Ux, Uz, title=f"{r.name}: mean flow, y = 0")
            figs.append((fn, f"{r.name}: streamlines of the mean flow"))
        if full_field and m.get("UMean") is not None:
            try:
                fn = f"{r.name}_meridional_vorticity.png"
                x, z, w = mean_vorticity_meridional(r.path)
                figures.plot_meridional_map(out / fn, x, z, w, title=f"{r.name}: mean |omega|",
                                            label="|omega| R / V_b", cmap="magma")
                figs.append((fn, f"{r.name}: mean vorticity magnitude (full field)"))
            except MissingData as exc:
                r.summary["notes"]["vorticity_map"] = str(exc)

    figs += features.draw(out, results)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    if comparison:
        (out / "comparison.json").write_text(json.dumps(comparison, indent=2) + "\n")
    (out / "report.md").write_text(_markdown(results, comparison, figs))
    return summary


def _regular_grid(x, z, ux, uz, nx: int = 60, nz: int = 240):
    from scipy.interpolate import griddata

    X, Z = np.meshgrid(np.linspace(x.min(), x.max(), nx), np.linspace(z.min(), z.max(), nz))
    pts = np.column_stack([x, z])
    Ux = griddata(pts, ux, (X, Z), method="linear")
    Uz = griddata(pts, uz, (X, Z), method="linear")
    return X, Z, Ux, Uz


def mean_vorticity_meridional(case: Path):
    """|curl UMean| on the y = 0 plane, from the full field of the latest written time."""
    from .readers import read_full_field

    mesh, _t = read_full_field(case, fields=("UMean",))
    if "UMean" not in mesh.point_data:
        raise MissingData(f"{case}: the latest written time has no UMean")
    d = mesh.compute_derivative(scalars="UMean", vorticity=True, preference="point")
    cut = d.slice(normal=(0, 1, 0), origin=(0, 1e-6, 0))
    w = np.linalg.norm(np.asarray(cut.point_data["vorticity"]), axis=1)
    return np.asarray(cut.points[:, 0]), np.asarray(cut.points[:, 2]), w


def _markdown(results: list[CaseResult], comparison: list[dict],
              figs: list[tuple[str, str]]) -> str:
    names = [r.name for r in results]
    S = [r.summary for r in results]
    lines = ["# Swirling-flow report", "",
             f"Cases: {', '.join(names)}. Generated by `python -m analysis report`. "
             "Numbers are also in `summary.json`; profiles and series as CSV.", "",
             "## Cases", "",
             "| | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]

    def row(label, values):
        lines.append(f"| {label} | " + " | ".join(values) + " |")

    row("opening", [_fmt(s["opening"]) for s in S])
    row("model", [s["model"] for s in S])
    row("mesh (cells)", [f"{s['mesh']} ({s['cells']})" for s in S])
    row("Re", [_fmt(s["Re"]) for s in S])
    row("S_d", [_fmt(s["S_d"]) for s in S])
    row("averaged over T", [
        f"{s['averaging_window']['T_1']:.3g}-{s['averaging_window']['T_2']:.3g}"
        if s["averaging_window"] else "null" for s in S])
    row("steps", [_fmt(s["cost"]["steps"]) if s["cost"] else "null" for s in S])
    row("core seconds", [_fmt(s["cost"]["cpu_s"], 4) if s["cost"] else "null" for s in S])
    row("wall seconds (ranks)", [f"{s['cost']['wall_s']:.4g} ({s['cost']['ranks']})"
                                 if s["cost"] else "null" for s in S])
    lines += ["", "## Swirl number and fluxes", "",
              "| z/R | " + " | ".join(f"S {n} | F_zz {n} | F_tz {n}" for n in names) + " |",
              "|---|" + "---|---|---|" * len(names)]
    zs = S[0]["planes_z_over_R"]
    for k, z in enumerate(zs):
        cells = []
        for s in S:
            for key in ("swirl_number", "F_zz_norm", "F_theta_z_norm"):
                cells.append(_fmt(s[key][k]) if s[key] else "null")
        lines.append(f"| {z:.2f} | " + " | ".join(cells) + " |")
    lines += ["", "## Tangential profiles: Lamb-Oseen and solid-body fits", "",
              "| case | line | centre x/R | Omega (L-O) | c/R | rms (L-O) | Omega (s-b) | "
              "rms (s-b) | better | centre slope | omega_z centre |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r, s in zip(results, S, strict=True):
        for key in PROFILE_LINES:
            lo, sb = s["lamb_oseen"][key], s["solid_body"][key]
            why = r.why_null.get(f"lamb_oseen_{key}")
            if lo is None and sb is not None:  # no core: the solid-body fit alone
                na = _fmt(None, why=why)
                lines.append(
                    f"| {r.name} | {key} | {_fmt(s['vortex_centre_x_over_R'][key])} | {na} | "
                    f"{na} | {na} | {_fmt(sb['Omega'])} | {_fmt(sb['rms'])} | "
                    f"{s['better_fit'][key]} | {_fmt(s['centre_slope'][key])} | "
                    f"{_fmt(s['axial_vorticity_centre'][key])} |")
                continue
            if lo is None:
                lines.append(f"| {r.name} | {key} | null | null | null | null | null | null | "
                             "null | null | null |")
                continue
            lines.append(
                f"| {r.name} | {key} | {_fmt(s['vortex_centre_x_over_R'][key])} | "
                f"{_fmt(lo['Omega'])} | {_fmt(lo['c'])} | {_fmt(lo['rms'])} | "
                f"{_fmt(sb['Omega'])} | {_fmt(sb['rms'])} | {s['better_fit'][key]} | "
                f"{_fmt(s['centre_slope'][key])} | {_fmt(s['axial_vorticity_centre'][key])} |")
    lines += ["", "## Separation, statistics, boundary layer", "",
              "| case | separation length / R | zone z/R | stat. error eps | tau (T) | "
              "delta/R |", "|---|---|---|---|---|---|"]
    for r, s in zip(results, S, strict=True):
        zone = s["separation_zone_over_R"]
        st = s["stat_error"]
        zone_txt = f"{_fmt(zone['start'])}-{_fmt(zone['end'])}" if zone else "null"
        lines.append(
            f"| {r.name} | {_fmt(s['separation_length_over_R'])} | {zone_txt} | "
            f"{_fmt(st['eps']) if st else 'null'} | {_fmt(st['tau']) if st else 'null'} | "
            f"{_fmt(s['boundary_layer_delta_over_R'])} |")
    if comparison:
        lines += ["", "## Coarser meshes against the finest of the same opening and model", ""]
        keys = sorted({k for d in comparison for k in d if k not in ("case", "against")})
        lines += ["| case | against | " + " | ".join(keys) + " |",
                  "|---|---|" + "---|" * len(keys)]
        for d in comparison:
            lines.append(f"| {d['case']} | {d['against']} | "
                         + " | ".join(_fmt(d.get(k)) for k in keys) + " |")
    lines += features.sections(results, _fmt)
    missing = [(r.name, k, v) for r in results for k, v in r.summary["notes"].items()]
    if missing:
        lines += ["", "## Missing inputs (null in summary.json)", ""]
        lines += [f"- {n}: `{k}`: {v}" for n, k, v in missing]
    lines += ["", "## Figures", ""]
    for fn, caption in figs:
        lines += [f"![{caption}]({fn})", "", f"*{caption}*", ""]
    return "\n".join(lines) + "\n"

"""Measure every case of a report, then write summary.json, CSV files, figures and report.md.

Each measure is taken from the latest sampled time that holds the mean fields (UMean); a
measure whose input is missing is null in summary.json with its reason in `notes`, never a
made-up number.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import outdirs

from . import casemeasures as cm
from . import features, figures, measures
from .formatting import fmt as _fmt
from .measured import (
    PROFILE_LINES,
    Cost,
    Meridional,
    PlaneFluxes,
    Profile,
    Separation,
    StatError,
    Window,
    profiles_summary,
)
from .readers import MissingData, fluid_volume


class ReportError(RuntimeError):
    pass


@dataclass
class CaseResult:
    """One case's measures: the records (analysis.measured) and the summary.json entry made
    from them."""

    name: str
    path: Path
    summary: dict
    window: Window = field(default_factory=Window)
    planes: PlaneFluxes = field(default_factory=PlaneFluxes)
    lines: dict[str, Profile] = field(default_factory=dict)
    separation: Separation = field(default_factory=Separation)
    stat_error: StatError = field(default_factory=StatError)
    meridional_plane: Meridional = field(default_factory=Meridional)
    cost: Cost = field(default_factory=Cost)
    # the reason of a null value in a few words, for its table cell (the full one is in notes)
    why_null: dict[str, str] = field(default_factory=dict)
    extra: dict = field(default_factory=dict)  # the feature measures' records, for figures

    @classmethod
    def stored(cls, name: str, path: Path, summary: dict,
               profiles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]) -> CaseResult:
        """A case's result from its stored summary.json and profile CSVs (the study's)."""
        lines = {}
        for k in PROFILE_LINES:
            p = Profile.from_summary(summary, k)
            if k in profiles:
                p.x, p.Vz, p.Vtheta = profiles[k]
            lines[k] = p
        return cls(name, path, summary, Window.from_summary(summary),
                   PlaneFluxes.from_summary(summary), lines, Separation.from_summary(summary),
                   StatError.from_summary(summary), Meridional(), Cost.from_summary(summary))

    @property
    def profiles(self) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """(x/R shifted, V_z/V_b, V_theta/V_b) of each line that was sampled."""
        return {k: (p.x, p.Vz, p.Vtheta) for k, p in self.lines.items() if p.has_profile}

    @property
    def fits(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        return {k: p.fit for k, p in self.lines.items() if p.fit is not None}

    @property
    def series(self) -> tuple[np.ndarray, np.ndarray] | None:
        return self.stat_error.series

    @property
    def meridional(self) -> dict[str, np.ndarray] | None:
        return self.meridional_plane.arrays()


def _base_summary(ci: cm.CaseInputs) -> dict:
    """The summary's keys in their order, each null until its measure fills it."""
    spec, der = ci.spec, ci.derived
    lines = {k: None for k in PROFILE_LINES}
    return {
        "path": str(ci.case.resolve()),
        "opening": spec.opening,
        "model": spec.model,
        "mesh": spec.mesh if spec.resolution is None else "custom",
        "cells": der.cells,
        "fluid_volume": fluid_volume(ci.record),  # with cells, the mean cell size of a mesh
        "Re": spec.Re,
        "S_d": der.S_d,
        "planes_z_over_R": list(ci.planes),
        "swirl_number": None,
        "F_zz_norm": None,
        "F_theta_z_norm": None,
        **{key: dict(lines) for key in Profile.ENTRIES if key != "Vz_axis_over_max"},
        "Vz_axis_over_max": dict(lines),
        "swirl_number_sem": None,
        "F_theta_z_turb_norm": None,
        "plane_area_norm": None,
        "volume_flux_norm": None,
        "nut_over_nu": None,
        "nut_over_nu_regions": None,
        "separation_length_over_R": None,
        "separation_zone_over_R": None,
        "stat_error": None,
        "boundary_layer_delta_over_R": measures.boundary_layer_delta(spec.Re),
        "averaging_window": None,
        "sample_time": None,
        "cost": None,
    }


def measure_case(case: Path, name: str | None = None, full_field: bool = True) -> CaseResult:
    """Every measure of one case (analysis.casemeasures, analysis.features), each into its
    record, and the summary.json entry of them all."""
    case = Path(case)
    ci = cm.CaseInputs.of(case)
    s = _base_summary(ci)
    notes: dict[str, str] = {}
    s["notes"] = notes
    result = CaseResult(name or case.name, case, s, why_null={})

    def take(record):
        notes.update(record.notes)
        result.why_null.update(record.why)
        if hasattr(record, "summary"):
            s.update(record.summary())
        return record

    result.window = take(cm.window(ci))
    result.planes = take(cm.plane_fluxes(ci, result.window))
    t_line, line_notes = cm.line_time(ci)
    notes.update(line_notes)
    result.lines = {k: take(p) for k, p in cm.profiles(ci, t_line).items()}
    s.update(profiles_summary(result.lines))
    result.separation = take(cm.separation(ci, t_line))
    result.stat_error = take(cm.stat_error(ci, result.window))
    result.meridional_plane = take(cm.meridional(ci))
    features.measure(case, ci.rec, s, notes, result.why_null, result.extra, full_field)
    result.cost = take(cm.cost(ci))
    return result


# ---------------------------------------------------------------------------------------
def _write_csv(path: Path, header: list[str], rows) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow(["" if v is None else (f"{v:.8g}" if isinstance(v, float) else v)
                        for v in r])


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
        fa, fb = r.planes.fluxes, fine.planes.fluxes
        a, b = (fa.swirl_number if fa else None), (fb.swirl_number if fb else None)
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
        s, fl = r.summary, r.planes.fluxes
        if fl is not None:
            # where the fluxes were integrated: the face layer's z, else the plane's
            zs = fl.z_over_R or s["planes_z_over_R"]
            _write_csv(out / f"{r.name}_swirl.csv",
                       ["plane_z_over_R", "z_over_R", "S", "F_zz_norm", "F_theta_z_norm"],
                       zip(s["planes_z_over_R"], zs, fl.swirl_number, fl.F_zz_norm,
                           fl.F_theta_z_norm, strict=True))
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
    sw = [r for r in results if r.planes.fluxes is not None]
    if sw:
        def arr(v):
            return np.array([np.nan if x is None else x for x in v], dtype=float)

        fl = {r.name: r.planes.fluxes for r in sw}
        figures.plot_swirl(out / "swirl.png",
                           {r.name: fl[r.name].z_over_R or r.summary["planes_z_over_R"]
                            for r in sw},
                           {n: arr(f.swirl_number) for n, f in fl.items()},
                           {n: arr(f.F_zz_norm) for n, f in fl.items()},
                           {n: arr(f.F_theta_z_norm) for n, f in fl.items()},
                           S_d=sw[0].summary["S_d"])
        figs.append(("swirl.png", "Swirl number and normalised momentum fluxes against z/R"))
    ser = {r.name: r for r in results if r.series is not None}
    if ser:
        for name, r in ser.items():
            T, u = r.series
            win = r.window
            figures.plot_series(out / f"{name}_monitor.png", T,
                                {"U_x": u[:, 0], "U_y": u[:, 1], "U_z": u[:, 2]},
                                window=(win.T_1, win.T_2) if win.sample else None,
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
    row("averaged over T", [f"{r.window.T_1:.3g}-{r.window.T_2:.3g}" if r.window.sample
                            else "null" for r in results])
    row("steps", [_fmt(r.cost.steps) for r in results])
    row("core seconds", [_fmt(r.cost.cpu_s, 4) for r in results])
    row("wall seconds (ranks)", [f"{r.cost.wall_s:.4g} ({r.cost.ranks})" if r.cost.measured
                                 else "null" for r in results])
    lines += ["", "## Swirl number and fluxes", "",
              "| z/R | " + " | ".join(f"S {n} | F_zz {n} | F_tz {n}" for n in names) + " |",
              "|---|" + "---|---|---|" * len(names)]
    zs = S[0]["planes_z_over_R"]
    for k, z in enumerate(zs):
        cells = []
        for r in results:
            fl = r.planes.fluxes
            for v in ((fl.swirl_number, fl.F_zz_norm, fl.F_theta_z_norm) if fl else (None,) * 3):
                cells.append(_fmt(v[k]) if v else "null")
        lines.append(f"| {z:.2f} | " + " | ".join(cells) + " |")
    lines += ["", "## Tangential profiles: Lamb-Oseen and solid-body fits", "",
              "| case | line | centre x/R | Omega (L-O) | c/R | rms (L-O) | Omega (s-b) | "
              "rms (s-b) | better | centre slope | omega_z centre |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        for key in PROFILE_LINES:
            p = r.lines[key]
            lo, sb = p.lamb_oseen, p.solid_body
            if lo is None and sb is None:
                lines.append(f"| {r.name} | {key} | null | null | null | null | null | null | "
                             "null | null | null |")
                continue
            # no core: the solid-body fit alone, the Lamb-Oseen cells say why
            na = _fmt(None, why=r.why_null.get(f"lamb_oseen_{key}"))
            lo_cells = (_fmt(lo.Omega), _fmt(lo.c), _fmt(lo.rms)) if lo else (na, na, na)
            lines.append(
                f"| {r.name} | {key} | {_fmt(p.centre_x_over_R)} | " + " | ".join(lo_cells)
                + f" | {_fmt(sb.Omega)} | {_fmt(sb.rms)} | {p.better_fit} | "
                f"{_fmt(p.centre_slope)} | {_fmt(p.axial_vorticity_centre)} |")
    lines += ["", "## Separation, statistics, boundary layer", "",
              "| case | separation length / R | zone z/R | stat. error eps | tau (T) | "
              "delta/R |", "|---|---|---|---|---|---|"]
    for r, s in zip(results, S, strict=True):
        sep, st = r.separation, r.stat_error
        zone_txt = f"{_fmt(sep.start)}-{_fmt(sep.end)}" if sep.measured else "null"
        lines.append(
            f"| {r.name} | {_fmt(sep.length)} | {zone_txt} | "
            f"{_fmt(st.eps) if st.measured else 'null'} | "
            f"{_fmt(st.tau) if st.measured else 'null'} | "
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

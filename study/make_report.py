"""Build study/README.md and study/figures/ from study/runs/ alone (no case directory needed).

    python -m study.make_report [--check]

Every number in the README is taken from a run's summary.json, run.json, study_run.json or
stability.json in study/runs/<mesh>/<name>/, or computed from them (ladder errors from the
profile CSVs), or from the measured cost table benchmarks/results/foamcases_cost.csv (the
choice of mesh); the prose lives in study/README.in.md with @{placeholders}, named
@{<mesh>.<run>.<measure>} (or @{cost.*}, @{S_d}, @{z<k>} for what all meshes share, and
@{features.*} for the flow-feature measures of the runs of every mesh, study/flowfeatures.py).
--check rebuilds the text in memory and fails if the committed README differs (the test
runs it).
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from analysis import corefit, figures
from analysis.casemeasures import FIT_RADIUS
from analysis.formatting import fmt as format_value
from analysis.measured import Fluxes, PlaneFluxes
from analysis.report import CaseResult, compare
from foamcases.models import MODELS as LES_MODELS

from . import flowfeatures

STUDY = Path(__file__).resolve().parent
RUNS = STUDY / "runs"
FIGS = STUDY / "figures"
PROFILE_LINES = ("z1", "z3", "z5")


@dataclass
class StudyRun:
    name: str
    dir: Path
    summary: dict
    study: dict
    run: dict
    profiles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=dict)
    variant: str = ""  # the model as it ran, by its OpenFOAM class (DOEM or DOEMvw)
    case: dict = field(default_factory=dict)  # its case.json

    @property
    def core_hours(self) -> float:
        return self.run["total"]["cpu_s"] / 3600.0

    @property
    def co_max(self) -> float | None:
        hist = self.run.get("history", [self.run])
        return max(h["co_max_seen"] for h in hist) if hist else None

    @property
    def steps(self) -> int:
        return self.run["total"]["steps"]

    @property
    def measured(self) -> CaseResult:
        """The typed records of its summary.json (analysis.measured) and its profiles."""
        return CaseResult.stored(self.name, self.dir, self.summary, self.profiles)

    @property
    def in_ladder(self) -> bool:
        return self.study["kind"] == "ladder" or bool(self.study.get("in_ladder"))


def _csv(path: Path) -> dict[str, np.ndarray]:
    with path.open() as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    return {h: np.array([float(r[i]) if r[i] else np.nan for r in body]) for i, h in
            enumerate(head)}


def model_as_run(case: dict) -> str:
    """The model a case ran, named by its OpenFOAM class: a DOEM case written while DOEM was
    the volume-weighted dynamicGlobalKEqn is DOEMvw."""
    les = case.get("les_model", {})
    by_class = {m.foam_type: name for name, m in LES_MODELS.items()}
    return by_class.get(les.get("openfoam_type"), les.get("name", "?"))


def doem_note(runs: dict[str, StudyRun]) -> str:
    """Which DOEM each of the study's DOEM runs used."""
    doem = sorted(r.name for r in runs.values() if r.summary["model"] == "DOEM")
    if not doem:
        return "No run of this study used DOEM."
    groups = {v: [n for n in doem if runs[n].variant == v] for v in ("DOEMvw", "DOEM")}
    said = [f"{', '.join(groups['DOEMvw'])} ran DOEMvw, the volume-weighted variant "
            "(`dynamicGlobalKEqn`)" if groups["DOEMvw"] else "",
            f"{', '.join(groups['DOEM'])} ran the source's `dynOneEqEddy` (DOEM)"
            if groups["DOEM"] else "no run has used the source's `dynOneEqEddy` (DOEM) yet"]
    return ("Which DOEM: " + "; ".join(p for p in said if p) + ". What this study says of "
            "DOEM is said of the variant each run names; docs/les-models.md compares the two.")


def load_runs(runs_dir: Path = RUNS) -> dict[str, StudyRun]:
    out = {}
    for d in sorted(runs_dir.iterdir()) if runs_dir.is_dir() else []:
        sj = d / "summary.json"
        if d.name.startswith(".") or not sj.exists():  # .NAME.new/.old-PID: a swap under way
            continue
        summary = json.loads(sj.read_text())[d.name]
        r = StudyRun(d.name, d, summary, json.loads((d / "study_run.json").read_text()),
                     json.loads((d / "run.json").read_text()))
        r.case = json.loads((d / "case.json").read_text())
        r.variant = model_as_run(r.case)
        for key in PROFILE_LINES:
            f = d / f"{d.name}_profile_{key}.csv"
            if f.exists():
                c = _csv(f)
                r.profiles[key] = (c["x_over_R_shifted"], c["Vz_over_Vb"], c["Vtheta_over_Vb"])
        # a Lamb-Oseen fit without a core is null, also in a summary written before the check
        r.summary = corefit.review_summary(r.summary, r.profiles, FIT_RADIUS)
        out[d.name] = r
    return out


def load_failures(runs_dir: Path = RUNS) -> list[dict]:
    """Runs whose solver failed (diverged): a result of the study, not an error."""
    return [json.loads(p.read_text()) for p in sorted(runs_dir.glob("[!.]*/failure.json"))]


def load_stability(runs_dir: Path = RUNS) -> list[dict]:
    out = [json.loads(p.read_text()) for p in sorted(runs_dir.glob("[!.]*/stability.json"))]
    return sorted(out, key=lambda s: s["max_co"])


def ladder_errors(runs: dict[str, StudyRun]) -> list[dict]:
    """S(z) and profile differences of each ladder mesh against the finest (analysis.compare)."""
    members = [r for r in runs.values() if r.in_ladder]
    results = [CaseResult.stored(r.name, r.dir, r.summary, r.profiles) for r in members]
    by_name = {d["case"]: d for d in compare(results)}
    rows = []
    for r in sorted(members, key=lambda r: r.summary["cells"]):
        d = by_name.get(r.name, {})
        rows.append({"name": r.name, "scale": r.study["scale"], "cells": r.summary["cells"],
                     "steps": r.steps, "core_hours": r.core_hours,
                     # runs of a ladder may cover different spans of T (the finest is
                     # shorter), so cost is also compared per flow-through time
                     "core_h_per_T": r.core_hours / (r.study["T_2"] - r.study["T_start"]),
                     "S_sem_max": max((e for e in _sem(r.summary) if e is not None),
                                      default=None),
                     # the fluxes' own error: their volume flux over the inflow, z_1..z_6
                     "Q_range": _q_range(r.summary),
                     "S_err": d.get("S_max_abs_diff"),
                     **{f"{k}_Vz": d.get(f"{k}_Vz_rms_diff") for k in PROFILE_LINES},
                     **{f"{k}_Vt": d.get(f"{k}_Vtheta_rms_diff") for k in PROFILE_LINES},
                     "against": d.get("against")})
    return rows


def _q_range(summary: dict) -> tuple[float, float] | None:
    q = [x for x in (summary.get("volume_flux_norm") or [])[1:] if x is not None]
    return (min(q), max(q)) if q else None


def fmt(v, nd: int = 3) -> str:
    return format_value(v, nd, missing="n/a")


def _sem(summary: dict, fluxes: Fluxes | None = None) -> list:
    """Standard error of S per plane (None where the analysis had too few samples), of the
    fluxes of record or of the given ones."""
    if fluxes is None:
        fluxes = PlaneFluxes.from_summary(summary).fluxes
    sem = fluxes.sem if fluxes else None
    return (sem.sem if sem else None) or [None] * len(summary["planes_z_over_R"])


def _flux_z(summary: dict) -> list:
    """Where S and the fluxes were integrated: the face layers' z, else the planes'."""
    return PlaneFluxes.from_summary(summary).z_over_R or summary["planes_z_over_R"]


def _arr(v) -> np.ndarray:
    return np.array([np.nan if x is None else x for x in v], dtype=float)


def make_figures(runs: dict[str, StudyRun], figs: Path = FIGS,
                 draw: bool = True) -> list[tuple[str, str]]:
    """The figures (file, caption) of the report; with draw, also written into figs."""
    if draw:
        figs.mkdir(parents=True, exist_ok=True)
    out: list[tuple[str, str]] = []
    main100 = [r for r in runs.values() if r.study["kind"] == "main" and r.summary["opening"] == 1]
    groups = {
        "profiles_models_100.png": ("Mean profiles at z_1, z_3, z_5, 100 % open, the four models",
                                    main100),
        "profiles_ldoem_100_vs_50.png": ("Mean profiles, LDOEM, 100 % against 50 % open",
                                         [runs[n] for n in ("open100_LDOEM", "open050_LDOEM")
                                          if n in runs]),
        "profiles_ladder.png": ("Mean profiles, LDOEM 100 %, the mesh ladder",
                                sorted([r for r in runs.values() if r.in_ladder],
                                       key=lambda r: r.summary["cells"])),
    }
    for fn, (caption, members) in groups.items():
        members = [r for r in members if r.profiles]
        if not members:
            continue
        if draw:
            figures.plot_profiles(figs / fn, {r.name: r.profiles for r in members},
                                  planes=list(PROFILE_LINES))
        out.append((fn, caption))
    sw = [r for r in runs.values() if r.study["kind"] in ("main", "extra")
          and r.summary["swirl_number"] is not None]
    if sw and draw:
        figures.plot_swirl(figs / "swirl_fluxes.png",
                           {r.name: _flux_z(r.summary) for r in sw},
                           {r.name: _arr(r.summary["swirl_number"]) for r in sw},
                           {r.name: _arr(r.summary["F_zz_norm"]) for r in sw},
                           {r.name: _arr(r.summary["F_theta_z_norm"]) for r in sw},
                           S_d=sw[0].summary["S_d"])
    if sw:
        out.append(("swirl_fluxes.png", "Swirl number S(z) and the normalised axial fluxes of "
                                        "axial and angular momentum, every main run"))
    rows = [r for r in ladder_errors(runs) if r["S_err"] is not None]
    if rows and draw:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure

        fig = Figure(figsize=(6.5, 4.2), layout="constrained")
        ax = fig.subplots()
        ch = [r["core_hours"] for r in rows]
        ax.loglog(ch, [r["S_err"] for r in rows], "o-", label="max |S - S_finest| over z")
        for k in PROFILE_LINES:
            ax.loglog(ch, [r[f"{k}_Vt"] for r in rows], "s--", ms=4,
                      label=f"rms V_theta diff at {k}")
            ax.loglog(ch, [r[f"{k}_Vz"] for r in rows], "^:", ms=4, label=f"rms V_z diff at {k}")
        for r in rows:
            ax.annotate(f"{r['cells']} cells", (r["core_hours"], r["S_err"]), fontsize=8,
                        xytext=(4, 4), textcoords="offset points")
        ax.set_xlabel("core hours of the run (T_map to T_2)")
        ax.set_ylabel("difference to the finest mesh (units of V_b; S)")
        ax.legend(fontsize=7)
        fig.savefig(figs / "ladder_cost_error.png", dpi=120)
    if rows:
        out.append(("ladder_cost_error.png", "Mesh ladder: error against the finest mesh vs cost"))
    return out


COST_CSV = STUDY.parent / "benchmarks" / "results" / "foamcases_cost.csv"


def cost_values(path: Path = COST_CSV) -> dict[str, str]:
    """The measured per-preset costs the choice of mesh rests on (make bench writes them)."""
    v: dict[str, str] = {}
    if not path.exists():
        return v
    with path.open() as fh:
        for row in csv.DictReader(fh):
            if not row.get("wall_min_T25_T30"):
                continue
            key = f"cost.{row['preset']}.np{row['ranks']}"
            v[f"{key}.cells"] = row["cells"]
            v[f"{key}.s_per_step"] = fmt(float(row["s_per_step"]))
            v[f"{key}.dt"] = fmt(float(row["dt"]))
            v[f"{key}.co_max"] = fmt(float(row["co_max"])) if row["co_max"] else "n/a"
            v[f"{key}.steps_T0_T2"] = row["steps_T0_T2"]
            v[f"{key}.wall_min_T25_T30"] = fmt(float(row["wall_min_T25_T30"]))
            v[f"{key}.wall_h_T0_T2"] = fmt(float(row["wall_min_T25_T30"]) * 6 / 60)
    return v


def stability_sentence(stable: list[dict], failed: list[dict]) -> str:
    if not stable and not failed:
        return "No stability run yet."
    if not failed:
        best = max(stable, key=lambda st: st["max_co"])
        return (f"Every Courant number tried ran stably for its flow-through time, up to a target "
                f"of {fmt(best['max_co'])} (largest seen {fmt(best['co_max'])}): the limit "
                "is above the range tried.")
    first = min(failed, key=lambda st: st["max_co"])
    if not stable:
        return (f"Even the smallest target tried, {fmt(first['max_co'])}, failed: "
                f"{first['failure']['reason']}.")
    best = max((st for st in stable if st["max_co"] < first["max_co"]),
               key=lambda st: st["max_co"], default=None)
    if best is None:
        return "The stable and failed targets interleave; see the table."
    return (f"The largest stable target was {fmt(best['max_co'])} (largest Courant number seen "
            f"{fmt(best['co_max'])}, dt = {fmt(best['dt'])}); at {fmt(first['max_co'])} the run "
            f"failed at T = {fmt(first['T_reached'], 4)}: {first['failure']['reason']}.")


def axial_shape(ratio: float) -> str:
    """Mean V_z on the vortex axis over its largest value on the profile line."""
    if ratio >= 0.97:
        return "jet-like"
    if ratio < 0.9:
        return "wake-like"
    return "flat"


def values(runs: dict[str, StudyRun], stab: list[dict], runs_dir: Path = RUNS) -> dict[str, str]:
    """Every number of one mesh's study the README's prose may use, by name, formatted."""
    v: dict[str, str] = {}
    if runs:
        v["S_d"] = fmt(next(iter(runs.values())).summary["S_d"])
    for r in runs.values():
        s, p = r.summary, r.name
        v[f"{p}.cells"] = fmt(s["cells"])
        v[f"{p}.steps"] = fmt(r.steps)
        v[f"{p}.core_h"] = fmt(r.core_hours)
        v[f"{p}.wall_min"] = fmt(r.run["total"]["wall_s"] / 60)
        v[f"{p}.co_max"] = fmt(r.co_max)
        m = r.measured
        head, cut = m.planes.fluxes, m.planes.cut
        layer_z = m.planes.z_over_R or []
        for k, z in enumerate(s["planes_z_over_R"]):
            for key in ("swirl_number", "F_zz_norm", "F_theta_z_norm", "F_theta_z_turb_norm",
                        "volume_flux_norm", "plane_area_norm"):
                vals = getattr(head, key) if head else None
                v[f"{p}.{key}.z{k}"] = fmt(vals[k] if vals else None)
                # the plane cuts' own numbers, where the face layers gave the headline ones
                vals = getattr(cut, key) if cut else None
                v[f"{p}.cut.{key}.z{k}"] = fmt(vals[k] if vals else None)
            if layer_z:
                v[f"{p}.layer_z.z{k}"] = fmt(layer_z[k])
            v[f"z{k}"] = fmt(z)
        for key in PROFILE_LINES:
            line = m.lines[key]
            lo, sb = line.lamb_oseen, line.solid_body
            v[f"{p}.Omega.{key}"] = fmt(lo and lo.Omega)
            v[f"{p}.c.{key}"] = fmt(lo and lo.c)
            v[f"{p}.lo_rms.{key}"] = fmt(lo and lo.rms)
            v[f"{p}.sb_rms.{key}"] = fmt(sb and sb.rms)
            v[f"{p}.sb_Omega.{key}"] = fmt(sb and sb.Omega)
            v[f"{p}.better.{key}"] = {"lamb_oseen": "Lamb-Oseen", "solid_body": "solid-body"}.get(
                line.better_fit, "n/a")
            v[f"{p}.centre.{key}"] = fmt(line.centre_x_over_R)
            if line.has_profile:
                x, vz = line.x, line.Vz
                i0 = int(np.argmin(np.abs(x)))
                v[f"{p}.Vz_axis.{key}"] = fmt(float(vz[i0]))
                v[f"{p}.Vz_max.{key}"] = fmt(float(np.nanmax(vz)))
                v[f"{p}.x_Vz_max.{key}"] = fmt(float(x[int(np.nanargmax(vz))]), 2)
                ratio = round(float(vz[i0]) / float(np.nanmax(vz)), 2)  # as printed
                v[f"{p}.Vz_axis_ratio.{key}"] = fmt(ratio, 2)
                v[f"{p}.axial_shape.{key}"] = axial_shape(ratio)
        for k, x in enumerate((head.nut_over_nu if head else None) or []):
            v[f"{p}.nut.z{k}"] = fmt(x)
        for name, x in (s.get("nut_over_nu_regions") or {}).items():
            v[f"{p}.nut.{name}"] = fmt(x)
        for k, e in enumerate(_sem(s, head)):
            v[f"{p}.S_sem.z{k}"] = fmt(e, 2)
        if cut:
            for k, e in enumerate(_sem(s, cut)):
                v[f"{p}.cut.S_sem.z{k}"] = fmt(e, 2)
        v[f"{p}.flux_source"] = m.planes.source or "cuts"
        S = head.swirl_number if head else None
        if S and S[1] and S[6] is not None:
            v[f"{p}.S_ratio_61"] = fmt(S[6] / S[1], 2)
        tail = (r.dir / "log_tail.txt")
        text = tail.read_text() if tail.exists() else ""
        ks = re.findall(r"bounding k, min: \S+ max: (\S+) average: (\S+)", text)
        if ks:
            v[f"{p}.k_max_last"], v[f"{p}.k_avg_last"] = (fmt(float(x)) for x in ks[-1])
        cs = re.findall(r"Ck = (\S+), Ce = (\S+)", text)
        if cs:
            v[f"{p}.Ck_last"], v[f"{p}.Ce_last"] = (fmt(float(x), 2) for x in cs[-1])
            v[f"{p}.Ce_OEM_over_Ce"] = fmt(0.93 / float(cs[-1][1]), 2)  # OEM's Ce = 0.93
        v[f"{p}.sep_len"] = fmt(m.separation.length)
        v[f"{p}.sep_start"] = fmt(m.separation.start)
        v[f"{p}.sep_end"] = fmt(m.separation.end)
        v[f"{p}.eps"] = fmt(m.stat_error.eps)
        v[f"{p}.tau"] = fmt(m.stat_error.tau)
        v[f"{p}.T_1"] = fmt(m.window.T_1)
        v[f"{p}.T_2"] = fmt(m.window.T_2, 4)
        v[f"{p}.T_start"] = fmt(r.study["T_start"])
    # Spread of S between the four models at 100 % open, against the largest sampling error.
    models = [r for r in runs.values() if r.study["kind"] == "main" and r.summary["opening"] == 1
              and r.summary["swirl_number"]]
    others = [m for m in models if m.summary["model"] != "DOEM"]
    if len(others) > 1:
        for k in range(len(others[0].summary["planes_z_over_R"])):
            vals = [m.summary["swirl_number"][k] for m in others]
            if all(x is not None for x in vals):
                v[f"models100_noDOEM.S_spread.z{k}"] = fmt(max(vals) - min(vals), 2)
            sems = [_sem(m.summary)[k] for m in others]
            if all(e is not None for e in sems):
                v[f"models100_noDOEM.S_sem_max.z{k}"] = fmt(max(sems), 2)
    taus = [r.summary["stat_error"]["tau"] for r in runs.values() if r.summary["stat_error"]]
    if taus:
        v["tau_max"] = fmt(max(taus), 2)
    if len(models) > 1:
        for k in range(len(models[0].summary["planes_z_over_R"])):
            vals = [m.summary["swirl_number"][k] for m in models]
            sems = [_sem(m.summary)[k] for m in models]
            if all(x is not None for x in vals):
                v[f"models100.S_spread.z{k}"] = fmt(max(vals) - min(vals), 2)
                hi = max(models, key=lambda m: m.summary["swirl_number"][k])
                lo = min(models, key=lambda m: m.summary["swirl_number"][k])
                v[f"models100.S_max_model.z{k}"] = hi.summary["model"]
                v[f"models100.S_min_model.z{k}"] = lo.summary["model"]
            if all(e is not None for e in sems):
                v[f"models100.S_sem_max.z{k}"] = fmt(max(sems), 2)
                if all(x is not None for x in vals):
                    v[f"models100.S_spread_over_sem.z{k}"] = fmt(
                        (max(vals) - min(vals)) / max(sems), 2)
    for row in ladder_errors(runs):
        q = f"ladder.{row['name']}"
        v[f"{q}.S_err"] = fmt(row["S_err"], 2)
        v[f"{q}.core_h"] = fmt(row["core_hours"], 2)
        v[f"{q}.core_h_per_T"] = fmt(row["core_h_per_T"], 2)
        v[f"{q}.S_sem_max"] = fmt(row["S_sem_max"], 2)
        v[f"{q}.cells"] = fmt(row["cells"])
        for k in PROFILE_LINES:
            v[f"{q}.Vz.{k}"] = fmt(row[f"{k}_Vz"], 2)
            v[f"{q}.Vt.{k}"] = fmt(row[f"{k}_Vt"], 2)
    rows = ladder_errors(runs)
    if rows:
        finest = max(rows, key=lambda r: r["cells"])
        v["ladder.finest"] = finest["name"]
        for tol in (0.005, 0.01, 0.02, 0.05):
            ok = [r for r in rows if r["S_err"] is not None and r["S_err"] <= tol]
            best = min(ok, key=lambda r: r["core_h_per_T"]) if ok else None
            v[f"ladder.cheapest_for_S.{tol:g}"] = (
                f"{best['name']} ({best['cells']} cells, {fmt(best['core_h_per_T'], 2)} core h/T)"
                if best else f"none coarser than {finest['name']}")
        for tol in (0.02, 0.05, 0.1):
            ok = [r for r in rows if r["S_err"] is not None and all(
                r[f"{k}_{c}"] is not None and r[f"{k}_{c}"] <= tol
                for k in PROFILE_LINES for c in ("Vz", "Vt"))]
            best = min(ok, key=lambda r: r["core_h_per_T"]) if ok else None
            v[f"ladder.cheapest_for_profiles.{tol:g}"] = (
                f"{best['name']} ({best['cells']} cells, {fmt(best['core_h_per_T'], 2)} core h/T)"
                if best else f"none coarser than {finest['name']}")
    stable = [st for st in stab if st["outcome"] == "stable"]
    failed = [st for st in stab if st["outcome"] != "stable"]
    if stable:
        best = max(stable, key=lambda st: st["max_co"])
        v["stab.largest_stable.asked"] = fmt(best["max_co"])
        v["stab.largest_stable.seen"] = fmt(best["co_max"])
        v["stab.largest_stable.dt"] = fmt(best["dt"])
    if failed:
        first = min(failed, key=lambda st: st["max_co"])
        v["stab.first_failed.asked"] = fmt(first["max_co"])
        v["stab.first_failed.reason"] = first["failure"]["reason"]
        v["stab.first_failed.T"] = fmt(first["T_reached"], 4)
    v["stab.summary"] = stability_sentence(stable, failed)
    for f in load_failures(runs_dir):
        v[f"{f['name']}.failure.reason"] = f["failure"]["reason"]
        v[f"{f['name']}.failure.T"] = fmt(f["T_reached"], 4)
        v[f"{f['name']}.failure.co_max"] = fmt(f["co_max"])
        v[f"{f['name']}.failure.log_line"] = str(f["failure"]["line"])
    for st in stab:
        p = st["name"]
        v[f"{p}.outcome"] = st["outcome"]
        v[f"{p}.co_max"] = fmt(st["co_max"])
        v[f"{p}.dt"] = fmt(st["dt"])
        v[f"{p}.T_reached"] = fmt(st["T_reached"], 4)
        v[f"{p}.reason"] = (st["failure"] or {}).get("reason", "-")
    return v


def tables(runs: dict[str, StudyRun], stab: list[dict], runs_dir: Path = RUNS) -> dict[str, str]:
    t: dict[str, str] = {}
    mesh = runs_dir.name
    head = (f"| {mesh} run | opening | model | cells | T start -> T_2 (avg from) | steps | core h "
            "| wall min | max Co | S(z_1) | S(z_3) | S(z_5) | S(z_6) | eps (U_z) |")
    lines = [head, "|---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    order = {"spinup": 0, "main": 1, "extra": 2, "ladder": 3}
    for r in sorted(runs.values(), key=lambda r: (order.get(r.study["kind"], 9), r.name)):
        s = r.summary
        S = s["swirl_number"] or [None] * 7
        w = s["averaging_window"] or {}
        lines.append(
            f"| {r.name} | {s['opening']:g} | {r.variant} | {s['cells']} | "
            f"{fmt(r.study['T_start'])} -> {fmt(r.study['T_2'])} ({fmt(w.get('T_1'))}) | "
            f"{r.steps} | {fmt(r.core_hours)} | {fmt(r.run['total']['wall_s'] / 60)} | "
            f"{fmt(r.co_max)} | {fmt(S[1])} | {fmt(S[3])} | {fmt(S[5])} | "
            f"{fmt(S[6])} | {fmt((s['stat_error'] or {}).get('eps'))} |")
    t["runs_table"] = "\n".join(lines)
    t["doem_variant"] = doem_note(runs)
    lines = [f"| {mesh} run | scale (cells/R) | cells | steps | core h | max abs S diff "
             "| V_z rms z1/z3/z5 | V_theta rms z1/z3/z5 | core h per T | S std. error (max) "
             "| Q z1..z6 |",
             "|---|---:|---:|---:|---:|---:|---|---|---:|---:|---|"]
    for row in ladder_errors(runs):
        vz = " / ".join(fmt(row[f"{k}_Vz"]) for k in PROFILE_LINES)
        vt = " / ".join(fmt(row[f"{k}_Vt"]) for k in PROFILE_LINES)
        q = "n/a" if row["Q_range"] is None else "-".join(fmt(x) for x in row["Q_range"])
        lines.append(f"| {row['name']} | {fmt(row['scale'])} | {row['cells']} | {row['steps']} "
                     f"| {fmt(row['core_hours'])} | {fmt(row['S_err'])} | {vz} | {vt} "
                     f"| {fmt(row['core_h_per_T'])} | {fmt(row['S_sem_max'], 2)} "
                     f"| {q} |")
    t["ladder_table"] = "\n".join(lines)
    lines = ["| run | max Co asked | dt | steps | T reached | max Co seen | outcome |",
             "|---|---:|---:|---:|---:|---:|---|"]
    for st in stab:
        why = "" if st["failure"] is None else f": {st['failure']['reason']}"
        lines.append(f"| {st['name']} | {fmt(st['max_co'])} | {fmt(st['dt'])} | {st['steps']} | "
                     f"{fmt(st['T_reached'], 4)} | {fmt(st['co_max'])} | {st['outcome']}{why} |")
    t["stability_table"] = "\n".join(lines)
    lines = ["| run | model | opening | T reached | max Co seen | reason (log:line) |",
             "|---|---|---:|---:|---:|---|"]
    for f in load_failures(runs_dir):
        lines.append(f"| {f['name']} | {f['name'].split('_')[-1]} | "
                     f"{'0.5' if 'open050' in f['name'] else '1'} | {fmt(f['T_reached'], 4)} | "
                     f"{fmt(f['co_max'])} | {f['failure']['reason']} "
                     f"({f['failure']['log']}:{f['failure']['line']}) |")
    t["failures_table"] = "\n".join(lines) if len(lines) > 2 else "No run failed."
    t.update(profile_rows(runs))
    return t


def _main_runs(runs: dict[str, StudyRun]) -> list[StudyRun]:
    """The main and extra runs, 100 % before 50 %, by model."""
    return sorted((r for r in runs.values() if r.study["kind"] in ("main", "extra")),
                  key=lambda r: (-r.summary["opening"], r.summary["model"]))


def profile_rows(runs: dict[str, StudyRun]) -> dict[str, str]:
    """Table rows of the axial shape, the tangential fits and the separation zone, one per
    main run that exists (the prose around them need not change as runs are added)."""
    ax, fit, sep = [], [], []
    for r in _main_runs(runs):
        s, cells = r.summary, []
        for key in PROFILE_LINES:
            if key in r.profiles:
                x, vz, _ = r.profiles[key]
                ratio = round(float(vz[int(np.argmin(np.abs(x)))]) / float(np.nanmax(vz)), 2)
                cells.append(f"{axial_shape(ratio)} ({fmt(ratio, 2)})")
            else:
                cells.append("n/a")
            lo, sb = s["lamb_oseen"][key], s["solid_body"][key]
            better = {"lamb_oseen": "Lamb-Oseen", "solid_body": "solid-body"}.get(
                s["better_fit"][key], "n/a")
            fit.append(f"| {r.name} | {key} | {better} | {fmt(lo and lo['Omega'])} | "
                       f"{fmt(lo and lo['c'])} | {fmt(lo and lo['rms'])} | "
                       f"{fmt(sb and sb['Omega'])} | {fmt(sb and sb['rms'])} |")
        ax.append(f"| {r.name} | " + " | ".join(cells) + " |")
        zone = s["separation_zone_over_R"] or {}
        sep.append(f"- {r.name}: {fmt(s['separation_length_over_R'])} "
                   f"({fmt(zone.get('start'))}-{fmt(zone.get('end'))});")
    return {"axial_rows": "\n".join(ax), "fit_rows": "\n".join(fit),
            "sep_rows": "\n".join(sep)}


# @{name}, as in foamcases/templates/: braces alone stay free for the prose (LaTeX, shell).
PLACEHOLDER = re.compile(r"@\{([A-Za-z_][A-Za-z0-9_.]*)\}")


class _Strict(dict):
    def __missing__(self, key: str) -> str:
        raise KeyError(f"study/README.in.md uses @{{{key}}}, which no run in study/runs holds "
                       "(nor the cost table)")


SHARED = ("S_d", "z")  # the same for every mesh: also given without the mesh's prefix


@dataclass
class MeshStudy:
    mesh: str
    runs: dict[str, StudyRun]
    stab: list[dict]
    figs: list[tuple[str, str]] = field(default_factory=list)

    @property
    def dir(self) -> Path:
        return RUNS / self.mesh


def load_studies(runs_root: Path = RUNS) -> list[MeshStudy]:
    out = []
    for d in sorted(runs_root.iterdir()) if runs_root.is_dir() else []:
        if d.name.startswith("."):
            continue
        runs = load_runs(d)
        if runs:
            out.append(MeshStudy(d.name, runs, load_stability(d)))
    return out


CROSS_RUNS = ("open100_LDOEM", "open050_LDOEM", "open100_OEM", "open100_DOEM", "open100_MSM")


def cross_figures(studies: list[MeshStudy], figs: Path = FIGS,
                  draw: bool = True) -> list[tuple[str, str]]:
    """S(z) and the fluxes of the same runs on every mesh: what the mesh changes."""
    sw = {f"{st.mesh}/{n}": st.runs[n] for st in studies for n in CROSS_RUNS
          if n in st.runs and st.runs[n].summary["swirl_number"] is not None
          and sum(n in o.runs for o in studies) > 1}
    if not sw:
        return []
    if draw:
        figs.mkdir(parents=True, exist_ok=True)
        figures.plot_swirl(figs / "meshes_swirl_fluxes.png",
                           {k: _flux_z(r.summary) for k, r in sw.items()},
                           {k: _arr(r.summary["swirl_number"]) for k, r in sw.items()},
                           {k: _arr(r.summary["F_zz_norm"]) for k, r in sw.items()},
                           {k: _arr(r.summary["F_theta_z_norm"]) for k, r in sw.items()},
                           S_d=next(iter(sw.values())).summary["S_d"])
    return [("meshes_swirl_fluxes.png", "S(z) and the axial fluxes of the runs that both "
             "studies made, on each mesh")]


def published(studies: list[MeshStudy]) -> list[flowfeatures.Published]:
    """Every analysed run of every mesh, for the flow-features section."""
    return [flowfeatures.Published(st.mesh, r.name, r.study["kind"], r.summary,
                                   r.case.get("spec", {}), r.dir)
            for st in studies for r in st.runs.values()]


def context(studies: list[MeshStudy], cross: list[tuple[str, str]] | None = None,
            features: list[tuple[str, str]] | None = None) -> _Strict:
    ctx = _Strict(cost_values())
    ctx["cross.figures"] = "\n\n".join(f"![{c}](figures/{f})\n\n*{c}*" for f, c in cross or [])
    ctx.update(flowfeatures.placeholders(published(studies), features or []))
    for st in studies:
        v = {**values(st.runs, st.stab, st.dir), **tables(st.runs, st.stab, st.dir)}
        v["figures"] = "\n\n".join(f"![{c}](figures/{st.mesh}/{f})\n\n*{c}*"
                                    for f, c in st.figs)
        ctx.update({f"{st.mesh}.{k}": x for k, x in v.items()})
        ctx.update({k: x for k, x in v.items() if k == SHARED[0] or re.fullmatch(r"z\d+", k)})
    return ctx


def render(studies: list[MeshStudy], template: str | None = None,
           cross: list[tuple[str, str]] | None = None,
           features: list[tuple[str, str]] | None = None) -> str:
    if template is None:
        template = (STUDY / "README.in.md").read_text()
    ctx = context(studies, cross, features)
    # Names hold dots (mesh.run.measure.plane): a plain substitution, not str.format's.
    body = PLACEHOLDER.sub(lambda m: ctx[m.group(1)], template)
    return ("<!-- Generated by `make study-report` (python -m study.make_report) from "
            "study/runs/ and study/README.in.md: edit those, not this file. -->\n\n" + body)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--check", action="store_true",
                   help="fail if study/README.md is not what study/runs/ gives")
    a = p.parse_args(argv)
    studies = load_studies()
    if not studies:
        print("error: no run in study/runs/ (run `make study` first)", file=sys.stderr)
        return 2
    for st in studies:
        st.figs = make_figures(st.runs, FIGS / st.mesh, draw=not a.check)
    cross = cross_figures(studies, draw=not a.check)
    feats = flowfeatures.figures(published(studies), FIGS, draw=not a.check)
    text = render(studies, cross=cross, features=feats)
    if a.check:
        if text != (STUDY / "README.md").read_text():
            print("error: study/README.md differs from what study/runs/ gives: run "
                  "`make study-report`", file=sys.stderr)
            return 1
        print("study/README.md agrees with study/runs/")
        return 0
    (STUDY / "README.md").write_text(text)
    n = sum(len(st.runs) for st in studies)
    nfig = sum(len(st.figs) for st in studies) + len(cross) + len(feats)
    print(f"study/README.md and {nfig} figures in "
          "study/figures/ "
          f"from {n} runs on {', '.join(st.mesh for st in studies)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

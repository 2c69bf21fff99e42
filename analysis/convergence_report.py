"""`python -m analysis convergence`: the GCI (analysis.convergence) of every measure of
summary.json over three or more mesh levels, as convergence.md, convergence.json and one
figure per measure against the cell size."""

from __future__ import annotations

import csv
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

import outdirs

from . import corefit, measures
from .casemeasures import FIT_RADIUS
from .convergence import ConvergenceError, Triplet, cell_size, series
from .measured import PROFILE_LINES
from .readers import MissingData, case_record, fluid_volume

# Keys of summary.json that describe a case or hold a measure's error, not a measure.
META = {"path", "opening", "model", "mesh", "cells", "fluid_volume", "Re", "S_d",
        "planes_z_over_R", "face_layer_z_over_R", "sample_time", "averaging_window", "cost",
        "notes", "boundary_layer_delta_over_R", "stat_error", "cut", "flux_source"}
MATCH = ("opening", "model", "Re")  # what every level must share


@dataclass
class Level:
    name: str
    path: Path
    summary: dict
    cells: int
    volume: float
    h: float = 0.0
    profiles: dict = field(default_factory=dict)


def _profiles(d: Path, name: str) -> dict:
    out = {}
    for key in PROFILE_LINES:
        f = d / f"{name}_profile_{key}.csv"
        if f.exists():
            with f.open() as fh:
                rows = list(csv.reader(fh))[1:]
            a = np.array([[float(v) if v else np.nan for v in r] for r in rows])
            out[key] = (a[:, 0], a[:, 1], a[:, 2])
    return out


def _volume(summary: dict, d: Path) -> float:
    if summary.get("fluid_volume"):
        return float(summary["fluid_volume"])
    for where in (d, Path(summary.get("path", ""))):
        try:
            return fluid_volume(case_record(where))
        except (MissingData, KeyError, TypeError):
            continue
    raise ConvergenceError(f"levels: {d}: no fluid volume (summary.json has no fluid_volume, "
                           "and no readable case.json is there or at its case's path)")


def load_level(d: Path) -> Level:
    """A report directory (summary.json of one case) or a case directory (measured now)."""
    d = Path(d)
    if (d / "summary.json").is_file():
        try:
            data = json.loads((d / "summary.json").read_text())
        except ValueError as exc:
            raise ConvergenceError(f"levels: {d / 'summary.json'} unreadable ({exc})") from None
        if not isinstance(data, dict) or len(data) != 1:
            raise ConvergenceError(f"levels: {d / 'summary.json'} holds {len(data)} cases: "
                                   "give one report directory per mesh level")
        name, summary = next(iter(data.items()))
        profiles = _profiles(d, name)
        # a Lamb-Oseen fit without a core is null, also in a summary written before the check
        if profiles and "lamb_oseen" in summary and "better_fit" in summary:
            summary = corefit.review_summary(summary, profiles, FIT_RADIUS)
    elif (d / "case.json").is_file():
        from .report import measure_case

        r = measure_case(d)
        name, summary, profiles = r.name, r.summary, r.profiles
    else:
        raise ConvergenceError(f"levels: {d} is neither a report directory (summary.json) nor "
                               "a foamcases case (case.json)")
    if "Vz_axis_over_max" not in summary and profiles:  # the axial deficit, from the profiles
        summary = {**summary, "Vz_axis_over_max": {
            k: measures.axis_over_max(x, vz) if k in profiles else None for k, (x, vz, _) in
            ((k, profiles.get(k, (None, None, None))) for k in PROFILE_LINES)}}
    return Level(name, d, summary, int(summary["cells"]), _volume(summary, d),
                 profiles=profiles)


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def flatten(summary: dict) -> dict[str, tuple[float | None, float | None]]:
    """Every numeric measure of a summary by name (key, key.z3, key.z1.Omega), with its
    standard error where the summary has one: a sibling X_stderr, or X_sem's "sem" list."""
    n_planes = len(summary.get("planes_z_over_R") or [])
    out: dict[str, tuple[float | None, float | None]] = {}

    def leaf(name: str, v: object, se: object) -> None:
        if v is None or _is_number(v):
            out[name] = (None if v is None else float(v),
                         float(se) if _is_number(se) else None)

    for key, v in summary.items():
        if key in META or key.endswith(("_sem", "_stderr")):
            continue
        sem = summary.get(f"{key}_sem")
        sem = sem.get("sem") if isinstance(sem, dict) else None
        if isinstance(v, list):
            for k, x in enumerate(v):
                label = f"z{k}" if len(v) == n_planes else f"[{k}]"
                leaf(f"{key}.{label}", x, sem[k] if sem and k < len(sem) else None)
        elif isinstance(v, dict):
            for sub, x in v.items():
                if isinstance(x, dict):
                    for m, y in x.items():
                        if m != "rms" and not m.endswith("_stderr"):
                            leaf(f"{key}.{sub}.{m}", y, x.get(f"{m}_stderr"))
                else:
                    leaf(f"{key}.{sub}", x, None)
        else:
            leaf(key, v, summary.get(f"{key}_stderr"))
    return out


def _absent(name: str, summary: dict) -> bool:
    # No separation zone is a length of 0: the zone's measures have no value on that level.
    return name.startswith("separation_") and summary.get("separation_length_over_R") == 0.0


def check_levels(levels: list[Level]) -> list[Level]:
    """Sorted finest first; refused: fewer than 3, equal cell counts, different set-ups."""
    if len(levels) < 3:
        raise ConvergenceError(f"levels: need at least 3 mesh levels, got {len(levels)}")
    for key in MATCH:
        vals = {lv.name: lv.summary.get(key) for lv in levels}
        if len(set(map(str, vals.values()))) > 1:
            raise ConvergenceError(f"levels: {key} differs between the levels ("
                                   + ", ".join(f"{n}: {v}" for n, v in vals.items())
                                   + "): a convergence study compares one set-up on meshes")
    cells = sorted(lv.cells for lv in levels)
    same = sorted({c for c in cells if cells.count(c) > 1})
    if same:
        names = [lv.name for lv in levels if lv.cells in same]
        raise ConvergenceError(f"levels: {', '.join(names)} have the same cell count "
                               f"({', '.join(map(str, same))}): each level needs its own mesh")
    for lv in levels:
        lv.h = cell_size(lv.volume, lv.cells)
    return sorted(levels, key=lambda lv: lv.h)


def analyse(levels: list[Level]) -> dict:
    levels = check_levels(levels)
    flat = [flatten(lv.summary) for lv in levels]
    # Every measure of any level; a level without it (a fit with no core is one null where
    # the others have Omega and c) has no value there.
    names = list(dict.fromkeys(n for f in flat for n in f))
    names = [n for n in names if not any(m.startswith(n + ".") for m in names)]
    h = [lv.h for lv in levels]
    result: dict = {
        "reference": "Celik et al. 2008, J. Fluids Eng. 130, 078001",
        "levels": [{"name": lv.name, "path": str(lv.path), "cells": lv.cells,
                    "volume": lv.volume, "h": lv.h} for lv in levels],
        "ratios": [h[i + 1] / h[i] for i in range(len(h) - 1)],
        "measures": {}}
    for n in names:
        phi = [None if _absent(n, lv.summary) else f.get(n, (None, None))[0]
               for f, lv in zip(flat, levels, strict=True)]
        sem = [f.get(n, (None, None))[1] for f in flat]
        if all(v is None for v in phi):
            continue  # a measure no level has (not measured on these cases)
        absent = "no separation zone" if n.startswith("separation_") else None
        if n.startswith("lamb_oseen."):
            absent = "no vortex core found by the fit"
        trips = series(h, phi, sem, absent)
        result["measures"][n] = {"values": phi, "standard_errors": sem,
                                 "triplets": [_jsonable(t) for t in trips]}
    return result


def _jsonable(t: Triplet) -> dict:
    d = asdict(t)
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}


def _fmt(v: float | None, nd: int = 3) -> str:
    return "-" if v is None else f"{v:.{nd}g}"


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.2g} %"


def markdown(res: dict, names: list[str] | None = None) -> str:
    """The tables of convergence.md; names: only these measures (all by default)."""
    lv = res["levels"]
    if names is not None:
        res = {**res, "measures": {n: res["measures"][n] for n in names}}
    lines = ["# Grid convergence", "",
             "Generated by `python -m analysis convergence` (Celik et al. 2008, J. Fluids Eng. "
             "130, 078001; the method is in docs/convergence.md). Level 1 is the finest; the "
             "GCI is that of the three finest levels.", "",
             "| level | name | cells | h = (V/N)^(1/3) | r to the next finer |",
             "|---|---|---:|---:|---:|"]
    for i, x in enumerate(lv):
        r = _fmt(res["ratios"][i - 1]) if i else "-"
        lines.append(f"| {i + 1} | {x['name']} | {x['cells']} | {x['h']:.4g} | {r} |")
    low = [r for r in res["ratios"] if r < 1.3]
    if low:
        lines += ["", f"Refinement ratios {', '.join(f'{r:.3g}' for r in low)} are below 1.3, "
                  "the least Celik et al. recommend: the orders below are less reliable."]
    lines += ["", "## The three finest levels", "",
              "| measure | phi_1 | phi_2 | phi_3 | status | p | phi_ext | e_a | e_ext | "
              "GCI_fine | sampling s_1/phi_1 | flags and notes |",
              "|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---|"]
    for n, m in res["measures"].items():
        t = m["triplets"][0]
        why = "; ".join([*([t["reason"]] if t["reason"] else []), *t["flags"], *t["notes"]])
        lines.append(
            f"| {n} | " + " | ".join(_fmt(v, 4) for v in t["phi"]) + f" | {t['status']} | "
            f"{_fmt(t['p'])} | {_fmt(t['phi_ext'], 4)} | {_pct(t['e_a'])} | "
            f"{_pct(t['e_ext'])} | {_pct(t['gci_fine'])} | {_pct(t['sampling_rel'])} | "
            f"{why} |")
    if len(lv) > 3:
        lines += ["", "## Coarser triplets", "",
                  "| measure | levels | status | p | phi_ext | GCI_fine | flags and notes |",
                  "|---|---|---|---:|---:|---:|---|"]
        for n, m in res["measures"].items():
            for i, t in enumerate(m["triplets"][1:], start=2):
                why = "; ".join([*([t["reason"]] if t["reason"] else []), *t["flags"]])
                lines.append(f"| {n} | {i}-{i + 2} | {t['status']} | {_fmt(t['p'])} | "
                             f"{_fmt(t['phi_ext'], 4)} | {_pct(t['gci_fine'])} | {why} |")
    lines += ["", "Figures: `figures/<measure>.png` (the levels with their standard errors, the "
              "extrapolated value at h = 0 and the GCI band around the finest level)."]
    return "\n".join(lines) + "\n"


def plot(path: Path, name: str, h: list[float], m: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = m["triplets"][0]
    fig, ax = plt.subplots(figsize=(5, 3.5))
    pts = [(x, v, s) for x, v, s in zip(h, m["values"], m["standard_errors"], strict=True)
           if v is not None]
    if pts:
        x, v, s = zip(*pts, strict=True)
        ax.errorbar(x, v, yerr=[e or 0.0 for e in s], fmt="o-", color="C0", capsize=3,
                    label="levels (± standard error)")
    if t["phi_ext"] is not None:
        ax.plot([0.0], [t["phi_ext"]], "*", color="C3", ms=11, label="extrapolated")
    if t["gci_fine"] is not None and t["phi"][0] is not None:
        band = t["gci_fine"] * abs(t["phi"][0])
        ax.fill_between([0.0, h[0]], t["phi"][0] - band, t["phi"][0] + band, color="C1",
                        alpha=0.25, label="GCI_fine band")
    ax.set_xlim(left=0.0)
    ax.set_xlabel("cell size h = (V/N)^(1/3)")
    ax.set_ylabel(name)
    ax.set_title(f"{name}: {t['status']}", fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def write_convergence(dirs: list[Path], out: Path, force: bool = False) -> dict:
    """Load the levels, analyse them and write the output through a temporary sibling
    (outdirs.replacing, as an analysis output)."""
    if len(dirs) < 3:
        raise ConvergenceError(f"levels: need at least 3 mesh levels, got {len(dirs)}")
    target = Path(out).expanduser().resolve()
    for d in dirs:
        if Path(d).resolve() == target or target in Path(d).resolve().parents:
            raise ConvergenceError(f"--out {out} holds the level {d}: choose another directory")
    res = analyse([load_level(Path(d)) for d in dirs])
    h = [x["h"] for x in res["levels"]]
    try:
        with outdirs.replacing(out, "--out", "analysis", force) as tmp:
            (tmp / outdirs.REPORT_MARKER).write_text(json.dumps(
                {"tool": "analysis", "command": "convergence",
                 "levels": [x["path"] for x in res["levels"]]}) + "\n")
            (tmp / "convergence.json").write_text(json.dumps(res, indent=1, allow_nan=False)
                                                  + "\n")
            (tmp / "convergence.md").write_text(markdown(res))
            (tmp / "figures").mkdir()
            for n, m in res["measures"].items():
                plot(tmp / "figures" / f"{n}.png", n, h, m)
    except outdirs.OutDirError as exc:
        raise ConvergenceError(str(exc)) from None
    return res

"""The flow-feature measures (analysis.features, docs/measures.md) of the published study runs,
for the README: their scalars by run, each on the finest LDOEM run that has it, and by run
name the inputs and measures a run lacks. Everything is read from study/runs/ (summary.json,
case.json, the vortex-centre CSV series); nothing needs a case.

A measure is missing from a run in one of two ways: its key is null and ``notes`` says why
(the report ran, an input was not there), or the key is absent (the summary was written
before the measure existed). The samples that only ``--wall-stats`` and ``--plane-series``
write are named from the run's case.json.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foamcases.spec import CaseSpec

# The inputs, by name, that the feature measures need beyond the standard samples' profiles.
INPUTS = {
    "mean_field": "3-D mean field (UMean, UPrime2Mean, kMean of the latest written time)",
    "plane_means": "plane samples' UMean",
    "plane_stats": "plane samples' UPrime2Mean and kMean",
    "wall_stats": "wall statistics (`--wall-stats`)",
    "plane_series": "plane series (`--plane-series`)",
    "monitor": "monitor samples over the averaging window",
}
# The inputs a case has only when written with the option: read from case.json's spec.
SAMPLED: dict[str, Callable[[CaseSpec], bool]] = {
    "wall_stats": lambda spec: spec.wall_stats,
    "plane_series": lambda spec: spec.plane_series_T is not None}
SHORT = {"wall_stats": "wall statistics", "plane_series": "plane series"}
SERIES_PLANES = ("z1", "z3")

Value = float | int | str | None


@dataclass(frozen=True)
class Quantity:
    label: str
    get: Callable[[dict, dict], Value | tuple[None, str]]  # (record, summary) -> value
    digits: int = 3


@dataclass(frozen=True)
class Feature:
    key: str  # in summary.json
    title: str
    needs: str  # a key of INPUTS
    quantities: tuple[Quantity, ...]


def _short(reason: str | None) -> str | None:
    """The reason of a null in a few words: up to its first colon or semicolon."""
    if not reason:
        return None
    return reason.replace(";", ":").split(":")[0].strip()


def _or_why(value, why: str | None) -> Value | tuple[None, str]:
    return (None, _short(why) or "null") if value is None else value


def _largest(zones: list[dict], kind: str) -> dict | None:
    return max((z for z in zones if z["kind"] == kind), key=lambda z: z["volume"], default=None)


def _toroidal_length(rc: dict, _s: dict):
    z = _largest(rc["zones"], "toroidal")
    return (None, "no toroidal zone") if z is None else z["z_max"] - z["z_min"]


def _bl(k: int, key: str) -> Callable[[dict, dict], Value | tuple[None, str]]:
    def get(bl: dict, s: dict):
        z = s["planes_z_over_R"][k]
        p = next((p for p in bl["planes"] if math.isclose(p["z"], z)), None)
        if p is None:
            return None, f"no plane at z = {z:g} R"
        if key == "ratio":
            v = p["delta_99"] and p["delta_99"] / bl["estimate_delta_over_R"]
            return _or_why(v, p["reason"])
        return _or_why(p[key], p["reason"])
    return get


def _liner(key: str, sub: str | None = None) -> Callable[[dict, dict], Value | tuple[None, str]]:
    def get(ws: dict, _s: dict):
        p = ws["patches"].get("liner")
        if p is None:
            return None, "no liner patch"
        v = p[key] if sub is None else (p[key] or {}).get(sub)
        return _or_why(v, "no faces")
    return get


def _wander(plane: str, key: str) -> Callable[[dict, dict], Value | tuple[None, str]]:
    def get(vm: dict, _s: dict):
        w = vm.get(plane)
        if w is None:
            return None, f"no {plane} series"
        return _or_why(w[key], w.get("reason"))
    return get


def _pod(plane: str, n: int) -> Callable[[dict, dict], Value | tuple[None, str]]:
    def get(pd: dict, _s: dict):
        d = pd.get(plane)
        if d is None:
            return None, "under 2 samples"
        e = d["energy_fraction"][:n]
        return sum(e) if len(e) == n else (None, f"{len(e)} modes")
    return get


def _res(region: str, key: str) -> Callable[[dict, dict], Value | tuple[None, str]]:
    def get(r: dict, _s: dict):
        d = r.get(region)
        return (None, f"no {region}") if d is None else _or_why(d[key], "no cells")
    return get


def _line(r0: float) -> Callable[[dict, dict], Value | tuple[None, str]]:
    def get(sr: dict, _s: dict):
        ln = next((ln for ln in sr["lines"] if math.isclose(ln["r_seed"], r0)), None)
        if ln is None:
            return None, "not seeded"
        return _or_why(ln["revolutions"], ln["reason"])
    return get


FEATURES = (
    Feature("recirculation", "Recirculation zones (mean V_z < 0)", "mean_field", (
        Quantity("volume (R^3)", lambda rc, s: rc["total_volume"]),
        Quantity("zones", lambda rc, s: len(rc["zones"])),
        Quantity("largest zone", lambda rc, s: rc["zones"][0]["kind"] if rc["zones"]
                 else "none"),
        Quantity("toroidal zone length (R)", _toroidal_length),
        Quantity("central zone volume (R^3)", lambda rc, s: sum(
            z["volume"] for z in rc["zones"] if z["kind"] == "central")),
    )),
    Feature("streamline_rotation", "Streamline rotation, z_0 to z_6 (revolutions)", "mean_field",
            tuple(Quantity(f"from r = {r0:g} R", _line(r0)) for r0 in (0.2, 0.4, 0.6, 0.8))),
    Feature("liner_boundary_layer", "Liner boundary layer", "plane_means", (
        Quantity("delta_99 at z_1 (R)", _bl(1, "delta_99")),
        Quantity("delta_99 at z_3 (R)", _bl(3, "delta_99")),
        Quantity("delta* at z_3 (R)", _bl(3, "delta_star")),
        Quantity("delta_99 / estimate at z_3", _bl(3, "ratio")),
        Quantity("first cell y at z_3 (R)", _bl(3, "y_first")),
    )),
    Feature("wall_stats", "Wall shear stress and y+ (liner)", "wall_stats", (
        Quantity("y+ mean", _liner("yplus_mean")),
        Quantity("y+ max", _liner("yplus_max")),
        Quantity("share y+ > 5", _liner("yplus_fraction_above", "5"), 2),
        Quantity("tau_w mean (V_b^2)", _liner("tau_mean")),
        Quantity("c_f", _liner("cf_mean")),
        Quantity("y+ mean, all walls", lambda ws, s: ws["all_walls"]["yplus_mean"]),
    )),
    Feature("vortex_core_motion", "Vortex-core motion", "plane_series", (
        Quantity("rms wander z_1 (R)", _wander("z1", "rms_radius")),
        Quantity("rms wander z_3 (R)", _wander("z3", "rms_radius")),
        Quantity("mean offset z_1 (R)", _wander("z1", "mean_offset")),
        Quantity("St z_1", _wander("z1", "St")),
        Quantity("St z_3", _wander("z3", "St")),
    )),
    Feature("pod", "POD of the plane series (energy share)", "plane_series", (
        Quantity("mode 1, z_1", _pod("z1", 1), 2),
        Quantity("modes 1-2, z_1", _pod("z1", 2), 2),
        Quantity("mode 1, z_3", _pod("z3", 1), 2),
        Quantity("modes 1-2, z_3", _pod("z3", 2), 2),
    )),
    Feature("resolution", "Resolution, Pope's M (volume)", "mean_field", (
        Quantity("M > 0.2, cylinder (volume share)",
                 _res("cylinder", "volume_fraction_M_above"), 2),
        Quantity("M mean, cylinder", _res("cylinder", "M_volume_mean"), 2),
        Quantity("M > 0.2, domain (volume share)", _res("domain", "volume_fraction_M_above"),
                 2),
    )),
    Feature("resolution_planes", "Resolution, Pope's M (planes)", "plane_stats", (
        Quantity("M > 0.2, z_1 (area share)", _res("z1", "volume_fraction_M_above"), 2),
        Quantity("M > 0.2, z_3 (area share)", _res("z3", "volume_fraction_M_above"), 2),
        Quantity("M > 0.2, meridional (area share)",
                 _res("meridional", "volume_fraction_M_above"), 2),
    )),
    Feature("monitor_turbulence", "Monitor point: turbulence", "monitor", (
        Quantity("intensity", lambda mt, s: mt["intensity"]),
        Quantity("k (V_b^2)", lambda mt, s: mt["k"]),
        Quantity("spectral slope", lambda mt, s: _or_why(mt["slope"], mt["reason"])),
    )),
)
KEYS = tuple(f.key for f in FEATURES)


@dataclass
class Published:
    """One published run, as the features section sees it."""
    mesh: str
    name: str
    kind: str
    summary: dict
    spec: CaseSpec  # its case.json's, as written (CaseRecord.read(dir, strict=False).spec)
    dir: Path

    def __post_init__(self) -> None:
        # study/make_report.py gives case.json's "spec" object as it read the file
        if isinstance(self.spec, dict):
            self.spec = CaseSpec.as_written(self.spec)

    @property
    def key(self) -> str:
        return f"{self.mesh}/{self.name}"

    @property
    def cells(self) -> int:
        return self.summary["cells"]


def not_written(run: Published) -> list[str]:
    """The inputs its case was written without (case.json), by key of INPUTS."""
    return [k for k, has in SAMPLED.items() if not has(run.spec)]


def without_value(run: Published) -> dict[str, str]:
    """Measure key -> why it has no value: absent (the summary is older than the measure) or
    null with its reason from notes."""
    out = {}
    notes = run.summary.get("notes") or {}
    for f in FEATURES:
        if f.key not in run.summary:
            out[f.key] = "older"
        elif run.summary[f.key] is None:
            out[f.key] = _short(notes.get(f.key)) or "null"
    return out


def fmt(v: Value | tuple[None, str], digits: int = 3) -> str:
    if isinstance(v, tuple):
        return f"n/a ({v[1]})"
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, str | int) and not isinstance(v, bool):
        return str(v)
    return f"{v:.{digits}g}"


def value(run: Published, f: Feature, q: Quantity) -> Value | tuple[None, str]:
    rec = run.summary.get(f.key)
    if rec is None:
        return None, ("not measured" if f.key not in run.summary else "null")
    return q.get(rec, run.summary)


# The finest LDOEM run: most cells; of equal meshes the main run before the ladder, the extra
# and the spin-up; inlet turbulence is another flow and is left out.
KIND_RANK = {"main": 3, "ladder": 2, "extra": 1, "spinup": 0}


def _plain_ldoem(run: Published, opening: float) -> bool:
    return (run.summary["model"] == "LDOEM" and math.isclose(run.summary["opening"], opening)
            and not run.spec.inlet_intensity)


def finest_with(runs: list[Published], f: Feature, opening: float) -> Published | None:
    have = [r for r in runs if _plain_ldoem(r, opening) and r.summary.get(f.key) is not None]
    return max(have, key=lambda r: (r.cells, KIND_RANK.get(r.kind, -1), r.name), default=None)


OPENINGS = (1.0, 0.5)


def _pct(opening: float) -> str:
    return f"{round(opening * 100)} %"


def finest_table(runs: list[Published]) -> str:
    """Each measure's scalars on the finest LDOEM run that has it, at each opening; the
    measures no LDOEM run has yet are named below the table."""
    lines = ["| measure | quantity | " + " | ".join(f"{_pct(o)} open | run (cells)"
                                                 for o in OPENINGS) + " |",
             "|---|---|" + "---:|---|" * len(OPENINGS)]
    none = []
    for f in FEATURES:
        best = [finest_with(runs, f, o) for o in OPENINGS]
        if all(b is None for b in best):
            none.append(f"`{f.key}`")
            continue
        for i, q in enumerate(f.quantities):
            cells = []
            for b in best:
                cells += (["none yet", "-"] if b is None else
                          [fmt(value(b, f, q), q.digits), f"{b.key} ({b.cells})"])
            lines.append(f"| {f.title if i == 0 else ''} | {q.label} | " + " | ".join(cells)
                         + " |")
    if len(none) == len(FEATURES):
        return "No LDOEM run has a value of any flow-feature measure yet."
    text = "\n".join(lines)
    if none:
        text += f"\n\nNo LDOEM run has a value of {', '.join(none)} yet."
    return text


def finer_without(runs: list[Published]) -> str:
    """The LDOEM runs that lack a measure and are finer than the run its value comes from
    (or are the finest LDOEM runs, where no run has it)."""
    said = []
    for o in OPENINGS:
        plain = [r for r in runs if _plain_ldoem(r, o)]
        if not plain:
            continue
        top = max(r.cells for r in plain)
        best = {f.key: finest_with(runs, f, o) for f in FEATURES}
        if all(b is None for b in best.values()):
            finest = sorted(r.key for r in plain if r.cells == top)
            said.append(f"At {_pct(o)} open no LDOEM run has a flow-feature value yet; the "
                        f"finest ({top} cells: {', '.join(finest)}) lack every measure.")
            continue
        lacking: dict[str, list[str]] = {}
        for f in FEATURES:
            b = best[f.key]
            for r in plain:
                if r.summary.get(f.key) is None and (
                        r.cells > b.cells if b is not None else r.cells == top):
                    lacking.setdefault(r.key, []).append(f"`{f.key}`")
        if not lacking:
            said.append(f"At {_pct(o)} open every value comes from the finest LDOEM run.")
            continue
        items = []
        for key, keys in sorted(lacking.items(), key=lambda kv: (-_cells(runs, kv[0]), kv[0])):
            what = "every measure" if len(keys) == len(FEATURES) else ", ".join(keys)
            items.append(f"{key} ({_cells(runs, key)} cells) lacks {what}")
        said.append(f"At {_pct(o)} open, LDOEM runs finer than the one a value comes from (or "
                    f"the finest, where no run has the measure): {'; '.join(items)}.")
    return " ".join(said)


def _cells(runs: list[Published], key: str) -> int:
    return next(r.cells for r in runs if r.key == key)


def value_tables(runs: list[Published]) -> str:
    """One table per measure: a row per published run that has it."""
    out = []
    for f in FEATURES:
        have = sorted((r for r in runs if r.summary.get(f.key) is not None),
                      key=lambda r: (r.mesh, -r.cells, r.name))
        if not have:
            continue
        out += [f"**{f.title}** (`{f.key}`; needs the {INPUTS[f.needs]})", "",
                "| run | cells | " + " | ".join(q.label for q in f.quantities) + " |",
                "|---|---:|" + "---:|" * len(f.quantities)]
        out += [f"| {r.key} | {r.cells} | " + " | ".join(
            fmt(value(r, f, q), q.digits) for q in f.quantities) + " |" for r in have]
        out.append("")
    if not out:
        return ("No published run has a value of any flow-feature measure yet (the table "
                "below says what each lacks).")
    return "\n".join(out).rstrip("\n")


ORDER = {"main": 0, "extra": 1, "ladder": 2, "spinup": 3}


def missing_table(runs: list[Published]) -> str:
    """By run name: the inputs its case was written without, and the measures without a
    value with the reason."""
    lines = ["| run | cells | inputs not written | measures without a value (why) |",
             "|---|---:|---|---|"]
    for r in sorted(runs, key=lambda r: (r.mesh, ORDER.get(r.kind, 9), r.name)):
        nw = ", ".join(SHORT[k] for k in not_written(r)) or "-"
        wv = without_value(r)
        older = [k for k, why in wv.items() if why == "older"]
        parts = []
        if len(older) == len(FEATURES):
            parts.append("all (its summary is older than the measures)")
        elif older:
            parts.append(", ".join(f"`{k}`" for k in older) + " (summary older than the "
                         "measure)")
        parts += [f"`{k}` ({why})" for k, why in wv.items() if why != "older"]
        lines.append(f"| {r.key} | {r.cells} | {nw} | {'; '.join(parts) or '-'} |")
    return "\n".join(lines)


def counts(runs: list[Published]) -> str:
    """One paragraph: how many runs carry every measure, and what the others lack."""
    every = [r.key for r in runs if not without_value(r)]
    older = sum(any(w == "older" for w in without_value(r).values()) for r in runs)
    text = (f"Of the {len(runs)} analysed runs, "
            + (f"{len(every)} carry every measure ({', '.join(every)})." if every
               else "none carries every measure yet."))
    nw = {k: sum(k in not_written(r) for r in runs) for k in SAMPLED}
    text += (f" {nw['wall_stats']} were written without the wall statistics and "
             f"{nw['plane_series']} without the plane series; {older} have a summary older "
             "than the measures.")
    return text


def read_series(run: Published, plane: str) -> tuple[np.ndarray, ...] | None:
    """(t V_b / R, x_c / R, y_c / R) of the published vortex-centre series, or None."""
    f = run.dir / f"{run.name}_vortex_centre_{plane}.csv"
    if not f.exists():
        return None
    with f.open() as fh:
        rows = list(csv.DictReader(fh))
    return tuple(np.array([float(r[k]) for r in rows]) for k in ("t", "x_c", "y_c"))


def with_series(runs: list[Published]) -> list[Published]:
    """The runs with published vortex-centre series on every series plane."""
    return [r for r in runs if all(read_series(r, p) is not None for p in SERIES_PLANES)]


def figures(runs: list[Published], figs: Path, draw: bool = True) -> list[tuple[str, str]]:
    """The vortex-core motion of the finest LDOEM run at each opening that published its
    series, drawn from those CSV files (the centre's path and its spectrum)."""
    out = []
    for o in OPENINGS:
        have = [r for r in with_series(runs) if _plain_ldoem(r, o)]
        if not have:
            continue
        r = max(have, key=lambda r: (r.cells, KIND_RANK.get(r.kind, -1), r.name))
        fn = f"vortex_motion_open{round(o * 100):03d}.png"
        if draw:
            from analysis import featurefigures, vortexmotion

            figs.mkdir(parents=True, exist_ok=True)
            by_plane = {}
            for p in SERIES_PLANES:
                t, xc, yc = read_series(r, p)
                vm = (r.summary.get("vortex_core_motion") or {}).get(p) or {}
                spectrum = (vortexmotion.precession_spectrum(t, xc, yc)
                            if vm.get("St") is not None and t.size >= 8 else None)
                by_plane[p] = {"t": t, "xc": xc, "yc": yc, "spectrum": spectrum}
            featurefigures.plot_vortex_motion(figs / fn, by_plane, r.key)
        out.append((fn, f"Vortex-core motion of {r.key} ({_pct(o)} open, {r.cells} cells): "
                    "the centre's path on z_1 and z_3 and the spectrum of its motion, from "
                    "the run's published series"))
    return out


def placeholders(runs: list[Published], figs: list[tuple[str, str]]) -> dict[str, str]:
    v = {"features.counts": counts(runs)}
    v["features.finest_table"] = finest_table(runs)
    v["features.finer_without"] = finer_without(runs)
    v["features.value_tables"] = value_tables(runs)
    v["features.missing_table"] = missing_table(runs)
    v["features.figures"] = ("\n\n".join(f"![{c}](figures/{f})\n\n*{c}*" for f, c in figs)
                             or "No published run has vortex-centre series yet, so there is "
                             "no figure of the vortex-core motion.")
    return v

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

from . import recirculation
from .readers import MissingData, read_full_field

KEYS = ("recirculation",)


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
    for key in KEYS:
        s[key] = None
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
    return lines


def draw(out: Path, results) -> list[tuple[str, str]]:
    """The feature measures' figures; (file name, caption) of each."""
    return []


def compare(coarse, fine) -> dict:
    """Differences of the feature measures of a coarser copy against the finer case."""
    d: dict = {}
    a, b = coarse.summary.get("recirculation"), fine.summary.get("recirculation")
    if a and b:
        d["recirculation_volume_diff"] = a["total_volume"] - b["total_volume"]
    return d

"""Start a case from another case's fields (mapFields), so runs can share one spin-up."""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable
from pathlib import Path

from .dictionaries import read_case
from .spec import CaseSpec

# Parameters that fix the domain and its patches: a source must match them for
# `mapFields -consistent` to be meaningful.
GEOMETRY = ("R", "opening", "L_c", "R_e", "L_e", "core_fraction", "V_b")
# Derived lengths (h and R_i may be given or derived: compare what the mesh is built from).
DERIVED = ("port_height", "inlet_radius", "z_piston")
# Written by fieldAverage or as old-time levels: they belong to the source run, not this one.
DROP_PREFIXES = ("UMean", "UPrime2Mean", "pMean", "pPrime2Mean", "kMean", "nutMean")
DROP_SUFFIXES = ("_0",)


class InitError(ValueError):
    pass


def source_time(src: Path) -> str:
    """The name of the source's latest written (reconstructed) time directory after 0."""
    names = []
    for d in Path(src).iterdir():
        try:
            t = float(d.name)
        except ValueError:
            continue
        if d.is_dir() and t > 0 and (d / "U").exists():
            names.append((t, d.name))
    if not names:
        raise InitError(f"--map-from {src}: no written time after 0 with a U field "
                        "(run the source first; a parallel run must be reconstructed)")
    return max(names)[1]


def check_source(spec: CaseSpec, src: Path) -> dict:
    """What case.json records of the source; refuses a different geometry or a late source."""
    src = Path(src).resolve()
    sspec, _ = read_case(src)
    diff = [k for k in GEOMETRY if getattr(sspec, k) != getattr(spec, k)]
    diff += [k for k in DERIVED if not math.isclose(getattr(sspec, k), getattr(spec, k),
                                                    rel_tol=1e-9)]
    if diff:
        pairs = ", ".join(f"{k} {getattr(sspec, k)} vs {getattr(spec, k)}" for k in diff)
        raise InitError(f"--map-from {src}: the source's geometry differs ({pairs}); "
                        "mapFields -consistent needs the same domain")
    if (src / "run.json").exists():
        status = json.loads((src / "run.json").read_text()).get("status")
        if status != "finished":
            raise InitError(f"--map-from {src}: its run did not finish (status {status}); "
                            "resume it first")
    name = source_time(src)
    t = float(name)
    if t >= spec.end_time - 0.5 * spec.dt_initial:  # written times carry round-off
        raise InitError(f"--map-from {src}: its latest time t = {t:g} (T = "
                        f"{t / spec.t_scale:g}) is not before this case's T_2 = {spec.T_2:g}")
    return {"case": str(src), "time": name, "T": t / spec.t_scale}


# Written once the mapping succeeded: a time directory without it holds 0/'s uniform fields.
MAPPED = ".mapped"


def is_mapped(case: Path) -> bool:
    return (Path(case) / MAPPED).exists()


def map_fields(case: Path, init: dict, run_simple: Callable[..., Path],
               log_fn: Callable[[str], None]) -> None:
    """Copy 0/ to the source's time, map the source's fields onto it, drop its averages."""
    case = Path(case)
    if not (Path(init["case"]) / init["time"] / "U").exists():
        # mapFields -sourceTime would silently take the nearest time instead.
        raise InitError(f"source {init['case']} has no U at t = {init['time']} any more")
    target = case / init["time"]
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(case / "0", target)
    try:
        run_simple(case, "mapFields",
                   ["mapFields", init["case"], "-sourceTime", init["time"], "-consistent"],
                   log_fn)
    except Exception:
        shutil.rmtree(target)  # not the uniform 0/ fields under the source's time
        raise
    for f in list(target.iterdir()):
        if f.name.startswith(DROP_PREFIXES) or f.name.endswith(DROP_SUFFIXES) \
                or f.name in ("uniform", "Co", "phi"):
            shutil.rmtree(f) if f.is_dir() else f.unlink()
    (case / MAPPED).write_text(f"{init['case']} {init['time']}\n")

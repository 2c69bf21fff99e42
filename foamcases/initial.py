"""Start a case from another case's fields (mapFields), so runs can share one spin-up."""

from __future__ import annotations

import math
import re
import shutil
from collections.abc import Callable
from pathlib import Path

from .caserecord import CaseRecord, InitFrom
from .errors import RunError
from .paths import check_foam_path
from .records import read_record
from .spec import CaseSpec

# Parameters that fix the domain and its patches: a source must match them for
# `mapFields -consistent` to be meaningful.
GEOMETRY = ("R", "opening", "L_c", "R_e", "L_e", "core_fraction", "V_b")
# Derived lengths (h and R_i may be given or derived: compare what the mesh is built from).
DERIVED = ("port_height", "inlet_radius", "z_piston")
# OpenFOAM ends every file it writes with this line: a file without it was cut short.
END_DIVIDER = "// ************************************************************************* //"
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


def check_source(spec: CaseSpec, src: Path) -> InitFrom:
    """What case.json records of the source; refuses a different geometry or a late source."""
    src = check_foam_path(src, "--map-from")
    sspec = CaseRecord.read(src).spec
    diff = [k for k in GEOMETRY if getattr(sspec, k) != getattr(spec, k)]
    diff += [k for k in DERIVED if not math.isclose(getattr(sspec, k), getattr(spec, k),
                                                    rel_tol=1e-9)]
    if diff:
        pairs = ", ".join(f"{k} {getattr(sspec, k)} vs {getattr(spec, k)}" for k in diff)
        raise InitError(f"--map-from {src}: the source's geometry differs ({pairs}); "
                        "mapFields -consistent needs the same domain")
    if (src / "run.json").exists():
        status = read_record(src / "run.json").get("status")
        if status != "finished":
            raise InitError(f"--map-from {src}: its run did not finish (status {status}); "
                            "resume it first")
    name = source_time(src)
    t = float(name)
    if t >= spec.end_time - 0.5 * spec.dt_initial:  # written times carry round-off
        raise InitError(f"--map-from {src}: its latest time t = {t:g} (T = "
                        f"{t / spec.t_scale:g}) is not before this case's T_2 = {spec.T_2:g}")
    t0 = t / spec.t_scale
    last = spec.last_write_T(t0)
    if last is None or last < spec.T_1 - 1e-9 * spec.T_2:
        # Writes come every write interval from the first time, the source's here.
        raise InitError(f"write_interval_T = {spec.write_interval_T:g} writes no fields in "
                        f"[max(T_1, T_0), T_2] = [{max(spec.T_1, t0):.6g}, {spec.T_2:g}] of a "
                        f"run started at the source's T_0 = {t0:.6g}: it must be in (0, "
                        f"{spec.T_2 - max(spec.T_1, t0):.6g}]")
    for field in sorted(p.name for p in (src / name).iterdir() if p.is_file()):
        problem = field_file_problem(src / name / field)
        if problem:
            raise InitError(f"--map-from {src}: {src / name / field} {problem}; mapFields "
                            "would skip it (restore the file, or map from another time)")
    return InitFrom(str(src), name, t0)


def field_file_problem(path: Path) -> str | None:
    """Why an OpenFOAM field file cannot be read whole (no header, or cut short), or None.
    Reads its first and last bytes only: a field may be large."""
    try:
        with Path(path).open("rb") as fh:
            head = fh.read(4096)
            fh.seek(0, 2)
            size = fh.tell()
            fh.seek(max(0, size - 256))
            tail = fh.read()
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    if size == 0:
        return "is empty"
    if b"FoamFile" not in head:
        return "has no FoamFile header"
    if END_DIVIDER.encode() not in tail:
        return "is cut short (it does not end with OpenFOAM's closing line)"
    return None


def unmapped_fields(log_text: str, fields: list[str]) -> list[str]:
    """The fields mapFields did not map: it says "interpolating NAME" for each it maps and
    skips an unreadable one with a warning only."""
    done = set(re.findall(r"^\s*interpolating (\S+)\s*$", log_text, re.M))
    return [f for f in fields if f not in done]


# Written once the mapping succeeded: a time directory without it holds 0/'s uniform fields.
MAPPED = ".mapped"


def is_mapped(case: Path) -> bool:
    return (Path(case) / MAPPED).exists()


def map_fields(case: Path, init: InitFrom, run_simple: Callable[..., Path],
               log_fn: Callable[[str], None]) -> None:
    """Copy 0/ to the source's time, map the source's fields onto it, drop its averages."""
    case = Path(case)
    if not (Path(init.case) / init.time / "U").exists():
        # mapFields -sourceTime would silently take the nearest time instead.
        raise InitError(f"source {init.case} has no U at t = {init.time} any more")
    target = case / init.time
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(case / "0", target)
    fields = sorted(p.name for p in target.iterdir() if p.is_file())
    try:
        log = run_simple(case, "mapFields",
                         ["mapFields", init.case, "-sourceTime", init.time,
                          "-consistent"], log_fn)
        text = log.read_text(errors="replace")
        missing = unmapped_fields(text, fields)
        if missing:
            lines = text.splitlines()
            line = next((i + 1 for i, s in enumerate(lines) if "FOAM Warning" in s), None)
            said = re.findall(r'Reading "([^"]+)"', text)
            why = f" (it could not read {', '.join(said)})" if said else ""
            raise RunError(f"mapFields did not map {', '.join(missing)} from {init.case} "
                           f"at t = {init.time}{why}: the run would start with 0/'s "
                           "uniform values there", log, line)
    except BaseException:
        shutil.rmtree(target)  # not the uniform 0/ fields under the source's time
        raise
    for f in list(target.iterdir()):
        if f.name.startswith(DROP_PREFIXES) or f.name.endswith(DROP_SUFFIXES) \
                or f.name in ("uniform", "Co", "phi"):
            shutil.rmtree(f) if f.is_dir() else f.unlink()
    (case / MAPPED).write_text(f"{init.case} {init.time}\n")

"""What the study keeps of a run in git, and the same rules applied to runs already committed.

    python -m study.publish [--results DIR] [--only MESH/NAME,...] [--check]

A run's results (study/runs/<mesh>/<run>/) are its scalars and derived series, not fields:
summary.json and the other records, report.md, the solver log's tail, the CSV series (mean
profiles, S(z), the monitor point thinned to about MONITOR_ROWS rows and rounded, the vortex
centre and the POD coefficients over time) and, of a main or extra run, the three maps of the
mean flow on the meridional plane that the study's README shows (KEPT_FIGURES). The analysis
report's other figures are left out: snapshots of fields (instantaneous |U|, Pope's M and the
POD modes on the planes) and plots of series that stay in the CSV files (the study draws its
own figures from those). A run then stays under about BUDGET bytes: the committed runs take
about 160 kB (a main run) and 50 kB (the others).

The study driver applies ``trim`` to every run it publishes. This command applies it to runs
published before, from their own files (no case needed); it is idempotent. --check changes
nothing and fails if a run is not as trim leaves it, or larger than BUDGET by more than a
quarter.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
from pathlib import Path

import outdirs

STUDY = Path(__file__).resolve().parent
RUNS = STUDY / "runs"
BUDGET = 200_000  # bytes a run aims at; --check refuses one above 1.25 times that
# The maps of the mean flow that the README's per-run tables show (main and extra runs).
KEPT_FIGURES = ("_meridional_UMean.png", "_streamlines.png", "_meridional_vorticity.png")
FIGURE_KINDS = ("main", "extra")
# The kept maps are stored at most MAX_WIDTH pixels wide where that makes them smaller (the
# README shows them a third of a page wide), with a palette of PALETTE colours.
MAX_WIDTH = 900
PALETTE = 128
# About 0.005 T between rows over the study's windows, under the monitor's integral time.
MONITOR_ROWS = 600
MONITOR = "*_monitor_U.csv"
# The series kept as CSV: (file pattern, significant digits of the first column and of the
# others, rows kept at most about, or None for all). Times are steps of about 1e-4 T over
# tens of T; velocities in V_b, centres in R, POD coefficients. The profiles keep 6 digits
# (the README's numbers from them, 2 or 3 digits, are the same as from 8).
SERIES = ((MONITOR, (7, 4), MONITOR_ROWS), ("*_vortex_centre_z*.csv", (7, 5), None),
          ("*_pod_z*.csv", (7, 5), None), ("*_profile_z*.csv", (6, 6), None))
FIGURE_LINE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")
LEFT_OUT = ("Figures of the analysis report that the study does not keep in git "
            "(study/publish.py) are left out here; their numbers are in summary.json and the "
            "CSV files.")


def kept_figure(name: str, kind: str | None) -> bool:
    return kind in FIGURE_KINDS and name.endswith(KEPT_FIGURES)


def trim(out: Path, record: dict) -> None:
    """Bring the results directory out to what the study keeps; record is the run's
    study_run.json (its kind says which figures stay), updated with how the monitor series
    was thinned. Idempotent."""
    out = Path(out)
    for png in sorted(out.glob("*.png")):
        if kept_figure(png.name, record.get("kind")):
            downsize(png)
        else:
            png.unlink()
    md = out / "report.md"
    if md.exists():
        md.write_text(prune_figures(md.read_text(), {p.name for p in out.iterdir()}))
    for pattern, digits, rows in SERIES:
        for f in sorted(out.glob(pattern)):
            lines = f.read_text().splitlines()
            # every k-th row (summary.json's statistics were computed from every sample)
            every = max(1, (len(lines) - 1) // rows) if rows else 1
            body = [_round_row(r, digits) for r in lines[1::every]]
            f.write_text("\n".join(lines[:1] + body) + "\n")
            if pattern == MONITOR:
                record["monitor_csv_every_nth_step"] = \
                    record.get("monitor_csv_every_nth_step", 1) * every


def downsize(png: Path) -> None:
    """The figure MAX_WIDTH pixels wide, where that file is smaller than the one there (a
    colour map shrinks; a line plot resampled may not)."""
    import io

    from PIL import Image

    with Image.open(png) as im:
        if im.width <= MAX_WIDTH:
            return
        rgb = im.convert("RGB")
    small = rgb.resize((MAX_WIDTH, round(rgb.height * MAX_WIDTH / rgb.width)),
                       Image.Resampling.LANCZOS)
    buf = io.BytesIO()
    small.quantize(colors=PALETTE, method=Image.Quantize.MEDIANCUT).save(buf, format="PNG",
                                                                         optimize=True)
    if buf.tell() < png.stat().st_size:
        png.write_bytes(buf.getvalue())


def _round_row(row: str, digits: tuple[int, int]) -> str:
    """The first column (time) to digits[0] significant digits, the others to digits[1]."""
    return ",".join(_sig(c, digits[0] if i == 0 else digits[1])
                    for i, c in enumerate(row.split(",")))


def _sig(cell: str, digits: int) -> str:
    try:
        return f"{float(cell):.{digits}g}"
    except ValueError:
        return cell  # an empty cell stays empty


def prune_figures(text: str, present: set[str]) -> str:
    """report.md without the figures that are not in the directory (the image line, its
    italic caption and the blank lines after them); a line under "## Figures" says so."""
    lines, out, i, dropped = text.splitlines(), [], 0, False
    while i < len(lines):
        m = FIGURE_LINE.fullmatch(lines[i].strip())
        if not (m and m.group(1) not in present):
            out.append(lines[i])
            i += 1
            continue
        dropped = True
        i += 1
        while i < len(lines) and not lines[i].strip():
            i += 1
        if i < len(lines) and re.fullmatch(r"\*[^*].*\*", lines[i].strip()):
            i += 1
        while i < len(lines) and not lines[i].strip():
            i += 1
    if dropped and LEFT_OUT not in out:
        at = next((k + 1 for k, s in enumerate(out) if s.strip() == "## Figures"), len(out))
        out[at:at] = ["", LEFT_OUT]
    return "\n".join(out).rstrip("\n") + "\n"


def size(d: Path) -> int:
    return sum(p.stat().st_size for p in Path(d).iterdir() if p.is_file())


def published(results: Path = RUNS) -> list[Path]:
    return sorted(p.parent for p in Path(results).glob(f"[!.]*/[!.]*/{outdirs.STUDY_MARKER}"))


def republish(out: Path) -> bool:
    """Apply trim to a published run from its own files, through a temporary sibling that
    takes its place (outdirs.replacing: a directory that is not a study run's is refused).
    False when it is already as trim leaves it (then nothing is written)."""
    out = Path(out)
    what = f"results of {out.parent.name}/{out.name}"
    outdirs.check_replaceable(out, what, "study", force=True)
    if not needs_trim(out):
        return False
    with outdirs.replacing(out, what, "study", force=True) as tmp:
        for f in out.iterdir():
            if f.is_file():
                shutil.copy2(f, tmp / f.name)
        record = json.loads((tmp / outdirs.STUDY_MARKER).read_text())
        trim(tmp, record)
        (tmp / outdirs.STUDY_MARKER).write_text(json.dumps(record, indent=2) + "\n")
    return True


def needs_trim(out: Path) -> bool:
    """Whether trim would change a published run (tried on a copy)."""
    import tempfile

    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t) / out.name
        shutil.copytree(out, tmp)
        record = json.loads((tmp / outdirs.STUDY_MARKER).read_text())
        before = {p.name: p.read_bytes() for p in tmp.iterdir() if p.is_file()}
        trim(tmp, record)
        (tmp / outdirs.STUDY_MARKER).write_text(json.dumps(record, indent=2) + "\n")
        after = {p.name: p.read_bytes() for p in tmp.iterdir() if p.is_file()}
    return before != after


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--results", default=str(RUNS), help="the study's results (<mesh>/<run>/)")
    p.add_argument("--only", help="comma-separated mesh/name of the runs to re-publish")
    p.add_argument("--check", action="store_true",
                   help="change nothing; fail if a run is not as the rules leave it or is "
                   "larger than the budget")
    a = p.parse_args(argv)
    runs = published(Path(a.results))
    if a.only:
        names = set(a.only.split(","))
        unknown = names - {f"{d.parent.name}/{d.name}" for d in runs}
        if unknown:
            print(f"error: --only: no published run {', '.join(sorted(unknown))}",
                  file=sys.stderr)
            return 2
        runs = [d for d in runs if f"{d.parent.name}/{d.name}" in names]
    bad = 0
    for d in runs:
        key = f"{d.parent.name}/{d.name}"
        before = size(d)
        if a.check:
            problems = (["not as study/publish.py leaves it"] if needs_trim(d) else []) + \
                ([f"{before} bytes, over {BUDGET} by more than a quarter"]
                 if before > 1.25 * BUDGET else [])
            if problems:
                bad += 1
                print(f"{key}: {'; '.join(problems)}", file=sys.stderr)
            continue
        try:
            changed = republish(d)
        except outdirs.OutDirError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        if changed:
            print(f"{key}: {before / 1000:.0f} kB -> {size(d) / 1000:.0f} kB")
    if a.check:
        if bad:
            print(f"error: {bad} published run(s) break the rules: run `python -m "
                  "study.publish`", file=sys.stderr)
            return 1
        print(f"{len(runs)} published runs are as study/publish.py leaves them")
    return 0


if __name__ == "__main__":
    sys.exit(main())

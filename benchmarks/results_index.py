"""The index of benchmarks/results/: every committed file, the command that writes it and
what it holds, grouped into speed benchmarks and accuracy studies (probes that found a
negative result are in experiments/).

    python benchmarks/results_index.py           # writes benchmarks/results/README.md
    python benchmarks/results_index.py --check   # fails if the index is stale or a file
                                                 # has no entry (the test runs it)

Each entry is a set of glob patterns relative to benchmarks/results/; a file must match
exactly one entry, so a new result is indexed before it is committed.
"""

from __future__ import annotations

import argparse
import fnmatch
import sys
from dataclasses import dataclass
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
INDEX = RESULTS / "README.md"
LARGE = 200_000  # bytes: a raw series above this is listed as large


@dataclass(frozen=True)
class Entry:
    kind: str  # "speed" or "accuracy"
    patterns: tuple[str, ...]
    command: str
    what: str


ENTRIES = (
    Entry("speed", ("foamcases_cost.csv", "foamcases_cost.md", "foamcases_cost_run.log"),
          "python benchmarks/foamcases_cost.py",
          "pisoFoam cost per step and per cell-step of the mesh presets, serial and on 2 "
          "ranks, and the core hours of a run (the study reads the CSV to choose its mesh)"),
    Entry("speed", ("foamcases_cost_resolved.*", "foamcases_cost_resolved_run.log"),
          "python benchmarks/foamcases_cost.py --presets res1,res2,res3 "
          "--out foamcases_cost_resolved",
          "the same for the resolved-mesh family"),
    Entry("speed", ("analysis_report_speed.md",), "python benchmarks/analysis_report_speed.py",
          "time and peak memory of `python -m analysis report` on a coarse case"),
    Entry("speed", ("hrsph_throughput.*", "hrsph_memory.csv", "hrsph_memory.json",
                    "hrsph_interpolation.png", "hrsph_pysph.*"),
          "python benchmarks/hrsph_speed_error.py --sections throughput memory pysph",
          "hrSPH particle-steps per second, memory of 3-D runs, interpolation cost, and PySPH "
          "side by side"),
    Entry("speed", ("hrsph_memory.md",), "python benchmarks/hrsph_memory.py",
          "what keeping freed memory buys: wall time, page faults, peak memory"),
    Entry("speed", ("reference_scaling.*",), "python benchmarks/reference_scaling.py",
          "the spectral reference on 1 and 2 MPI ranks x 1 and 2 threads, transpose volumes, "
          "the scaling model (docs/scaling.md)"),
    Entry("accuracy", ("hrsph_convergence.*", "hrsph_reynolds.*", "hrsph_report.md"),
          "python benchmarks/hrsph_speed_error.py --sections convergence reynolds",
          "2-D Taylor-Green convergence 16^2-256^2 and the Reynolds sweep; hrsph_report.md "
          "is rebuilt from every stored section (--report-only)"),
    Entry("accuracy", ("hrsph_accuracy/*",),
          "python benchmarks/hrsph_accuracy.py SECTION ...; python benchmarks/hrsph_accuracy.py "
          "report",
          "mesh operators of order 2, 4, 6 and the filter's scaling against exact solutions "
          "and the spectral reference: rows, small histories, tables and figures"),
    Entry("accuracy", ("hrsph_hard_*",),
          "python benchmarks/hrsph_hardcases.py {dsl,tg3d,isotropic}",
          "the hard cases against the spectral reference: double shear layer, 3-D "
          "Taylor-Green Re 1600, isotropic turbulence (DNS and Smagorinsky)"),
    Entry("accuracy", ("hrsph_penal_*", "hrsph_penal_runs/*"),
          "python benchmarks/hrsph_penalisation.py [--sections ...]",
          "Brinkman penalisation: Poiseuille, cylinder, cavity, acoustic scattering; each "
          "run's summary and series under hrsph_penal_runs/NAME/"),
    Entry("accuracy", ("doem_coefficients.json",), "python benchmarks/doem_coefficients.py",
          "Ck and Ce of the DOEM variants on a graded box, logged and recomputed from the "
          "fields (docs/les-models.md)"),
    Entry("accuracy", ("doem_compare/*",),
          "python benchmarks/doem_compare.py run; python benchmarks/doem_compare.py analyse "
          "--commit",
          "the source's DOEM beside the volume-weighted variant on the coarse engine mesh: "
          "S(z), profiles, Ck and Ce histories (docs/les-models.md)"),
)
KINDS = {"speed": "Speed benchmarks", "accuracy": "Accuracy studies"}


def committed(results: Path = RESULTS) -> list[str]:
    """Every file under results/, relative to it (the index itself left out)."""
    return sorted(str(p.relative_to(results)) for p in results.rglob("*")
                  if p.is_file() and p != results / INDEX.name)


def matches(entry: Entry, name: str) -> bool:
    return any(fnmatch.fnmatchcase(name, pat) for pat in entry.patterns)


def assign(names: list[str]) -> tuple[dict[Entry, list[str]], list[str], list[str]]:
    """Files by entry, files that no entry covers, files that more than one does."""
    by: dict[Entry, list[str]] = {e: [] for e in ENTRIES}
    none, many = [], []
    for n in names:
        hit = [e for e in ENTRIES if matches(e, n)]
        if not hit:
            none.append(n)
        elif len(hit) > 1:
            many.append(n)
        else:
            by[hit[0]].append(n)
    return by, none, many


def render(results: Path = RESULTS) -> str:
    names = committed(results)
    by, none, many = assign(names)
    if none or many:
        raise SystemExit("error: " + "; ".join(
            [f"{n}: no entry in benchmarks/results_index.py" for n in none]
            + [f"{n}: more than one entry" for n in many]))
    out = ["# Results", "",
           "Generated by `python benchmarks/results_index.py` from the files in this folder; "
           "the test suite fails when a file has no entry here. Each row names the command "
           "that writes the files, from the checkout's top.", ""]
    for kind, title in KINDS.items():
        out += [f"## {title}", "", "| files | command | what |", "|---|---|---|"]
        for e in (e for e in ENTRIES if e.kind == kind):
            pats = ", ".join(f"`{p}`" for p in e.patterns)
            out.append(f"| {pats} | `{e.command}` | {e.what} |")
        out.append("")
    big = [n for n in names if (results / n).stat().st_size > LARGE]
    if big:
        out += [f"## Files over {LARGE // 1000} kB", "",
                "Raw series above the size that a committed series should keep to:", ""]
        out += [f"- `{n}`" for n in big] + [""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="fail if the index is stale")
    a = ap.parse_args(argv)
    text = render()
    if a.check:
        if not INDEX.exists() or INDEX.read_text() != text:
            print(f"error: {INDEX} is stale: run `python benchmarks/results_index.py`",
                  file=sys.stderr)
            return 1
        print(f"{INDEX} agrees with benchmarks/results/")
        return 0
    INDEX.write_text(text)
    print(f"wrote {INDEX}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

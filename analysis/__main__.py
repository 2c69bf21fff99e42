"""Command line: python -m analysis report CASE [CASE ...] --out DIR."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .readers import MissingData
from .report import ReportError, write_report


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m analysis", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("report", help="measure cases and write report.md, summary.json, CSV, PNG")
    r.add_argument("cases", nargs="+", help="case directories written by foamcases")
    r.add_argument("--out", required=True, help="report directory")
    r.add_argument("--force", action="store_true", help="replace an existing report directory")
    r.add_argument("--no-full-field", action="store_true",
                   help="skip the figures that read a full 3-D field (vorticity map)")
    a = p.parse_args(argv)
    t0 = time.perf_counter()
    try:
        for c in a.cases:
            if not (Path(c) / "case.json").exists():
                raise MissingData(f"{c} is not a foamcases case (no case.json)")
        summary = write_report([Path(c) for c in a.cases], Path(a.out), force=a.force,
                               full_field=not a.no_full_field)
    except (ReportError, MissingData) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    nulls = sum(len(s["notes"]) for s in summary.values())
    print(f"Report of {len(summary)} case(s) in {a.out}/report.md ({time.perf_counter() - t0:.1f} s"
          f"; {nulls} missing input(s) listed there)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

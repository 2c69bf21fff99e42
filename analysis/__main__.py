"""Command line.

    python -m analysis report CASE [CASE ...] --out DIR [--force] [--no-full-field]
    python -m analysis convergence DIR_1 DIR_2 DIR_3 [...] --out DIR [--force]
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

from outdirs import interrupts

from .convergence import ConvergenceError
from .readers import MissingData
from .report import ReportError, write_report

# Exit codes of an interrupted command, as a shell reports a process killed by the signal.
INTERRUPTED = {signal.SIGINT: 130, signal.SIGTERM: 143}


def _report(a: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    for c in a.cases:
        if not (Path(c) / "case.json").exists():
            raise MissingData(f"{c} is not a foamcases case (no case.json)")
    summary = write_report([Path(c) for c in a.cases], Path(a.out), force=a.force,
                           full_field=not a.no_full_field)
    nulls = sum(len(s["notes"]) for s in summary.values())
    print(f"Report of {len(summary)} case(s) in {a.out}/report.md ({time.perf_counter() - t0:.1f} s"
          f"; {nulls} missing input(s) listed there)")
    for name, s in summary.items():
        for key, note in s["notes"].items():
            if "unreadable" in note:  # a damaged file: said here too, not only in the report
                print(f"warning: {name}: {key}: {note}", file=sys.stderr)
    return 0


def _convergence(a: argparse.Namespace) -> int:
    from .convergence_report import write_convergence

    res = write_convergence([Path(d) for d in a.levels], Path(a.out), force=a.force)
    print(f"Convergence of {len(res['measures'])} measure(s) over {len(res['levels'])} levels "
          f"in {a.out}/convergence.md")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m analysis", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("report", help="measure cases and write report.md, summary.json, CSV, PNG")
    r.add_argument("cases", nargs="+", help="case directories written by foamcases")
    r.add_argument("--out", required=True, help="report directory")
    r.add_argument("--force", action="store_true",
                   help="replace an existing report directory (an analysis report only)")
    r.add_argument("--no-full-field", action="store_true",
                   help="skip the figures that read a full 3-D field (vorticity map)")
    c = sub.add_parser("convergence", help="grid convergence index (Celik et al. 2008) of every "
                       "measure over three or more mesh levels")
    c.add_argument("levels", nargs="+", help="report directories (with summary.json) or case "
                   "directories, one per mesh level, in any order")
    c.add_argument("--out", required=True, help="output directory")
    c.add_argument("--force", action="store_true",
                   help="replace an existing convergence directory (its own only)")
    a = p.parse_args(argv)
    # The readers defer a signal that lands inside VTK (outdirs.interrupts): it is raised
    # when VTK has returned, so the command exits 130/143, not with a crash.
    with interrupts.handling():
        try:
            return _report(a) if a.cmd == "report" else _convergence(a)
        except (ReportError, MissingData, ConvergenceError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        except (KeyboardInterrupt, Exception) as exc:
            # An interrupt raised inside a lazy import reaches here as that module's
            # ImportError: after a signal, any exception is the interrupt.
            if not isinstance(exc, KeyboardInterrupt) and interrupts.stop_signal() is None:
                raise
            print(f"interrupted: nothing written to {a.out}", file=sys.stderr)
            return INTERRUPTED[interrupts.signal_of(exc)]


if __name__ == "__main__":
    sys.exit(main())

"""Speed and peak memory of `python -m analysis report` on a coarse-preset case with all
planes, lines and one full-field time (goal: under 30 s on this machine).

    python benchmarks/analysis_report_speed.py [--mesh coarse] [--steps 30]

Runs the case for a few steps (averaging from the start, one write at the end), then times
the report in a child process and reads its peak resident memory. Writes
benchmarks/results/analysis_report_speed.md.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from foamcases.dictionaries import write_case
from foamcases.runner import run_case
from foamcases.spec import CaseSpec
from outdirs import interrupts

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default="coarse")
    ap.add_argument("--steps", type=int, default=30)
    a = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="repspeed"))
    base = CaseSpec(mesh=a.mesh, model="OEM")
    t2 = a.steps * base.dt_initial / base.t_scale
    spec = CaseSpec(mesh=a.mesh, model="OEM", T_1=0.0, T_2=t2, write_interval_T=t2, np=2)
    case = write_case(spec, work / f"{a.mesh}_case")
    run_case(case, progress=False, log_fn=lambda s: None)
    out = work / "report"
    # The report alone in a fresh interpreter, which prints its own peak RSS (kB).
    code = ("import resource, sys; from analysis.__main__ import main; "
            f"main(['report', {str(case)!r}, '--out', {str(out)!r}]); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)")
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True)
    wall = time.perf_counter() - t0
    peak_mb = int(res.stdout.strip().splitlines()[-1]) / 1024
    figs = len(list(out.glob("*.png")))
    load = os.getloadavg()[0]
    RESULTS.mkdir(exist_ok=True)
    text = (
        "# analysis report: speed and memory\n\n"
        "Command: `python benchmarks/analysis_report_speed.py` (one case, 7 planes, 4 lines, "
        "the monitor series, meridional maps, streamlines and the full-field vorticity map).\n\n"
        "| mesh | cells | report wall s | peak RSS MB | figures | load average |\n"
        "|---|---:|---:|---:|---:|---:|\n"
        f"| {a.mesh} | {spec.cells} | {wall:.1f} | {peak_mb:.0f} | {figs} | {load:.1f} |\n\n"
        "Goal: under 30 s. Wall time includes the interpreter start and imports; peak RSS is "
        "the report process's own.\n"
    )
    (RESULTS / "analysis_report_speed.md").write_text(text)
    print(text)
    shutil.rmtree(work, ignore_errors=True)


def run() -> int:
    """main, with SIGINT and SIGTERM (outdirs.interrupts) stopping the case's solver
    (foamcases' runner does on KeyboardInterrupt) and giving the exit codes 130 and 143; a
    second signal cannot cut the solver's stopping short."""
    interrupts.install()
    try:
        main()
    except KeyboardInterrupt as exc:
        signum = interrupts.signal_of(exc)
        print(f"interrupted by {signal.Signals(signum).name}: no result written",
              file=sys.stderr)
        return 128 + signum
    return 0


if __name__ == "__main__":
    sys.exit(run())

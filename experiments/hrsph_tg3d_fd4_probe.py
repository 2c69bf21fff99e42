"""Probe: is hrSPH's excess laminar dissipation in 3-D Taylor-Green the mesh
derivatives'? The same 32^3 runs to t = 2.5 with the pressure gradient and the viscous term in
fourth-order central differences instead of the method's second-order ones.

    python experiments/hrsph_tg3d_fd4_probe.py    # about 2 min; needs the 128^3 reference
                                                  # (benchmarks/hrsph_hardcases.py tg3d)

The fourth-order operators are defined here (NumPy); the package's own operators of order 4
and 6 (`--fd-order`) came later and are studied by benchmarks/hrsph_accuracy.py. Writes
experiments/results/hrsph_tg3d_fd4_probe.md.
"""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path

import numpy as np

from hrsph_ref import equations, process, solver
from hrsph_ref import operators as op
from hrsph_ref.cases import get_case
from hrsph_ref.params import SolverParams

ROOT = Path(__file__).resolve().parent
RUNS = ROOT.parent / "runs" / "hardcases"
REF = RUNS / "tg3d_ref_128" / "energy.csv"
# (label, filter, acoustic number): 4th-order stencils reach 1.37 times further on the
# imaginary axis, so c dt / h 0.58 is the default 0.8's margin
PROBES = [("fd4_f0_a04", 0.0, 0.4), ("fd4_f1_a058", 1.0, 0.58)]
SECOND_ORDER = {"fd4_f0_a04": "tg3d_sph_32_f0_a04", "fd4_f1_a058": "tg3d_sph_32"}


def _ddx(f, a, h):
    return (-np.roll(f, -2, a) + 8 * np.roll(f, -1, a) - 8 * np.roll(f, 1, a)
            + np.roll(f, 2, a)) / (12 * h)


def _d2dx2(f, a, h):
    return (-np.roll(f, -2, a) + 16 * np.roll(f, -1, a) - 30 * f + 16 * np.roll(f, 1, a)
            - np.roll(f, 2, a)) / (12 * h * h)


@contextlib.contextmanager
def _fourth_order():
    """operators.ddx and d2dx2 (which gradient and equations.viscous_force call) as the
    fourth-order stencils, for the duration of the block only."""
    saved = op.ddx, op.d2dx2
    op.ddx, op.d2dx2 = _ddx, _d2dx2
    try:
        yield
    finally:
        op.ddx, op.d2dx2 = saved


def acceleration_fd4(rho, u, p, h, mu, model="dns", cs=0.17, backend="numpy"):
    """equations.acceleration with fourth-order stencils (its NumPy path, the one that goes
    through operators; the time-step norms and diagnostics keep the second-order ones)."""
    with _fourth_order():
        return equations.acceleration(rho, u, p, h, mu, model, cs, "numpy")


def _ratios(path: Path, ref) -> list[float]:
    e = np.genfromtxt(path, delimiter=",", names=True)
    return [float(np.interp(t, e["t"], e["dissipation"])
                  / np.interp(t, ref["t"], ref["dissipation"])) for t in (1.0, 2.0)]


def main() -> None:
    if not REF.exists():
        raise SystemExit(f"{REF} is missing: run benchmarks/hrsph_hardcases.py tg3d first")
    ref = np.genfromtxt(REF, delimiter=",", names=True)
    solver.acceleration = acceleration_fd4  # the probe's only change to the solver
    case = get_case("taylor-green-3d")
    lines = ["# hrSPH 3-D Taylor-Green 32^3 with fourth-order mesh derivatives "
             "(experiments/hrsph_tg3d_fd4_probe.py)\n",
             "-dE/dt over the 128^3 spectral reference's at t = 1 and 2; the second-order "
             "rows are benchmarks/hrsph_hardcases.py's runs of the same filter and time step.\n",
             "| run | filter | c dt / h | t = 1 | t = 2 | second order t = 1 | t = 2 | wall |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for label, filt, acfl in PROBES:
        out = RUNS / label
        t0 = time.perf_counter()
        # its own run of before is replaced (an hrsph_ref run only); a signal stops the probe
        s = process.stop_if_interrupted(solver.run(
            case, case.params(n=32, re=1600.0, t_end=2.5),
            SolverParams(filter=filt, acoustic_cfl=acfl), out, progress=False, force=True))
        wall = time.perf_counter() - t0
        r4 = _ratios(out / "energy.csv", ref)
        second = RUNS / SECOND_ORDER[label] / "energy.csv"
        r2 = _ratios(second, ref) if second.exists() else [float("nan")] * 2
        lines.append(f"| {label} ({s['status']}) | {filt:g} | {acfl:g} | {r4[0]:.3f} | "
                     f"{r4[1]:.3f} | {r2[0]:.3f} | {r2[1]:.3f} | {wall:.0f} s |")
        print(lines[-1], flush=True)
    (ROOT / "results" / "hrsph_tg3d_fd4_probe.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(process.main_exit(main))

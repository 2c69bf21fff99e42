"""Benchmarks of Brinkman penalisation in hrSPH (docs/hrsph.md): Poiseuille, cylinder, cavity,
acoustic scattering. Each run goes through the solver like the command line does, into
benchmarks/results/hrsph_penal_runs/NAME/; the tables go to
benchmarks/results/hrsph_penal_results.json (merged, one entry per run) and
benchmarks/results/hrsph_penal_report.md, with figures hrsph_penal_*.png.

    python benchmarks/hrsph_penalisation.py --sections poiseuille cavity   # chosen sections
    python benchmarks/hrsph_penalisation.py --quick                        # small, fast
    python benchmarks/hrsph_penalisation.py --report                       # tables only
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from hrsph_ref import output, process, threads
from hrsph_ref.cases import CASES
from hrsph_ref.params import SolverParams
from hrsph_ref.solver import run

RESULTS = Path(__file__).resolve().parent / "results"
SECTIONS = ("poiseuille", "cylinder", "cylinder50", "cylinder_alpha", "cavity", "cavity1000",
            "acoustic", "acoustic600", "cylinder200", "cavity200", "cavity1000_200",
            "poiseuille256", "poiseuille256h", "cavity10000", "pipe")


def _plan(quick: bool) -> dict[str, list[tuple[str, str, dict]]]:
    """(run name, case, case parameters) per section."""
    if quick:
        return {
            "poiseuille": [(f"pois_{m}_{n}", "poiseuille",
                            {"n": n, "mask": m, "start": "parabola", "t_end": 0.5})
                           for n in (32,) for m in ("heaviside", "smooth")],
            "cylinder": [("cyl_40", "cylinder", {"n": 40, "t_end": 0.05})],
            "cylinder50": [],
            "cylinder_alpha": [],
            "cavity": [("cav_re100_32", "cavity", {"n": 32, "re": 100.0, "t_end": 5.0})],
            "cavity1000": [],
            "acoustic": [("ac_100", "acoustic-scattering", {"n": 100, "t_end": 3.0})],
            "acoustic600": [], "cylinder200": [], "cavity200": [], "cavity1000_200": [],
            "poiseuille256": [], "poiseuille256h": [], "cavity10000": [],
            "pipe": [("pipe_heaviside_24", "pipe",
                      {"n": 24, "mask": "heaviside", "start": "parabola", "t_end": 0.3})],
        }
    return {
        # From the exact parabola (the fluid's steady state) so that t = 1 (1.5 of the
        # slowest relaxation times H^2 / (pi^2 nu)) is near steady at every n; 256^2 is its
        # own section below (viscous limit: 43 700 steps).
        "poiseuille": [(f"pois_{m}_{n}", "poiseuille",
                        {"n": n, "mask": m, "start": "parabola", "t_end": 1.0})
                       for n in (32, 64, 128) for m in ("heaviside", "smooth")],
        "cylinder": [("cyl_re1_100", "cylinder", {"n": 100})],
        # 200^2 needs 81 000 steps at the viscous limit (about 35 min here): 50^2 instead
        "cylinder50": [("cyl_re1_50", "cylinder", {"n": 50})],
        # a 100 times stiffer penalty: the Brinkman layer sqrt(nu eta) from 0.014 to 0.0014 L,
        # so what remains of the drag's difference is the mask's rounding of the surface
        "cylinder_alpha": [(f"cyl_re1_{n}_a2e-4", "cylinder", {"n": n, "alpha": 2e-4})
                           for n in (32, 50, 100)],
        "cavity": [("cav_re100_64", "cavity", {"n": 64, "re": 100.0, "t_end": 20.0}),
                   ("cav_re100_100", "cavity", {"n": 100, "re": 100.0, "t_end": 20.0})],
        "cavity1000": [("cav_re1000_100", "cavity", {"n": 100, "re": 1000.0, "t_end": 50.0})],
        "acoustic": [("ac_300", "acoustic-scattering", {"n": 300, "t_end": 10.0})],
        # The finer grids, each its own section so that a run of them leaves the rest alone:
        # acoustic 600^2 (8 x 300^2's cost, about 11 min), cylinder 200^2 (81 000 steps,
        # about 35 min), cavity 200^2 (8 x 100^2's cost: about 45 min at Re 100, 1 h at 1000).
        "acoustic600": [("ac_600", "acoustic-scattering", {"n": 600, "t_end": 10.0})],
        "cylinder200": [("cyl_re1_200", "cylinder", {"n": 200})],
        # t = 12 (not 20 as on the coarser grids: 100^2 had settled to 1e-5 by then; 30 min)
        "cavity200": [("cav_re100_200", "cavity", {"n": 200, "re": 100.0, "t_end": 12.0})],
        "cavity1000_200": [("cav_re1000_200", "cavity",
                            {"n": 200, "re": 1000.0, "t_end": 50.0})],
        # Re = 1e4 on 100^2 only: the acoustic step is Re's alone (8e-4), 190 000 steps to
        # t = 150, about 25 min; whether it settles is what the run is for
        "cavity10000": [("cav_re10000_100", "cavity",
                         {"n": 100, "re": 10000.0, "t_end": 150.0})],
        # the 3-D case: from the parabola to t = 1 (4.7 relaxation times), viscous step; 48^3
        # is 1540 steps of 110 592 particles, about 7 min (Heaviside only, for time)
        "pipe": [(f"pipe_{m}_{n}", "pipe", {"n": n, "mask": m, "start": "parabola", "t_end": 1.0})
                 for n in (24, 32) for m in ("heaviside", "smooth")]
        + [("pipe_heaviside_48", "pipe",
            {"n": 48, "mask": "heaviside", "start": "parabola", "t_end": 1.0})],
        # 256^2: 43 700 steps at the viscous limit, about 35 min each here
        "poiseuille256": [("pois_smooth_256", "poiseuille",
                           {"n": 256, "mask": "smooth", "start": "parabola", "t_end": 1.0})],
        "poiseuille256h": [("pois_heaviside_256", "poiseuille",
                            {"n": 256, "mask": "heaviside", "start": "parabola", "t_end": 1.0})],
    }


def _load(path: Path) -> dict:
    return json.loads(path.read_text()) if path.exists() else {}


def run_sections(sections: list[str], quick: bool) -> Path:
    out_dir = RESULTS / ("hrsph_penal_quick" if quick else "")
    out_dir.mkdir(parents=True, exist_ok=True)
    res_path = out_dir / "hrsph_penal_results.json"
    plan = _plan(quick)
    for sec in sections:
        for name, case_name, kw in plan[sec]:
            case = CASES[case_name]
            rd = out_dir / "hrsph_penal_runs" / name
            cp, sp = case.params(**kw), SolverParams()
            # a run killed part-way (the end of a session) continues from its checkpoint; an
            # earlier run of other parameters is replaced (an hrsph_ref run only: --force)
            resume = output.can_resume(rd, {"case": dataclasses.asdict(cp),
                                            "solver": dataclasses.asdict(sp)})
            print(f"{name}: {'resumed' if resume else 'started'}", flush=True)
            t0 = time.perf_counter()
            s = run(case, cp, sp, rd, progress=True, resume=resume, force=not resume)
            # interrupted: not a result; its checkpoint stays for the same command to resume
            process.stop_if_interrupted(s)
            s["wall_seconds_total"] = time.perf_counter() - t0
            (rd / "checkpoint.npz").unlink(missing_ok=True)  # keep results, not the state
            _thin(rd / "timeseries.csv")
            s["section"] = sec
            # re-read before writing: another section may be running in a second process
            results = _load(res_path)
            results[name] = {k: v for k, v in s.items() if k not in ("files",)}
            res_path.write_text(json.dumps(results, indent=1) + "\n")
            print(f"{name}: {s['status']}, {s['steps']} steps, {s['wall_seconds']:.1f} s",
                  flush=True)
    return out_dir


def _thin(path: Path, rows: int = 800) -> None:
    """Keep every k-th row of a per-step series (the summary was computed from all of them;
    no table reads the series), so that a committed one stays under about 200 kB."""
    if not path.exists():
        return
    lines = path.read_text().splitlines()
    every = max(1, -(-(len(lines) - 1) // rows))  # at most `rows` rows are kept
    path.write_text("\n".join(lines[:1] + lines[1::every]) + "\n")


def _fmt(v, f="{:.4g}") -> str:
    return "" if v is None else (f.format(v) if isinstance(v, int | float) else str(v))


def _cylinder_profile_convergence(out_dir: Path, cyl: dict) -> list[str]:
    """Max difference of the u profiles along x = L/2 and x = L of each grid from the finest
    (same alpha), at the coarse grid's nodes (every node of a grid is one of a finer
    multiple's)."""
    out = []
    for alpha in sorted({v["parameters"]["case"]["alpha"] for v in cyl.values()}, reverse=True):
        runs = sorted(((v["parameters"]["case"]["n"], k) for k, v in cyl.items()
                       if v["parameters"]["case"]["alpha"] == alpha))
        nf, kf = runs[-1]
        fine = np.genfromtxt(out_dir / "hrsph_penal_runs" / kf / "profiles.csv", delimiter=",",
                             names=True)
        for n, k in runs[:-1]:
            if nf % n:
                continue
            a = np.genfromtxt(out_dir / "hrsph_penal_runs" / k / "profiles.csv", delimiter=",",
                              names=True)
            diffs = [float(np.abs(fine[c][:: nf // n] - a[c]).max() / np.abs(fine[c]).max())
                     for c in ("u_x_half", "u_x_L")]
            out.append(f"alpha {alpha:g}: the u profiles at {n}^2 differ from {nf}^2 by at most "
                       f"{100 * diffs[0]:.2f} % (x = L/2) and {100 * diffs[1]:.2f} % (x = L) "
                       "of their maxima.")
    return out + [""] if out else []


def report(out_dir: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = _load(out_dir / "hrsph_penal_results.json")
    lines = ["# hrSPH Brinkman penalisation benchmarks", "",
             "Generated by `benchmarks/hrsph_penalisation.py`; wall times on a shared 2-core "
             "machine (one process, `nice -n 10`).", ""]
    pois = {k: v for k, v in res.items()
            if v.get("section") in ("poiseuille", "poiseuille256", "poiseuille256h")}
    if pois:
        lines += ["## Poiseuille (Re = 10, from the parabola, t = 1)", "",
                  "| n | mask | L_inf err / U | L2 err / U | effective wall shift (cells, + = "
                  "wider) | drag / (G fluid mass) | steps | wall s |",
                  "|---|---|---|---|---|---|---|---|"]
        for v in sorted(pois.values(), key=lambda v: (v["parameters"]["case"]["mask"],
                                                      v["parameters"]["case"]["n"])):
            c = v["parameters"]["case"]
            fm = v["body_force"] * 0.8  # fluid area 0.8 of the unit square, rho0 = 1
            lines.append(f"| {c['n']} | {c['mask']} | {_fmt(v['linf_end'])} | "
                         f"{_fmt(v['l2_end'])} | {_fmt(v['wall_shift_cells_end'], '{:.3f}')} | "
                         f"{_fmt(v['drag_x_end'] / fm, '{:.4f}')} | {v['steps']} | "
                         f"{v['wall_seconds']:.1f} |")
        fig, ax = plt.subplots(figsize=(5, 4))
        for m, sty in (("heaviside", "o-"), ("smooth", "s--")):
            vs = sorted((v for v in pois.values() if v["parameters"]["case"]["mask"] == m),
                        key=lambda v: v["parameters"]["case"]["n"])
            if vs:
                ns = np.array([v["parameters"]["case"]["n"] for v in vs])
                ax.loglog(ns, [v["linf_end"] for v in vs], sty, label=m)
                if len(vs) > 1:
                    order = np.polyfit(np.log(ns), np.log([v["linf_end"] for v in vs]), 1)[0]
                    lines.append(f"\n{m}: fitted order of L_inf in n: {-order:.2f}")
        ax.set_xlabel("n")
        ax.set_ylabel("L_inf error / U")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out_dir / "hrsph_penal_poiseuille.png", dpi=100)
        plt.close(fig)
        lines.append("")
    pipe = {k: v for k, v in res.items() if v.get("section") == "pipe"}
    if pipe:
        lines += ["## Pipe, 3-D (Hagen-Poiseuille, Re = 10, R = 0.35, from the parabola, t = 1)",
                  "", "curvature: the fitted c2 of u = c0 + c2 r^2 (r < 0.8 R) over the exact "
                  "-G / (4 nu).", "",
                  "| n | mask | L_inf err / U | L2 err / U | u centre | effective wall shift "
                  "(cells) | curvature | drag / (G fluid mass) | steps | wall s |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for v in sorted(pipe.values(), key=lambda v: (v["parameters"]["case"]["mask"],
                                                      v["parameters"]["case"]["n"])):
            c = v["parameters"]["case"]
            lines.append(f"| {c['n']} | {c['mask']} | {_fmt(v['linf_end'])} | "
                         f"{_fmt(v['l2_end'])} | {_fmt(v['u_centre_end'])} | "
                         f"{_fmt(v['wall_shift_cells_end'], '{:.3f}')} | "
                         f"{_fmt(v['curvature_ratio_end'], '{:.4f}')} | "
                         f"{_fmt(v['drag_over_body_force'], '{:.4f}')} | {v['steps']} | "
                         f"{v['wall_seconds']:.1f} |")
        lines.append("")
    cyl = {k: v for k, v in res.items()
           if v.get("section") in ("cylinder", "cylinder50", "cylinder_alpha", "cylinder200")}
    if cyl:
        lines += ["## Cylinder, Re = 1 (periodic square, radius L/5)", "",
                  "K = drag / (1 - c) / (mu U_mean), the array's drag as Sangani & Acrivos "
                  "define it (see `cases/cylinder.py`); effective radius: the radius whose "
                  "Sangani-Acrivos K is the measured one.", "",
                  "| n | alpha | t | u_mean | drag | drag / (G fluid mass) | K | Sangani-Acrivos"
                  " | effective radius / L | shift (cells) | steps | wall s |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for v in sorted(cyl.values(), key=lambda v: (-v["parameters"]["case"]["alpha"],
                                                     v["parameters"]["case"]["n"])):
            c = v["parameters"]["case"]
            lines.append(f"| {c['n']} | {c['alpha']:g} | {_fmt(v['t'])} | "
                         f"{_fmt(v['u_mean_end'])} | {_fmt(v['drag_x'])} | "
                         f"{_fmt(v['drag_over_body_force'])} | {_fmt(v['drag_coefficient'])} | "
                         f"{_fmt(v['drag_coefficient_sangani_acrivos'])} | "
                         f"{_fmt(v.get('effective_radius'))} | "
                         f"{_fmt(v.get('effective_radius_shift_cells'), '{:.2f}')} | "
                         f"{v['steps']} | {v['wall_seconds']:.1f} |")
        lines.append("")
    lines += _cylinder_profile_convergence(out_dir, cyl)
    cav = {k: v for k, v in res.items() if str(v.get("section")).startswith("cavity")}
    if cav:
        lines += ["## Lid-driven cavity against Ghia, Ghia & Shin (1982)", "",
                  "| Re | n | t | u RMS | u max | v RMS | v max | KE change over last unit "
                  "| KE (max - min) / mean over last 10 | steady (tol 1e-3) | steps | wall s |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for v in sorted(cav.values(), key=lambda v: (v["parameters"]["case"]["re"],
                                                     v["parameters"]["case"]["n"])):
            c = v["parameters"]["case"]
            lines.append(f"| {c['re']:g} | {c['n']} | {_fmt(v['t'])} | {_fmt(v['u_rms_diff'])} "
                         f"| {_fmt(v['u_max_diff'])} | {_fmt(v['v_rms_diff'])} | "
                         f"{_fmt(v['v_max_diff'])} | {_fmt(v['ke_change_last_unit'])} | "
                         f"{_fmt(v.get('ke_range_last_span'))} | {v['steady']} | "
                         f"{v['steps']} | {v['wall_seconds']:.1f} |")
        lines.append("")
    ac = {k: v for k, v in res.items() if v.get("section") in ("acoustic", "acoustic600")}
    if ac:
        lines += ["## Acoustic scattering (errors: max |p' - exact| / exact peak)", "",
                  "| n | h | 90 direct | 90 reflected | 135 direct | 135 reflected | 180 (all) |"
                  " steps | wall s |", "|---|---|---|---|---|---|---|---|---|"]
        for v in sorted(ac.values(), key=lambda v: v["parameters"]["case"]["n"]):
            lines.append(f"| {v['parameters']['case']['n']} | {_fmt(v['h'])} | "
                         + " | ".join(_fmt(v.get(k)) for k in (
                             "err_90_direct", "err_90_reflected", "err_135_direct",
                             "err_135_reflected", "err_180_all"))
                         + f" | {v['steps']} | {v['wall_seconds']:.1f} |")
        lines.append("")
    (out_dir / "hrsph_penal_report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--sections", nargs="*", default=list(SECTIONS), choices=SECTIONS)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--report", action="store_true", help="only rebuild the report")
    ap.add_argument("--threads", type=int, default=None,
                    help="threads per run (default: all cores; results agree to round-off)")
    a = ap.parse_args()
    out_dir = RESULTS / ("hrsph_penal_quick" if a.quick else "")
    if not a.report:
        with threads.use_threads(a.threads):
            out_dir = run_sections(a.sections, a.quick)
    report(out_dir)


if __name__ == "__main__":
    # SIGINT, SIGTERM: the run's checkpoint and summary, then exit 130 or 143
    sys.exit(process.main_exit(main))

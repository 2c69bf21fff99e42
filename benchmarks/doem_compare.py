"""DOEM as OpenFOAM 1.6 ran it (dynOneEqEddy) beside the volume-weighted variant (DOEMvw), and
the source's model with one departure switched at a time, on the coarse mesh at 100 % open.

Every run maps the same developed field (default: runs/dev/coarse100, LDOEM) onto its model,
adapts for 1 T and averages for 3 T on 2 ranks, as the study's coarse runs do.

    python benchmarks/doem_compare.py plan                # the runs and their estimated cost
    python benchmarks/doem_compare.py run [NAME ...]      # create if needed, run or resume
    python benchmarks/doem_compare.py analyse [--commit]  # reports and the small results

`run` works through the names one after another (default: DOEM, DOEMvw) and resumes an
interrupted run (`foamcases run --resume`); with --wait it first waits until the source case
has finished. Start it in the background with
`nohup nice .venv/bin/python benchmarks/doem_compare.py run --wait > runs/doem/run.log 2>&1 &`.
Cases live in runs/doem/<name> (outside git). `analyse` writes `python -m analysis report`
into runs/doem/<name>/report and the small results into benchmarks/results/doem_compare/:
summary.json (S(z), mean sub-grid k, the Ck and Ce statistics, each departure's effect),
coefficients_<name>.csv (Ck and Ce every 25th step), swirl and profile CSVs, a figure and
README.md (the tables, generated); with --commit it commits that folder alone.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable
CASES = ROOT / "runs" / "doem"
RESULTS = ROOT / "benchmarks" / "results" / "doem_compare"
SOURCE = ROOT / "runs" / "dev" / "coarse100"
ADAPT_T, AVERAGE_T = 1.0, 3.0
# MPI ranks of a run: 1 runs at full speed on a shared machine, where 2 ranks wait on each other.
NP = 2
WRITE_T = 0.25  # plane samples every 0.25 T, as the study's coarse runs
# Cost of one run, measured: the study's coarse open100 DOEMvw run from T = 21 to 25 on 2 ranks
# (study/runs/coarse/open100_DOEM/run.json: 10016 steps, 1385 s wall on an otherwise idle
# machine).
COST_STEPS, COST_WALL_S, COST_T = 10016, 1385.0, 4.0
COEFF_EVERY = 25  # steps between the rows of coefficients_<name>.csv


@dataclass(frozen=True)
class Variant:
    name: str
    model: str  # --model
    option: tuple[str, str] | None  # one dynOneEqEddyCoeffs entry changed from the source's
    what: str


VARIANTS = {v.name: v for v in (
    Variant("DOEM", "DOEM", None, "OpenFOAM 1.6 dynOneEqEddy"),
    Variant("DOEMvw", "DOEMvw", None, "dynamicGlobalKEqn (all departures and the minor ones)"),
    Variant("DOEM_volume", "DOEM", ("average", "volume"), "source, volume-weighted mean"),
    Variant("DOEM_M2", "DOEM", ("MFactor", "2"), "source, M = 2 Delta (...)"),
    Variant("DOEM_CeDissipation", "DOEM", ("CeFormula", "dissipation"),
            "source, Ce from the test-scale dissipation"),
    Variant("DOEM_clip", "DOEM", ("clipCk", "on"), "source, Ck clipped at 0"),
    # not a departure: the guard the source lacked, for the case that DOEM itself diverges
    Variant("DOEM_limitNuEff", "DOEM", ("limitNuEff", "on"), "source with nu + nut >= 0"),
)}
MAIN = ("DOEM", "DOEMvw")


def source_T(source: Path) -> float:
    sys.path.insert(0, str(ROOT))
    from foamcases.caserecord import CaseRecord
    from foamcases.runner import latest_time

    return latest_time(source) / CaseRecord.read(source).spec.t_scale


def set_option(case: Path, key: str, value: str) -> None:
    """Change one entry of dynOneEqEddyCoeffs in constant/turbulenceProperties."""
    path = case / "constant" / "turbulenceProperties"
    text = path.read_text()
    block = re.search(r"dynOneEqEddyCoeffs\s*\{[^}]*\}", text)
    if block is None:
        raise SystemExit(f"{path}: no dynOneEqEddyCoeffs")
    mark = "// set by benchmarks/doem_compare.py"
    new, n = re.subn(rf"(\n\s*{key}\s+)[^;]+;[^\n]*", rf"\g<1>{value};  {mark}",
                     block.group(0))
    if n == 0:
        new = block.group(0)[:-1].rstrip(" ") + f"        {key} {value};  {mark}\n    }}"
    elif n > 1:
        raise SystemExit(f"{path}: more than one {key} entry in dynOneEqEddyCoeffs")
    path.write_text(text[: block.start()] + new + text[block.end():])


def create(v: Variant, source: Path, mesh: str) -> Path:
    case = CASES / v.name
    if (case / "case.json").exists():
        return case
    T0 = source_T(source)
    cmd = [PY, "-m", "foamcases", "new", str(case), "--opening", "1", "--model", v.model,
           "--mesh", mesh, "--np", str(NP), "--t1", f"{T0 + ADAPT_T:.10g}",
           "--t2", f"{T0 + ADAPT_T + AVERAGE_T:.10g}", "--write-interval", f"{WRITE_T:g}",
           "--map-from", str(source)]
    subprocess.run(cmd, cwd=ROOT, check=True)
    if v.option is not None:
        set_option(case, *v.option)  # an entry the table writes, or appended when absent
    (case / "doem_variant.json").write_text(json.dumps(
        {"name": v.name, "model": v.model, "option": v.option, "what": v.what,
         "source": str(source), "source_T": T0}, indent=1) + "\n")
    return case


def cmd_plan(a: argparse.Namespace) -> int:
    per_run_h = COST_WALL_S * (ADAPT_T + AVERAGE_T) / COST_T / 3600
    print(f"source field: {a.source}; each run {ADAPT_T:g} T to adapt + {AVERAGE_T:g} T "
          f"averaged, about {COST_STEPS * (ADAPT_T + AVERAGE_T) / COST_T:.0f} steps, "
          f"{per_run_h:.2f} h on 2 idle cores")
    for v in VARIANTS.values():
        opt = f" ({v.option[0]} {v.option[1]})" if v.option else ""
        main = "main" if v.name in MAIN else "one departure"
        state = "not created"
        case = CASES / v.name
        if (case / "run.json").exists():
            state = json.loads((case / "run.json").read_text()).get("status", "?")
        elif (case / "case.json").exists():
            state = "created"
        print(f"  {v.name:20s} {main:14s} {v.what}{opt}: {state}")
    print(f"all {len(VARIANTS)}: about {len(VARIANTS) * per_run_h:.1f} h")
    return 0


def source_finished(source: Path) -> bool:
    rec = source / "run.json"
    return rec.exists() and json.loads(rec.read_text()).get("status") == "finished"


def cmd_run(a: argparse.Namespace) -> int:
    CASES.mkdir(parents=True, exist_ok=True)
    while a.wait and not source_finished(a.source):
        time.sleep(300)  # the developed field is still being produced
    if not source_finished(a.source):
        print(f"{a.source} has not finished its run (see its run.json); --wait waits for it")
        return 1
    status = 0
    for name in a.names or MAIN:
        case = create(VARIANTS[name], a.source, a.mesh)
        rec = case / "run.json"
        if rec.exists() and json.loads(rec.read_text()).get("status") == "finished":
            print(f"{name}: finished")
            continue
        print(f"{name}: running {case}", flush=True)
        res = subprocess.run([PY, "-m", "foamcases", "run", str(case), "--resume", "--quiet"],
                             cwd=ROOT, check=False)
        print(f"{name}: exit {res.returncode}", flush=True)
        status = status or res.returncode
    return status


# ---------------------------------------------------------------------------------------------
# Analysis


def coefficient_history(case: Path) -> np.ndarray:
    """(t, Ck, Ce) of every step, from the solver logs in the order they were written."""
    rows: list[tuple[float, float, float]] = []
    logs = sorted(case.glob("log.pisoFoam*"), key=lambda p: p.stat().st_mtime)
    pat = re.compile(r"^Time = (\S+)|^\w+: Ck = (\S+), Ce = ([^\s,]+)", re.M)
    for log in logs:
        t = math.nan
        for m in pat.finditer(log.read_text(errors="replace")):
            if m.group(1) is not None:
                t = float(m.group(1))
            else:
                rows.append((t, float(m.group(2)), float(m.group(3))))
    arr = np.array(rows) if rows else np.zeros((0, 3))
    if len(arr):  # a resumed run repeats no step: keep the last value of each time
        _, last = np.unique(arr[::-1, 0], return_index=True)
        arr = arr[::-1][last]
    return arr


def mean_k(case: Path) -> dict[str, float]:
    """Volume-weighted means of the time-averaged sub-grid k and nut at the last time."""
    sys.path.insert(0, str(ROOT))
    from analysis.readers import read_full_field

    mesh, _ = read_full_field(case, fields=("kMean", "nutMean"))
    vol = np.abs(mesh.compute_cell_sizes(length=False, area=False)["Volume"])
    out = {}
    for f in ("kMean", "nutMean"):
        if f in mesh.cell_data:
            out[f] = float(np.sum(vol * mesh.cell_data[f]) / np.sum(vol))
    return out


def analyse_one(name: str) -> dict | None:
    case = CASES / name
    rec = case / "run.json"
    if not rec.exists() or json.loads(rec.read_text()).get("status") != "finished":
        return None
    report = case / "report"
    if not (report / "summary.json").exists():
        subprocess.run([PY, "-m", "analysis", "report", str(case), "--out", str(report),
                        "--force"], cwd=ROOT, check=True)
    summary = json.loads((report / "summary.json").read_text())
    s = next(iter(summary.values()))
    hist = coefficient_history(case)
    spec = json.loads((case / "case.json").read_text())
    t_scale = spec["derived"]["start_average"] / spec["spec"]["T_1"]
    T = hist[:, 0] / t_scale
    avg = T >= spec["spec"]["T_1"]
    np.savetxt(RESULTS / f"coefficients_{name}.csv",
               np.column_stack([T, hist[:, 1], hist[:, 2]])[::COEFF_EVERY],
               delimiter=",", header="T,Ck,Ce", comments="", fmt="%.8g")
    for f in report.glob("*_swirl.csv"):
        shutil.copy2(f, RESULTS / f"swirl_{name}.csv")
    for f in report.glob("*_profile_z*.csv"):
        shutil.copy2(f, RESULTS / f"profile_{name}_{f.stem.rsplit('_', 1)[-1]}.csv")
    variant = json.loads((case / "doem_variant.json").read_text())
    return {
        "setup": {"mesh": spec["spec"]["mesh"], "np": spec["spec"]["np"],
                  "T_1": spec["spec"]["T_1"], "T_2": spec["spec"]["T_2"],
                  "source": Path(variant["source"]).name, "source_T": variant["source_T"]},
        "what": VARIANTS[name].what,
        "option": VARIANTS[name].option,
        "planes_z_over_R": s["planes_z_over_R"],
        "swirl_number": s["swirl_number"],
        # None when the averaging window holds too few plane samples for an error
        "swirl_number_sem": (s.get("swirl_number_sem") or {}).get("sem")
        or [math.nan] * len(s["swirl_number"]),
        "nut_over_nu": s.get("nut_over_nu"),
        "mean": mean_k(case),
        "Ck_mean": float(np.mean(hist[avg, 1])), "Ck_std": float(np.std(hist[avg, 1])),
        "Ce_mean": float(np.mean(hist[avg, 2])), "Ce_std": float(np.std(hist[avg, 2])),
        "Ck_negative_fraction": float(np.mean(hist[avg, 1] < 0)),
        "Ce_negative_fraction": float(np.mean(hist[avg, 2] < 0)),
        "steps": int(len(hist)),
        "cost": s.get("cost"),
    }


def effects(out: dict[str, dict]) -> dict[str, dict]:
    """Each variant against the source's model: S(z) differences in units of the combined
    standard error, and the ratio of the mean sub-grid k."""
    if "DOEM" not in out:
        return {}
    ref = out["DOEM"]
    eff = {}
    for name, r in out.items():
        if name == "DOEM":
            continue
        dS = np.array(r["swirl_number"]) - np.array(ref["swirl_number"])
        sem = np.hypot(np.array(r["swirl_number_sem"]), np.array(ref["swirl_number_sem"]))
        k0, k1 = ref["mean"].get("kMean"), r["mean"].get("kMean")
        eff[name] = {
            "dS": dS.tolist(),
            "max_abs_dS": float(np.max(np.abs(dS[1:]))),  # z_1..z_6 (z_0 is the port plane)
            "max_abs_dS_over_sem": float(np.max(np.abs(dS[1:]) / sem[1:])),
            "kMean_ratio": k1 / k0 if k0 and k1 else None,
        }
    return eff


def write_readme(out: dict[str, dict], eff: dict[str, dict]) -> None:
    first = next(iter(out.values()))["setup"]
    lines = [f"# DOEM variants on the {first['mesh']} mesh, 100 % open",
             "",
             "Generated by `python benchmarks/doem_compare.py analyse`; numbers in summary.json.",
             f"Every run: mapped from {first['source']} at T = {first['source_T']:.4g}, "
             f"averaged over T = {first['T_1']:.4g}..{first['T_2']:.4g}, "
             f"{first['np']} ranks.",
             "",
             "| run | what | S z1 | S z3 | S z6 | mean k | Ck (mean ± std) | Ce (mean ± std) |",
             "|---|---|---|---|---|---|---|---|"]
    for name, r in out.items():
        S = r["swirl_number"]
        k = r["mean"].get("kMean")
        lines.append(f"| {name} | {r['what']} | {S[1]:.3f} | {S[3]:.3f} | {S[6]:.3f} | "
                     f"{k:.3g} | {r['Ck_mean']:.3g} ± {r['Ck_std']:.2g} | "
                     f"{r['Ce_mean']:.3g} ± {r['Ce_std']:.2g} |")
    if eff:
        lines += ["", "Against DOEM (the source's model):", "",
                  "| run | max abs dS (z1-z6) | in combined s.e. | mean k ratio |",
                  "|---|---|---|---|"]
        for name, e in sorted(eff.items(), key=lambda kv: -kv[1]["max_abs_dS_over_sem"]):
            kr = f"{e['kMean_ratio']:.3g}" if e["kMean_ratio"] else "-"
            lines.append(f"| {name} | {e['max_abs_dS']:.3f} | {e['max_abs_dS_over_sem']:.2g} "
                         f"| {kr} |")
    (RESULTS / "README.md").write_text("\n".join(lines) + "\n")


def figure(out: dict[str, dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    for name, r in out.items():
        ax[0].errorbar(r["planes_z_over_R"], r["swirl_number"], yerr=r["swirl_number_sem"],
                       marker="o", capsize=2, label=name)
        c = np.loadtxt(RESULTS / f"coefficients_{name}.csv", delimiter=",", skiprows=1)
        ax[1].plot(c[:, 0], c[:, 1], lw=0.8, label=name)
        ax[2].plot(c[:, 0], c[:, 2], lw=0.8, label=name)
    ax[0].set(xlabel="z / R", ylabel="S", title="swirl number")
    ax[1].set(xlabel="T", ylabel="Ck", title="Ck (one value per step)")
    ax[2].set(xlabel="T", ylabel="Ce", title="Ce (one value per step)")
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(RESULTS / "doem_compare.png", dpi=110)


def cmd_analyse(a: argparse.Namespace) -> int:
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = {}
    for name in VARIANTS:
        r = analyse_one(name)
        if r is None:
            print(f"{name}: not finished, skipped")
            continue
        out[name] = r
    if not out:
        print("no finished run")
        return 1
    eff = effects(out)
    (RESULTS / "summary.json").write_text(json.dumps({"runs": out, "against_DOEM": eff},
                                                     indent=1) + "\n")
    write_readme(out, eff)
    figure(out)
    print((RESULTS / "README.md").read_text())
    if RESULTS == ROOT / "benchmarks" / "results" / "doem_compare":  # the committed results
        import runpy

        runpy.run_path(str(ROOT / "docs" / "make_results.py"),
                       run_name="make_results")["main"]([])  # docs/les-models.md's tables
    if a.commit:
        rel = str(RESULTS.relative_to(ROOT))  # the results folder only, never a case
        subprocess.run(["git", "add", rel, "docs/les-models.md"], cwd=ROOT, check=True)
        subprocess.run(["git", "commit", "-m", f"DOEM comparison results: {', '.join(out)}",
                        "--", rel, "docs/les-models.md"], cwd=ROOT, check=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    global CASES, RESULTS, ADAPT_T, AVERAGE_T, WRITE_T, NP
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--source", type=Path, default=SOURCE, help="developed case to map from")
    p.add_argument("--mesh", default="coarse")
    p.add_argument("--adapt", type=float, default=ADAPT_T, help="T to adapt (default 1)")
    p.add_argument("--average", type=float, default=AVERAGE_T, help="T averaged (default 3)")
    p.add_argument("--write", type=float, default=WRITE_T, help="write interval in T")
    p.add_argument("--np", type=int, default=NP, help="MPI ranks of each run (default 2)")
    p.add_argument("--cases", type=Path, default=CASES, help="where the cases are")
    p.add_argument("--results", type=Path, default=RESULTS, help="where the results go")
    sub = p.add_subparsers(dest="cmd", required=True)
    sub.add_parser("plan").set_defaults(func=cmd_plan)
    r = sub.add_parser("run")
    r.add_argument("names", nargs="*", help=f"of {', '.join(VARIANTS)} (default: "
                   f"{', '.join(MAIN)})")
    r.add_argument("--wait", action="store_true",
                   help="wait until the source case has finished its run, then start")
    r.set_defaults(func=cmd_run)
    an = sub.add_parser("analyse")
    an.add_argument("--commit", action="store_true")
    an.set_defaults(func=cmd_analyse)
    a = p.parse_args(argv)
    CASES, RESULTS = a.cases.resolve(), a.results.resolve()
    ADAPT_T, AVERAGE_T, WRITE_T = a.adapt, a.average, a.write
    if a.np < 1:
        p.error(f"--np {a.np}: must be at least 1")
    NP = a.np
    unknown = [n for n in getattr(a, "names", []) if n not in VARIANTS]
    if unknown:
        p.error(f"unknown run {', '.join(unknown)}; known: {', '.join(VARIANTS)}")
    return a.func(a)


if __name__ == "__main__":
    sys.exit(main())

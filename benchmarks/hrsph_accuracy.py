"""hrSPH accuracy per unit of cost: mesh operators of order 2, 4, 6 and the filter's scaling,
against exact solutions and the spectral reference.

    python benchmarks/hrsph_accuracy.py SECTION [SECTION ...] [--threads 1]
    python benchmarks/hrsph_accuracy.py report     # tables and figures from the stored rows

Sections: ops (cost per node of the mesh right-hand side), tg2d (2-D Taylor-Green, Re 100,
16^2-64^2), tg2d_dt (16^2 at dt = 1e-4), tg2d_ma (the compressibility floor at two Ma),
acoustic (scattering at 300^2, each order, and the free pulse without the cylinder),
acoustic600 (600^2), tg3d (32^3 to t = 2.5 against a 64^3 spectral reference in one octant).

Every run's summary and small histories (downsampled to at most 2000 rows) go to
benchmarks/results/hrsph_accuracy/ (rows.json, hist/LABEL_*.csv); tables (report.md) and
figures (fig_*.png) are generated from those files only. Run directories: runs/accuracy/
(not in git; a completed run with the same parameters is reused).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from hrsph_ref import output, solver, threads
from hrsph_ref.cases import get_case
from hrsph_ref.diagnostics import fitted_order, observed_order
from hrsph_ref.params import SolverParams
from hrsph_ref.reference.run import ReferenceParams, run_reference

ROOT = Path(__file__).resolve().parent
RES = ROOT / "results" / "hrsph_accuracy"
HIST = RES / "hist"
RUNS = ROOT.parent / "runs" / "accuracy"
MAX_ROWS = 2000
LOADED = ("timings on a loaded 2-core machine (other jobs and an OpenFOAM run alongside, "
          "1 numba thread): wall times are upper bounds, to be re-run idle")

# (label, case, case params, solver params); the filter settings compared:
#   f6t: filter 1, order 6, time scaling (the new default); f6s: the same per remesh (the old
#   default); f8t: order 8, time scaling; f0: no filter.
FILTERS = {"f6t": {}, "f6s": {"filter_scaling": "step"}, "f8t": {"filter_order": 8},
           "f0": {"filter": 0.0}}


def _tg2d_runs() -> list[tuple[str, str, dict, dict]]:
    runs = []
    for fname, fds in (("f6t", (2, 4, 6)), ("f8t", (6, 4)), ("f0", (2, 4, 6)), ("f8t", (2,))):
        for fd in fds:
            for n in (16, 32, 64):
                runs.append((f"tg2d_n{n}_fd{fd}_{fname}", "taylor-green-2d", {"n": n},
                             {"fd_order": fd, **FILTERS[fname]}))
    return runs


def _tg2d_ma_runs() -> list[tuple[str, str, dict, dict]]:
    runs = []
    for ma in (0.05, 0.025):
        for fd in (4, 6):
            for n in (16, 32, 64):
                runs.append((f"tg2d_n{n}_fd{fd}_f8t_ma{ma:g}", "taylor-green-2d",
                             {"n": n, "ma": ma}, {"fd_order": fd, "filter_order": 8}))
    return runs


TG2D_DT = [(f"tg2d_n16_dt1e-4_{f}", "taylor-green-2d", {"n": 16}, {"dt": 1e-4, **FILTERS[f]})
           for f in ("f6t", "f6s", "f0")]
ACOUSTIC = [(f"ac_300_fd{fd}_{cyl}", "acoustic-scattering", {"n": 300, "cylinder": cyl},
             {"fd_order": fd}) for fd, cyl in ((2, "off"), (6, "on"), (6, "off"), (4, "on"),
                                               (2, "on"), (4, "off"))]
ACOUSTIC600 = [(f"ac_600_fd{fd}_{cyl}", "acoustic-scattering", {"n": 600, "cylinder": cyl},
                {"fd_order": fd}) for fd in (6,) for cyl in ("on", "off")]
TG3D = [(f"tg3d_n32_fd{fd}_{f}", "taylor-green-3d", {"n": 32, "t_end": 2.5},
         {"fd_order": fd, **FILTERS[f]}) for f in ("f6t", "f8t") for fd in (2, 4, 6)]
TG3D_REF = ("tg3d_ref64_t2.5", "taylor-green-3d", {"n": 64, "t_end": 2.5},
            {"symmetry": "mirror"})
HISTORY_FILES = {"taylor-green-2d": "max_velocity.csv", "taylor-green-3d": "energy.csv",
                 "acoustic-scattering": "pressure_histories.csv"}


def _rows() -> dict[str, dict[str, Any]]:
    path = RES / "rows.json"
    return {r["label"]: r for r in json.loads(path.read_text())} if path.exists() else {}


def _save(row: dict[str, Any]) -> None:
    import fcntl

    RES.mkdir(parents=True, exist_ok=True)
    RUNS.mkdir(parents=True, exist_ok=True)
    with open(RUNS / ".rows.lock", "w") as lock:  # several sections may run at once
        fcntl.flock(lock, fcntl.LOCK_EX)
        rows = _rows()
        rows[row["label"]] = row
        tmp = RES / "rows.json.tmp"
        tmp.write_text(json.dumps(list(rows.values()), indent=1) + "\n")
        tmp.replace(RES / "rows.json")


def _keep_history(label: str, case_name: str, out: Path) -> None:
    """The run's case history, every k-th row so that at most MAX_ROWS stay (and the last)."""
    src = out / HISTORY_FILES[case_name]
    lines = src.read_text().splitlines()
    head, body = lines[0], lines[1:]
    k = max(1, math.ceil(len(body) / MAX_ROWS))
    keep = body[::k] + ([body[-1]] if (len(body) - 1) % k else [])
    HIST.mkdir(parents=True, exist_ok=True)
    (HIST / f"{label}.csv").write_text("\n".join([head, *keep]) + "\n")


def run(label: str, case_name: str, cp: dict, sp: dict, kind: str = "sph") -> dict[str, Any]:
    case = get_case(case_name)
    cpo = case.params(**cp)
    nump = SolverParams(**sp) if kind == "sph" else ReferenceParams(**sp)
    want = {"case": dataclasses.asdict(cpo),
            ("solver" if kind == "sph" else "reference"): dataclasses.asdict(nump)}
    out = RUNS / label
    old = out / "summary.json"
    if old.exists():
        s = json.loads(old.read_text())
        if (output.same_parameters(s["parameters"], want)
                and s["status"] in ("completed", "unstable") and label in _rows()):
            print(f"[{label}] reused ({s['status']})", flush=True)
            return s
    if out.exists():
        shutil.rmtree(out)
    print(f"[{label}] {case_name} {cp} {sp} ...", flush=True)
    t0 = time.perf_counter()
    if kind == "sph":
        s = solver.run(case, cpo, nump, out, progress=False)
    else:
        s = run_reference(case, cpo, nump, out, progress=False)
    print(f"[{label}] {s['status']} in {time.perf_counter() - t0:.0f} s", flush=True)
    if s["status"] == "interrupted":
        sys.exit(f"[{label}] interrupted")
    _keep_history(label, case_name, out)
    keep = {k: v for k, v in s.items() if isinstance(v, int | float | str | bool) or v is None}
    _save({"label": label, "kind": kind, "case_params": cp, "numerics": sp, **keep})
    return s


# ----------------------------------------------------------------------------- cost


def ops_cost() -> None:
    """ns per node of equations.acceleration (pressure gradient + viscous term, numba)."""
    from hrsph_ref.equations import acceleration, pressure

    rng = np.random.default_rng(1)
    lines = []
    for dim, n in ((2, 256), (3, 64)):
        shape = (n,) * dim
        u = rng.normal(size=(dim, *shape))
        rho = 1.0 + 0.01 * rng.normal(size=shape)
        p = pressure(rho, 10.0)
        for fd in (2, 4, 6):
            acceleration(rho, u, p, 1.0 / n, 0.01, backend="numba", fd_order=fd)  # compile
        # the orders in turn, so that each sees the same load; the best of many calls, in
        # CPU time of this process (on a loaded machine wall time counts the waits)
        best = {fd: math.inf for fd in (2, 4, 6)}
        for _ in range(40):
            for fd in (2, 4, 6):
                t0 = time.process_time()
                acceleration(rho, u, p, 1.0 / n, 0.01, backend="numba", fd_order=fd)
                best[fd] = min(best[fd], time.process_time() - t0)
        for fd in (2, 4, 6):
            lines.append({"dim": dim, "n": n, "fd_order": fd,
                          "ns_per_node": best[fd] / n**dim * 1e9})
            print(lines[-1], flush=True)
    RES.mkdir(parents=True, exist_ok=True)
    with open(RES / "ops_cost.csv", "w") as f:
        f.write("dim,n,fd_order,ns_per_node\n")
        for r in lines:
            f.write(f"{r['dim']},{r['n']},{r['fd_order']},{r['ns_per_node']:.2f}\n")


# ----------------------------------------------------------------------------- report


def _hist(label: str) -> dict[str, np.ndarray]:
    d = np.genfromtxt(HIST / f"{label}.csv", delimiter=",", names=True)
    return {k: d[k] for k in d.dtype.names}


def _f(v: Any, spec: str = ".3g") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return format(v, spec) if isinstance(v, float) else str(v)


def _tg2d_table(rows: dict, suffix: str = "", title: str = "") -> list[str]:
    out = [title, "", "| fd order | filter | max L_inf 16^2 | 32^2 | 64^2 | order 16-32 | "
           "32-64 | fitted | wall s 16 / 32 / 64 | steps 64^2 |", "|" + "---|" * 10]
    for fd in (2, 4, 6):
        for fname in ("f6t", "f8t", "f0"):
            labs = [f"tg2d_n{n}_fd{fd}_{fname}{suffix}" for n in (16, 32, 64)]
            if not all(lab in rows for lab in labs):
                continue
            rs = [rows[lab] for lab in labs]
            e = [r["linf_max"] for r in rs]
            o = observed_order([1 / 16, 1 / 32, 1 / 64], e)
            out.append(f"| {fd} | {fname} | " + " | ".join(f"{v:.3g}" for v in e)
                       + f" | {o[0]:.2f} | {o[1]:.2f} | "
                       f"{fitted_order([1 / 16, 1 / 32, 1 / 64], e):.2f} | "
                       + " / ".join(f"{r['wall_seconds']:.0f}" for r in rs)
                       + f" | {rs[-1]['steps']} |")
    return out + [""]


def _plan(rows: dict) -> list[str]:
    """Cost estimates of the runs not made here, from the measured ones: wall time per node
    and step of a run at the same order, times nodes and steps of the planned one (the
    acoustic step is h / c times a constant, so steps grow as n)."""
    out = ["## Planned runs (estimated from the measured rows; loaded machine, 1 thread)", "",
           "| run | from row | scale (nodes x steps) | estimate |",
           "|---|---|---|---|"]
    for fd in (2, 4, 6):
        lab = f"ac_300_fd{fd}_on"
        if lab in rows:
            w = rows[lab]["wall_seconds"]
            out.append(f"| acoustic 600^2, fd {fd} (with and without the cylinder: each) | "
                       f"{lab} | 8 | {8 * w / 3600:.1f} h |")
    hard = ROOT / "results" / "hrsph_hard_tg3d.json"
    base = {r["label"]: r for r in json.loads(hard.read_text())} if hard.exists() else {}
    two = rows.get("tg3d_n32_fd2_f6t")
    for fd in (2, 4, 6):
        lab = f"tg3d_n32_fd{fd}_f6t"
        if lab in rows and two and "tg3d_sph_64" in base:
            # the order-2 64^3 run to t = 20 (hrsph_hardcases.py, 1 thread, shared cores),
            # times (n/64)^4 and this order's wall per run over order 2's at 32^3
            r64 = base["tg3d_sph_64"]
            ratio = rows[lab]["wall_seconds"] / two["wall_seconds"]
            for n in (64, 96, 128):
                est = r64["wall_s"] * (n / 64) ** 4 * ratio
                out.append(f"| 3-D Taylor-Green {n}^3 to t = 20, fd {fd} | tg3d_sph_64 "
                           f"({r64['wall_s']:.0f} s) x {lab} / tg3d_n32_fd2_f6t ({ratio:.2f}) "
                           f"| {(n / 64) ** 4:.1f} | {est / 3600:.1f} h |")
    return out + [""]


def _which(rows: dict) -> list[str]:
    """The cheapest measured setting (least wall time) that meets each target."""
    def tg2d(fd: int, f: str, sfx: str = "") -> list[dict] | None:
        labs = [f"tg2d_n{n}_fd{fd}_{f}{sfx}" for n in (16, 32, 64)]
        return [rows[x] for x in labs] if all(x in rows for x in labs) else None

    cands: dict[str, list[tuple[float, str]]] = {}
    for fd in (2, 4, 6):
        for f in ("f6t", "f8t", "f0"):
            for sfx in ("", "_ma0.05", "_ma0.025"):
                rs = tg2d(fd, f, sfx)
                if rs is None:
                    continue
                e = [r["linf_max"] for r in rs]
                o = observed_order([1 / 16, 1 / 32, 1 / 64], e)
                name = f"fd{fd} {f}{sfx.replace('_', ' ')}"
                if min(o) >= 2.0:
                    cands.setdefault("2-D TG: order >= 2 over 16^2-64^2", []).append(
                        (sum(r["wall_seconds"] for r in rs), name))
                for r, n in zip(rs, (16, 32, 64), strict=True):
                    if r["linf_max"] <= 0.005:
                        cands.setdefault("2-D TG: max L_inf <= 0.5 %", []).append(
                            (r["wall_seconds"], f"{name} {n}^2"))
    for lab, *_ in ACOUSTIC + ACOUSTIC600:
        if lab in rows and rows[lab]["case_params"]["cylinder"] == "on":
            r = rows[lab]
            key = f"acoustic: worst error <= {0.15 if r['case_params']['n'] == 300 else 0.05}"
            lim = 0.15 if r["case_params"]["n"] == 300 else 0.05
            cands.setdefault(key, [])
            if _acoustic_error(lab, rows) <= lim:
                cands[key].append((r["wall_seconds"], lab))
    for lab, *_ in TG3D:
        if lab in rows and "_eps_ratio_t2" in rows[lab]:
            cands.setdefault("3-D TG 32^3: -dE/dt(2) within 10 % of the reference", [])
            if abs(rows[lab]["_eps_ratio_t2"] - 1.0) <= 0.1:
                cands["3-D TG 32^3: -dE/dt(2) within 10 % of the reference"].append(
                    (rows[lab]["wall_seconds"], lab))
    out = ["## Which case needs what (cheapest measured setting per target)", "",
           "| target | cheapest setting that meets it | wall s | settings measured |",
           "|---|---|---|---|"]
    for key, c in cands.items():
        c.sort()
        out.append(f"| {key} | {c[0][1] if c else 'none measured'} | "
                   f"{f'{c[0][0]:.0f}' if c else ''} | {len(c)} meet it |")
    return out + [""]


def _stencil_table() -> list[str]:
    """Properties of the stencils, from operators.py (no run)."""
    from hrsph_ref import operators as op
    from hrsph_ref.timestep import order_scales

    kh = np.linspace(1e-4, math.pi, 200001)
    out = ["## The stencils (operators.py)", "",
           "k* h: modified wavenumber of the first derivative; v_g / c = d(k* h)/d(kh), the "
           "group velocity of a sound wave under it; the acoustic pulse (sigma = 2.3 h at 300^2, "
           "4.6 h at 600^2) has its energy at k sigma about 1, i.e. kh = 0.43 and 0.22.", "",
           "| order | max k* h | kh with phase error < 0.1 % | points per wavelength | "
           "v_g / c at kh = 0.43 | at 0.87 | dt factor acoustic | dt factor viscous (3-D) |",
           "|---|---|---|---|---|---|---|---|"]
    for order in op.FD_ORDERS:
        ks = op.modified_wavenumber(kh, order)
        ok = kh[np.abs(ks / kh - 1.0) < 1e-3].max()
        vg = np.gradient(ks, kh)
        sa, sv = order_scales(3, order)
        out.append(f"| {order} | {ks.max():.4f} | {ok:.3f} | {2 * math.pi / ok:.1f} | "
                   f"{np.interp(0.43, kh, vg):.4f} | {np.interp(0.87, kh, vg):.4f} | "
                   f"{sa:.3f} | {sv:.3f} |")
    return out + [""]


def _acoustic_error(label: str, rows: dict) -> float:
    r = rows[label]
    return max(v for k, v in r.items() if k.startswith("err_"))


def report() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = _rows()
    md = ["# hrSPH accuracy per unit of cost (generated by benchmarks/hrsph_accuracy.py)", "",
          f"All {LOADED}.", "",
          "Filter settings: f6t = strength 1, order 6, time scaling (the damping per unit "
          "time fixed: filters.remesh_strength); f6s = the same per remesh (step scaling); "
          "f8t = order 8, time scaling; f0 = no filter.", ""]
    md += _stencil_table()
    if (RES / "ops_cost.csv").exists():
        c = np.genfromtxt(RES / "ops_cost.csv", delimiter=",", names=True)
        md += ["## Cost of the mesh right-hand side (equations.acceleration, numba, one "
               "thread; best CPU time of 40 calls)", "",
               "| dim | n | fd order | ns per node | over order 2 |",
               "|---|---|---|---|---|"]
        for r in c:
            base = c[(c["dim"] == r["dim"]) & (c["fd_order"] == 2)]["ns_per_node"][0]
            md.append(f"| {int(r['dim'])} | {int(r['n'])} | {int(r['fd_order'])} | "
                      f"{r['ns_per_node']:.1f} | {r['ns_per_node'] / base:.2f} |")
        md.append("")
    md += _tg2d_table(rows, "", "## 2-D Taylor-Green, Re 100, Ma 0.1 (max L_inf over the run)")
    for ma in (0.05, 0.025):
        md += _tg2d_table(rows, f"_ma{ma:g}", f"## 2-D Taylor-Green, Re 100, Ma {ma:g}")
    dt_rows = [rows[lab] for lab, *_ in TG2D_DT if lab in rows]
    if dt_rows:
        md += ["## 2-D Taylor-Green 16^2 at dt = 1e-4 (the default step is 0.005)", "",
               "| run | status | max L_inf | steps | wall s |", "|---|---|---|---|---|"]
        md += [f"| {r['label']} | {r['status']} | {r['linf_max']:.3g} | {r['steps']} | "
               f"{r['wall_seconds']:.0f} |" for r in dt_rows]
        md.append("")
    ac = [lab for lab, *_ in ACOUSTIC + ACOUSTIC600 if lab in rows]
    if ac:
        md += ["## Acoustic scattering (max |p' - exact| / exact peak; 'off' = no cylinder, "
               "against the free-space solution)", "",
               "| run | fd order | cylinder | 90 direct | 90 reflected | 135 direct | "
               "135 reflected | 180 | worst | steps | wall s |", "|" + "---|" * 11]
        for lab in ac:
            r = rows[lab]
            if r["case_params"]["cylinder"] == "on":
                cells = [r.get(k) for k in ("err_90_direct", "err_90_reflected",
                                            "err_135_direct", "err_135_reflected",
                                            "err_180_all")]
            else:
                cells = [r.get("err_90_all"), None, r.get("err_135_all"), None,
                         r.get("err_180_all")]
            md.append(f"| {lab} | {r['numerics']['fd_order']} | "
                      f"{r['case_params']['cylinder']} | "
                      + " | ".join(_f(v) for v in cells)
                      + f" | {_acoustic_error(lab, rows):.3g} | {r['steps']} | "
                      f"{r['wall_seconds']:.0f} |")
        md.append("")
    if TG3D_REF[0] in rows and any(lab in rows for lab, *_ in TG3D):
        ref = _hist(TG3D_REF[0])
        md += ["## 3-D Taylor-Green 32^3, Re 1600, laminar phase (-dE/dt over the 64^3 "
               "spectral reference's, one octant)", "",
               "| run | t = 1 | t = 2 | t = 2.5 | max E_k error to t = 2.5 (of E(0)) | "
               "steps | wall s |", "|---|---|---|---|---|---|---|"]
        for lab, *_ in TG3D:
            if lab not in rows:
                continue
            e = _hist(lab)
            rat = [np.interp(t, e["t"], e["dissipation"]) / np.interp(t, ref["t"],
                                                                     ref["dissipation"])
                   for t in (1.0, 2.0, 2.45)]
            err = np.abs(e["E_k"] - np.interp(e["t"], ref["t"], ref["E_k"])).max() / 0.125
            rows[lab]["_eps_ratio_t2"] = rat[1]
            rows[lab]["_err"] = err
            md.append(f"| {lab} | " + " | ".join(f"{v:.3f}" for v in rat)
                      + f" | {100 * err:.2f} % | {rows[lab]['steps']} | "
                      f"{rows[lab]['wall_seconds']:.0f} |")
        md.append("")
    md += _which(rows)
    md += _plan(rows)
    (RES / "report.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    _figures(rows, plt)


def _figures(rows: dict, plt) -> None:
    """Error against wall time, one figure per benchmark, one line per setting."""
    mark = {2: "o", 4: "s", 6: "^"}
    style = {"f6t": "-", "f8t": "--", "f0": ":"}

    def fig(name: str, title: str, ylabel: str) -> tuple[Any, Any]:
        f, ax = plt.subplots(figsize=(6.5, 4.5))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time, s (loaded machine, 1 thread)")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        return f, ax

    f, ax = fig("tg2d", "2-D Taylor-Green, Re 100, Ma 0.1, 16^2-64^2", "max L_inf")
    for fd in (2, 4, 6):
        for fname in ("f6t", "f8t", "f0"):
            labs = [f"tg2d_n{n}_fd{fd}_{fname}" for n in (16, 32, 64)]
            rs = [rows[lab] for lab in labs if lab in rows]
            if rs:
                ax.plot([r["wall_seconds"] for r in rs], [r["linf_max"] for r in rs],
                        style[fname], marker=mark[fd], label=f"fd{fd} {fname}")
    ax.legend(fontsize=7, ncol=3)
    f.tight_layout()
    f.savefig(RES / "fig_tg2d.png", dpi=90)
    plt.close(f)

    ac = [lab for lab, *_ in ACOUSTIC + ACOUSTIC600 if lab in rows]
    if ac:
        f, ax = fig("acoustic", "acoustic scattering: worst point error",
                    "max |p' - exact| / peak")
        for cyl in ("on", "off"):
            for fd in (2, 4, 6):
                pts = [(rows[lab]["wall_seconds"], _acoustic_error(lab, rows), lab)
                       for lab in ac if rows[lab]["numerics"]["fd_order"] == fd
                       and rows[lab]["case_params"]["cylinder"] == cyl]
                if pts:
                    pts.sort()
                    ax.plot([p[0] for p in pts], [p[1] for p in pts],
                            "-" if cyl == "on" else ":", marker=mark[fd],
                            label=f"fd{fd}, cylinder {cyl}")
        ax.axhline(0.15, color="k", lw=0.5)
        ax.legend(fontsize=7)
        f.tight_layout()
        f.savefig(RES / "fig_acoustic.png", dpi=90)
        plt.close(f)
        # the histories of the 300^2 runs with the cylinder
        f, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        for fd in (2, 4, 6):
            lab = f"ac_300_fd{fd}_on"
            if lab in rows:
                h = _hist(lab)
                for ax, th in zip(axes, (90, 135, 180), strict=True):
                    if fd == 2:
                        ax.plot(h["t"], h[f"exact_{th}"], "k-", lw=1.5, label="exact")
                    ax.plot(h["t"], h[f"p_{th}"], "--", label=f"fd{fd} 300^2")
                    ax.set_ylabel(f"p'/eps, {th} deg")
        axes[0].legend(fontsize=7)
        axes[-1].set_xlabel("c t")
        f.tight_layout()
        f.savefig(RES / "fig_acoustic_histories.png", dpi=90)
        plt.close(f)

    t3 = [lab for lab, *_ in TG3D if lab in rows and "_err" in rows[lab]]
    if t3:
        f, ax = fig("tg3d", "3-D Taylor-Green 32^3 to t = 2.5 against 64^3 spectral",
                    "max E_k error / E(0)")
        for fname in ("f6t", "f8t"):
            for fd in (2, 4, 6):
                lab = f"tg3d_n32_fd{fd}_{fname}"
                if lab in t3:
                    ax.plot(rows[lab]["wall_seconds"], rows[lab]["_err"], marker=mark[fd],
                            ls="", label=f"fd{fd} {fname}")
        ax.legend(fontsize=7)
        f.tight_layout()
        f.savefig(RES / "fig_tg3d.png", dpi=90)
        plt.close(f)


SECTIONS = {
    "tg2d": _tg2d_runs(), "tg2d_ma": _tg2d_ma_runs(), "tg2d_dt": TG2D_DT,
    "acoustic": ACOUSTIC, "acoustic600": ACOUSTIC600, "tg3d": TG3D,
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sections", nargs="+", choices=[*SECTIONS, "ops", "report"])
    ap.add_argument("--only", default="", help="comma-separated labels")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    only = set(filter(None, args.only.split(",")))
    with threads.use_threads(args.threads):
        _sections(args.sections, only)
    report()
    return 0


def _sections(sections: list[str], only: set[str]) -> None:
    for sec in sections:
        if sec == "ops":
            ops_cost()
            continue
        if sec == "report":
            continue
        if sec == "tg3d" and (not only or TG3D_REF[0] in only):
            run(*TG3D_REF, kind="spectral")
        for lab, case, cp, sp in SECTIONS[sec]:
            if not only or lab in only:
                run(lab, case, cp, sp)


if __name__ == "__main__":
    raise SystemExit(main())

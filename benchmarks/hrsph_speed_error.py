"""hrSPH speed against error: 2-D Taylor-Green convergence and Reynolds sweep, throughput,
interpolation cost against a plain compiled loop, memory of 3-D runs, and PySPH side by side.

    python benchmarks/hrsph_speed_error.py            # everything (about an hour on one core)
    python benchmarks/hrsph_speed_error.py --quick    # small sizes only (a few minutes)
    python benchmarks/hrsph_speed_error.py --sections throughput memory

Each section stores its rows in benchmarks/results/hrsph_<section>.json; the report
(benchmarks/results/hrsph_report.md, CSV tables and PNG figures) is rebuilt from every stored
section, so sections can be re-run one at a time. PySPH runs in its own venv
(--pysph-python, default /tmp/venv-pysph/bin/python), single-threaded.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hrsph_ref import interpolation as interp  # noqa: E402
from hrsph_ref import process, solver  # noqa: E402
from hrsph_ref.cases import get_case  # noqa: E402
from hrsph_ref.diagnostics import fitted_order, observed_order  # noqa: E402
from hrsph_ref.params import SolverParams  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
SECTIONS = ("convergence", "reynolds", "throughput", "memory", "pysph")


# ----------------------------------------------------------------------------- helpers


def run_solver(*args, **kw) -> dict:
    """solver.run; a run stopped by SIGINT or SIGTERM stops the benchmark (exit 130, 143)
    before its section's rows are stored."""
    return process.stop_if_interrupted(solver.run(*args, **kw))


def run_tg2d(n: int, re: float = 100.0, t_end: float | None = None, **solver_kw) -> dict:
    case = get_case("taylor-green-2d")
    with tempfile.TemporaryDirectory() as tmp:
        s = run_solver(case, case.params(n=n, re=re, t_end=t_end), SolverParams(**solver_kw),
                       tmp, progress=False)
    return s


def predicted_viscous_fd_error(n: int, re: float, t: float) -> float:
    """Error of u_max that the compact Laplacian alone makes: the discrete decay rate
    -8 nu sin^2(pi h) / h^2 of the Taylor-Green mode instead of -8 pi^2 nu."""
    h, nu = 1.0 / n, 1.0 / re
    b, bh = -8 * math.pi**2 * nu, -8 * nu * math.sin(math.pi * h) ** 2 / h**2
    return math.exp((bh - b) * t) - 1.0


def save(section: str, rows: list[dict], extra: dict | None = None) -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    data = {"section": section, "date": datetime.datetime.now().isoformat(timespec="seconds"),
            "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
            "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "rows": rows, **(extra or {})}
    (RESULTS / f"hrsph_{section}.json").write_text(json.dumps(data, indent=1) + "\n")


def load(section: str) -> dict | None:
    p = RESULTS / f"hrsph_{section}.json"
    return json.loads(p.read_text()) if p.exists() else None


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


# ----------------------------------------------------------------------------- sections


def convergence(quick: bool) -> None:
    sizes = (16, 32, 64) if quick else (16, 32, 64, 128, 256)
    rows = []
    for n in sizes:
        s = run_tg2d(n)
        rows.append(tg_row(s, n, "default"))
        log(f"convergence n={n}: linf_max={s['linf_max']:.3e} wall={s['wall_seconds']:.1f}s")
    # Remeshing without the filter, and which error dominates at 64^2: halve the time step,
    # halve the Mach number.
    for n in (16, 32, 64) if quick else (16, 32, 64, 128):
        rows.append(tg_row(run_tg2d(n, filter=0.0), n, "filter 0 (unfiltered remeshing)"))
    rows.append(tg_row(run_tg2d(64, acoustic_cfl=0.4), 64, "dt/2 (acoustic_cfl 0.4)"))
    case = get_case("taylor-green-2d")
    with tempfile.TemporaryDirectory() as tmp:
        s = run_solver(case, case.params(n=64, ma=0.05), SolverParams(), tmp, progress=False)
    rows.append(tg_row(s, 64, "Ma 0.05"))
    if not quick:  # the compressibility floor: Ma halved at 128^2, no filter
        with tempfile.TemporaryDirectory() as tmp:
            s = run_solver(case, case.params(n=128, ma=0.05), SolverParams(filter=0.0), tmp,
                           progress=False)
        rows.append(tg_row(s, 128, "Ma 0.05, filter 0"))
    rows.append(tg_row(run_tg2d(64, remesh_every=2), 64, "remesh every 2 steps"))
    rows.append(tg_row(run_tg2d(64, remesh_every=3), 64, "remesh every 3 steps"))
    log("convergence: variants done")
    save("convergence", rows)


def tg_row(s: dict, n: int, variant: str) -> dict:
    return {
        "n": n, "variant": variant, "re": s["parameters"]["case"]["re"],
        "ma": s["parameters"]["case"]["ma"], "steps": s["steps"],
        "wall_seconds": s["wall_seconds"], "particle_steps_per_second":
        s["particle_steps_per_second"], "linf_max": s["linf_max"], "l2_max": s["l2_max"],
        "signed_end": s["u_max_end"] / s["u_exact_end"] - 1.0,
        "predicted_viscous_fd": predicted_viscous_fd_error(n, s["parameters"]["case"]["re"],
                                                           s["t"]),
        "binding": s["binding_limit"], "status": s["status"], "t": s["t"],
        "reason": s["reason"],
    }


def reynolds(quick: bool) -> None:
    rows = []
    for re_ in (1.0, 10.0, 100.0) if quick else (1.0, 10.0, 100.0, 1000.0):
        for variant, kw in (("default", {}), ("filter 0 (unfiltered remeshing)", {"filter": 0.0})):
            s = run_tg2d(64, re=re_, **kw)
            rows.append(tg_row(s, 64, variant))
            log(f"reynolds Re={re_:g} {variant}: {s['status']} linf_max={s['linf_max']:.3e} "
                f"wall={s['wall_seconds']:.1f}s")
    save("reynolds", rows)


# A plain compiled loop for comparison: the textbook scatter and gather with a modulo per
# node, no specialisation. The solver's numba hot path must be within 2x of it.
@numba.njit(cache=True)
def plain_p2m_2d(x, q, out, inv_h):
    n0, n1 = out.shape[1], out.shape[2]
    for p in range(x.shape[1]):
        xi, yi = x[0, p] * inv_h, x[1, p] * inv_h
        i0, j0 = int(np.floor(xi)) - 1, int(np.floor(yi)) - 1
        for a in range(4):
            sx = abs(xi - (i0 + a))
            wx = 1 - 2.5 * sx**2 + 1.5 * sx**3 if sx < 1 else 0.5 * (1 - sx) * (2 - sx) ** 2
            for b in range(4):
                sy = abs(yi - (j0 + b))
                wy = 1 - 2.5 * sy**2 + 1.5 * sy**3 if sy < 1 else 0.5 * (1 - sy) * (2 - sy) ** 2
                for k in range(q.shape[0]):
                    out[k, (i0 + a) % n0, (j0 + b) % n1] += wx * wy * q[k, p]


@numba.njit(cache=True)
def plain_m2p_2d(x, f, out, inv_h):
    n0, n1 = f.shape[1], f.shape[2]
    for p in range(x.shape[1]):
        xi, yi = x[0, p] * inv_h, x[1, p] * inv_h
        i0, j0 = int(np.floor(xi)) - 1, int(np.floor(yi)) - 1
        for k in range(f.shape[0]):
            out[k, p] = 0.0
        for a in range(4):
            sx = abs(xi - (i0 + a))
            wx = 1 - 2.5 * sx**2 + 1.5 * sx**3 if sx < 1 else 0.5 * (1 - sx) * (2 - sx) ** 2
            for b in range(4):
                sy = abs(yi - (j0 + b))
                wy = 1 - 2.5 * sy**2 + 1.5 * sy**3 if sy < 1 else 0.5 * (1 - sy) * (2 - sy) ** 2
                for k in range(f.shape[0]):
                    out[k, p] += wx * wy * f[k, (i0 + a) % n0, (j0 + b) % n1]


@numba.njit(cache=True)
def plain_p2m_3d(x, q, out, inv_h):
    n0, n1, n2 = out.shape[1], out.shape[2], out.shape[3]
    for p in range(x.shape[1]):
        xi, yi, zi = x[0, p] * inv_h, x[1, p] * inv_h, x[2, p] * inv_h
        i0, j0, l0 = int(np.floor(xi)) - 1, int(np.floor(yi)) - 1, int(np.floor(zi)) - 1
        for a in range(4):
            sx = abs(xi - (i0 + a))
            wx = 1 - 2.5 * sx**2 + 1.5 * sx**3 if sx < 1 else 0.5 * (1 - sx) * (2 - sx) ** 2
            for b in range(4):
                sy = abs(yi - (j0 + b))
                wy = 1 - 2.5 * sy**2 + 1.5 * sy**3 if sy < 1 else 0.5 * (1 - sy) * (2 - sy) ** 2
                for c in range(4):
                    sz = abs(zi - (l0 + c))
                    wz = (1 - 2.5 * sz**2 + 1.5 * sz**3 if sz < 1
                          else 0.5 * (1 - sz) * (2 - sz) ** 2)
                    for k in range(q.shape[0]):
                        out[k, (i0 + a) % n0, (j0 + b) % n1, (l0 + c) % n2] += (
                            wx * wy * wz * q[k, p])


@numba.njit(cache=True)
def plain_m2p_3d(x, f, out, inv_h):
    n0, n1, n2 = f.shape[1], f.shape[2], f.shape[3]
    for p in range(x.shape[1]):
        xi, yi, zi = x[0, p] * inv_h, x[1, p] * inv_h, x[2, p] * inv_h
        i0, j0, l0 = int(np.floor(xi)) - 1, int(np.floor(yi)) - 1, int(np.floor(zi)) - 1
        for k in range(f.shape[0]):
            out[k, p] = 0.0
        for a in range(4):
            sx = abs(xi - (i0 + a))
            wx = 1 - 2.5 * sx**2 + 1.5 * sx**3 if sx < 1 else 0.5 * (1 - sx) * (2 - sx) ** 2
            for b in range(4):
                sy = abs(yi - (j0 + b))
                wy = 1 - 2.5 * sy**2 + 1.5 * sy**3 if sy < 1 else 0.5 * (1 - sy) * (2 - sy) ** 2
                for c in range(4):
                    sz = abs(zi - (l0 + c))
                    wz = (1 - 2.5 * sz**2 + 1.5 * sz**3 if sz < 1
                          else 0.5 * (1 - sz) * (2 - sz) ** 2)
                    for k in range(f.shape[0]):
                        out[k, p] += wx * wy * wz * f[k, (i0 + a) % n0, (j0 + b) % n1,
                                                     (l0 + c) % n2]


def _time(fn, min_seconds: float = 0.3) -> float:
    fn()  # compile / warm up
    reps, start = 0, time.perf_counter()
    while True:
        fn()
        reps += 1
        el = time.perf_counter() - start
        if el > min_seconds:
            return el / reps


def _interp_timings(x, q, f, shape, h, plain_p2m, plain_m2p, out_m, out_p) -> dict:
    def plain_p2m_call() -> None:
        out_m[:] = 0.0
        plain_p2m(x, q, out_m, 1 / h)

    return {
        "p2m numpy reference": _time(lambda: interp.p2m_numpy(x, q, shape, h)),
        "p2m solver hot path (numba)": _time(lambda: interp.p2m_numba(x, q, shape, h)),
        "p2m plain compiled loop": _time(plain_p2m_call),
        "m2p numpy reference": _time(lambda: interp.m2p_numpy(x, f, h)),
        "m2p solver hot path (numba)": _time(lambda: interp.m2p_numba(x, f, h)),
        "m2p plain compiled loop": _time(lambda: plain_m2p(x, f, out_p, 1 / h)),
    }


def throughput(quick: bool) -> None:
    rows = []
    rng = np.random.default_rng(1)
    for dim, n in ((2, 64), (2, 256), (3, 32), (3, 64)) if not quick else ((2, 64), (3, 32)):
        shape, h = (n,) * dim, 1.0 / n
        npart = n**dim
        # Particles displaced by up to 0.1 h from the nodes: what a remeshed step sees.
        x = interp.node_positions(shape, h) + 0.1 * h * rng.random((dim, npart))
        q = rng.random((dim + 1, npart))
        f = rng.random((dim, *shape))
        plain_p2m = plain_p2m_2d if dim == 2 else plain_p2m_3d
        plain_m2p = plain_m2p_2d if dim == 2 else plain_m2p_3d
        out_m = np.zeros((dim + 1, *shape))
        out_p = np.zeros((dim, npart))
        ref_m = interp.p2m_numpy(x, q, shape, h)
        plain_p2m(x, q, out_m, 1 / h)
        assert np.allclose(out_m, ref_m, atol=1e-12), "plain loop disagrees with the reference"

        timings = _interp_timings(x, q, f, shape, h, plain_p2m, plain_m2p, out_m, out_p)
        for name, sec in timings.items():
            rows.append({"kind": "interpolation", "dim": dim, "n": n, "particles": npart,
                         "what": name, "quantities": q.shape[0] if "p2m" in name else dim,
                         "ns_per_particle": sec / npart * 1e9})
        log(f"throughput interpolation {dim}-D n={n} done")
    # Full steps: TG at a fixed number of steps, both backends.
    cases = ((2, 64), (2, 128), (2, 256), (3, 32), (3, 64)) if not quick else ((2, 64), (3, 16))
    for dim, n in cases:
        for backend in ("numba", "numpy"):
            if backend == "numpy" and n**dim > 70000:
                continue  # the reference is for checking, not for big runs
            name = "taylor-green-2d" if dim == 2 else "taylor-green-3d"
            case = get_case(name)
            steps = 40 if dim == 2 else 8
            dt_est = 0.8 * (case.physics(case.params(n=n)).h) / 10.0
            with tempfile.TemporaryDirectory() as tmp:
                s = run_solver(case, case.params(n=n, t_end=steps * dt_est),
                               SolverParams(backend=backend), tmp, progress=False)
            rows.append({"kind": "full step", "dim": dim, "n": n, "particles": n**dim,
                         "what": f"full RK3 step + remesh ({backend})", "steps": s["steps"],
                         "particle_steps_per_second": s["particle_steps_per_second"]})
            log(f"throughput step {dim}-D n={n} {backend}: "
                f"{s['particle_steps_per_second']:.3g} particle-steps/s")
    save("throughput", rows, {"threads": numba.get_num_threads()})


MEMORY_CHILD = """
import resource, sys, json, tempfile, time
sys.path.insert(0, {root!r})
from hrsph_ref import solver
from hrsph_ref.cases import get_case
from hrsph_ref.params import SolverParams
case = get_case("taylor-green-3d")
n = {n}
cp = case.params(n=n, t_end={steps} * 0.8 * (6.283185307179586 / n) / 10.0)
with tempfile.TemporaryDirectory() as tmp:
    s = solver.run(case, cp, SolverParams(), tmp, progress=False)
print(json.dumps({{"maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                  "steps": s["steps"], "wall": s["wall_seconds"],
                  "pps": s["particle_steps_per_second"]}}))
"""


def memory(quick: bool) -> None:
    rows = []
    for n in (32, 64) if quick else (64, 128):
        steps = 3
        code = MEMORY_CHILD.format(root=str(ROOT), n=n, steps=steps)
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True)
        d = json.loads(res.stdout.strip().splitlines()[-1])
        rows.append({"n": n, "particles": n**3, "steps": d["steps"],
                     "peak_rss_mb": d["maxrss_kb"] / 1024, "wall_seconds": d["wall"],
                     "particle_steps_per_second": d["pps"]})
        log(f"memory n={n}: {d['maxrss_kb'] / 1024:.0f} MB")
    save("memory", rows)


def run_pysph(python: str, scheme: str, nx: int, workdir: Path) -> dict:
    """PySPH's taylor_green example at Re = 100 to its t = 2, single thread."""
    out = workdir / f"{scheme}_{nx}"
    args = [python, "-m", "pysph.examples.taylor_green", "--nx", str(nx), "--re", "100",
            "--no-openmp", "-d", str(out), "--scheme"]
    label = scheme
    if scheme == "wcsph-remesh":
        args += ["wcsph", "--remesh", "1", "--remesh-eq", "m4"]
        label = "wcsph --remesh 1 --remesh-eq m4"
    else:
        args += [scheme]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    start = time.perf_counter()
    res = subprocess.run(args, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    row = {"code": "PySPH 1.0b2", "scheme": label, "nx": nx, "particles": nx * nx,
           "wall_seconds_total": wall}
    if res.returncode != 0:
        row["status"] = f"failed (exit {res.returncode}): {res.stderr.strip()[-300:]}"
        return row
    m = re.search(r"Run took: ([0-9.]+) secs", res.stdout + res.stderr)
    row["wall_seconds"] = float(m.group(1)) if m else wall
    d = np.load(out / "results.npz")
    err = np.abs(d["decay"] / d["decay_ex"] - 1.0)
    row.update({"status": "completed", "t_end": float(d["t"][-1]),
                "linf_max": float(err.max()), "linf_end": float(err[-1]),
                "samples": int(len(d["t"]))})
    return row


def pysph(quick: bool, python: str, reuse: bool = False) -> None:
    rows = []
    old = load("pysph") if reuse else None
    sizes = (50,) if quick else (50, 100)
    for nx in sizes:
        s = run_tg2d(nx, t_end=2.0)
        rows.append({"code": "hrsph_ref",
                     "scheme": "hrSPH defaults (M'4 remesh every step, RK3, filter 1)",
                     "nx": nx, "particles": nx * nx, "wall_seconds": s["wall_seconds"],
                     "status": s["status"], "t_end": s["t"], "linf_max": s["linf_max"],
                     "linf_end": s["linf_end"]})
        log(f"pysph-comparison ours nx={nx}: linf_max={s['linf_max']:.3e}")
    if old:  # keep PySPH's rows (they take most of the section's time), re-measure ours
        rows += [r for r in old["rows"] if r.get("code") != "hrsph_ref"]
        save("pysph", rows, {"pysph_date": old.get("pysph_date", old["date"])})
        return
    if not Path(python).exists():
        rows.append({"code": "PySPH", "status": f"not run: {python} does not exist "
                     "(python3 -m venv /tmp/venv-pysph && /tmp/venv-pysph/bin/pip install "
                     "pysph matplotlib)"})
    else:
        with tempfile.TemporaryDirectory() as tmp:
            for nx in sizes:
                for scheme in ("edac", "wcsph-remesh"):
                    log(f"pysph {scheme} nx={nx} ...")
                    row = run_pysph(python, scheme, nx, Path(tmp))
                    rows.append(row)
                    log(f"pysph {scheme} nx={nx}: {row.get('status')} "
                        f"linf_max={row.get('linf_max')} wall={row.get('wall_seconds')}")
    save("pysph", rows, {"pysph_date": datetime.datetime.now().isoformat(timespec="seconds")})


# ----------------------------------------------------------------------------- report


def md_table(rows: list[dict], cols: list[tuple[str, str, str]]) -> str:
    """cols: (key, header, format)."""
    out = ["| " + " | ".join(h for _, h, _ in cols) + " |",
           "|" + "|".join("---" for _ in cols) + "|"]
    for r in rows:
        cells = []
        for k, _, fmt in cols:
            v = r.get(k)
            cells.append("" if v is None else (format(v, fmt) if fmt else str(v)))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def write_csv(name: str, rows: list[dict]) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(RESULTS / name, "w") as f:
        f.write(",".join(keys) + "\n")
        for r in rows:
            f.write(",".join("" if r.get(k) is None else str(r.get(k)).replace(",", ";")
                             for k in keys) + "\n")


def report() -> None:
    parts = ["# hrSPH benchmarks (generated by benchmarks/hrsph_speed_error.py)\n"]
    conv, rey, thr, mem, pys = (load(s) for s in SECTIONS)
    if conv:
        rows = conv["rows"]
        fits = {}
        for variant in ("default", "filter 0 (unfiltered remeshing)"):
            series = [r for r in rows if r["variant"] == variant]
            if len(series) < 2:
                continue
            hs = [1 / r["n"] for r in series]
            orders = observed_order(hs, [r["linf_max"] for r in series])
            orders2 = observed_order(hs, [r["l2_max"] for r in series])
            for r, o, o2 in zip(series[1:], orders, orders2, strict=True):
                r["order_linf"], r["order_l2"] = o, o2
            fits[variant] = (series[0]["n"], series[-1]["n"],
                             fitted_order(hs, [r["linf_max"] for r in series]),
                             fitted_order(hs, [r["l2_max"] for r in series]))
        base = [r for r in rows if r["variant"] == "default"]
        parts.append(f"## 2-D Taylor-Green, Re = 100, to t = 2 Re/(8 pi^2) = 2.533 "
                     f"({conv['date']})\n")
        parts.append(md_table(rows, [
            ("n", "n", ""), ("variant", "variant", ""), ("steps", "steps", ""),
            ("wall_seconds", "wall s", ".1f"), ("linf_max", "max L_inf", ".3e"),
            ("order_linf", "order", ".2f"), ("l2_max", "max L2", ".3e"),
            ("order_l2", "order L2", ".2f"), ("signed_end", "u_max/exact-1 at end", "+.3e"),
            ("predicted_viscous_fd", "compact-Laplacian prediction", "+.3e"),
            ("binding", "binding dt", ""), ("status", "status", "")]))
        for variant, (n0, n1, fit, fit2) in fits.items():
            parts.append(f"\nLeast-squares order, {variant}, {n0}^2-{n1}^2: {fit:.2f} (max "
                         f"L_inf), {fit2:.2f} (max L2); the source claims 3.")
        parts.append("")
        write_csv("hrsph_convergence.csv", rows)
        fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
        ns = np.array([r["n"] for r in base], float)
        a.loglog(ns, [r["linf_max"] for r in base], "o-", label="max $L_\\infty$")
        a.loglog(ns, [r["l2_max"] for r in base], "s-", label="max $L_2$")
        a.loglog(ns, [abs(r["predicted_viscous_fd"]) for r in base], "k:",
                 label="compact-Laplacian decay error")
        spec = [r for r in rows if r["variant"].startswith("filter 0")]
        if spec:
            a.loglog([r["n"] for r in spec], [r["linf_max"] for r in spec], "x-", color="gray",
                     label="max $L_\\infty$, filter 0 (unfiltered remeshing)")
        a.loglog(ns, base[0]["linf_max"] * (ns / ns[0]) ** -2, "g--", lw=0.8, label="slope -2")
        a.loglog(ns, base[0]["linf_max"] * (ns / ns[0]) ** -3, "r--", lw=0.8, label="slope -3")
        a.set_xlabel("particles per side n")
        a.set_ylabel("error")
        a.legend(fontsize=8)
        a.set_title("2-D Taylor-Green, Re = 100")
        b.loglog([r["wall_seconds"] for r in base], [r["linf_max"] for r in base], "o-",
                 label=f"hrsph_ref {base[0]['n']}^2-{base[-1]['n']}^2 (t=2.53)")
        if pys:
            ours = [r for r in pys["rows"] if r.get("code") == "hrsph_ref"]
            b.loglog([r["wall_seconds"] for r in ours], [r["linf_max"] for r in ours], "s",
                     color="C0", label="hrsph_ref 50^2, 100^2 (t=2)")
        if pys:
            for scheme in sorted({r.get("scheme") for r in pys["rows"]
                                  if r.get("linf_max") and r.get("code") != "hrsph_ref"}):
                sel = [r for r in pys["rows"] if r.get("scheme") == scheme and r.get("linf_max")]
                b.loglog([r["wall_seconds"] for r in sel], [r["linf_max"] for r in sel], "^--",
                         label=f"{sel[0]['code']} {scheme} (t=2)")
        b.set_xlabel("wall seconds (one core)")
        b.set_ylabel("max $L_\\infty$ of $u_{max}$")
        b.legend(fontsize=7)
        b.set_title("error against wall time")
        fig.tight_layout()
        fig.savefig(RESULTS / "hrsph_convergence.png", dpi=100)
        plt.close(fig)
    if rey:
        parts.append(f"\n## 2-D Taylor-Green at 64^2, Reynolds sweep ({rey['date']})\n")
        parts.append(md_table(rey["rows"], [
            ("re", "Re", "g"), ("variant", "variant", ""), ("t", "t reached", ".3g"),
            ("steps", "steps", ""), ("wall_seconds", "wall s", ".1f"),
            ("linf_max", "max L_inf", ".3e"), ("l2_max", "max L2", ".3e"),
            ("binding", "binding dt", ""), ("status", "status", "")]))
        worst = max(r["linf_max"] for r in rey["rows"] if r["variant"] == "default")
        parts.append(f"\nLargest max L_inf with the defaults: {100 * worst:.2f} % "
                     "(claim: below 2 %).\n")
        write_csv("hrsph_reynolds.csv", rey["rows"])
    if thr:
        parts.append(f"\n## Throughput, one thread ({thr['date']}, numba threads available: "
                     f"{thr.get('threads')}; runs are serial)\n")
        irows = [r for r in thr["rows"] if r["kind"] == "interpolation"]
        for r in irows:
            plain = next(p for p in irows if p["dim"] == r["dim"] and p["n"] == r["n"]
                         and p["what"] == r["what"][:3] + " plain compiled loop")
            r["vs_plain"] = r["ns_per_particle"] / plain["ns_per_particle"]
        parts.append(md_table(irows, [
            ("dim", "d", ""), ("n", "n", ""), ("what", "interpolation", ""),
            ("quantities", "fields", ""), ("ns_per_particle", "ns/particle", ".1f"),
            ("vs_plain", "time / plain loop", ".2f")]))
        parts.append("\n")
        parts.append(md_table([r for r in thr["rows"] if r["kind"] == "full step"], [
            ("dim", "d", ""), ("n", "n", ""), ("particles", "particles", ""),
            ("what", "what", ""), ("steps", "steps", ""),
            ("particle_steps_per_second", "particle-steps/s", ".3g")]))
        write_csv("hrsph_throughput.csv", thr["rows"])
        fig, ax = plt.subplots(figsize=(9, 4))
        labels = [f"{r['dim']}-D n={r['n']}\n{r['what'][:3]}" for r in irows[::3]]
        for j, kind in enumerate(("numpy reference", "solver hot path (numba)",
                                  "plain compiled loop")):
            vals = [r["ns_per_particle"] for r in irows if r["what"].endswith(kind)]
            ax.bar(np.arange(len(vals)) + 0.27 * (j - 1), vals, 0.27, label=kind)
        ax.set_xticks(np.arange(len(labels)), labels, fontsize=7)
        ax.set_yscale("log")
        ax.set_ylabel("ns per particle")
        ax.set_title("interpolation cost, one thread")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(RESULTS / "hrsph_interpolation.png", dpi=100)
        plt.close(fig)
    if mem:
        parts.append(f"\n## Peak resident memory of 3-D Taylor-Green runs ({mem['date']})\n")
        parts.append(md_table(mem["rows"], [
            ("n", "n", ""), ("particles", "particles", ""), ("steps", "steps", ""),
            ("peak_rss_mb", "peak RSS MB", ".0f"), ("wall_seconds", "wall s", ".1f"),
            ("particle_steps_per_second", "particle-steps/s", ".3g")]))
        parts.append("\nGoal: under 2048 MB at 128^3.\n")
        write_csv("hrsph_memory.csv", mem["rows"])
    if pys:
        parts.append(f"\n## Side by side with PySPH, 2-D Taylor-Green Re = 100 to t = 2 "
                     f"(ours {pys['date']}, PySPH {pys.get('pysph_date')}; one thread each)\n")
        parts.append(md_table(pys["rows"], [
            ("code", "code", ""), ("scheme", "scheme", ""), ("nx", "nx", ""),
            ("particles", "particles", ""), ("linf_max", "max L_inf", ".3e"),
            ("linf_end", "L_inf at t=2", ".3e"), ("wall_seconds", "wall s (run)", ".1f"),
            ("wall_seconds_total", "wall s (incl. setup/compile)", ".1f"),
            ("status", "status", "")]))
        parts.append("\nPySPH's error is sampled at its output times (every 100 steps); ours "
                     "after every step. Both use max |u| over the particles against U e^{bt}.\n")
        write_csv("hrsph_pysph.csv", pys["rows"])
    (RESULTS / "hrsph_report.md").write_text("\n".join(parts) + "\n")
    print((RESULTS / "hrsph_report.md").read_text())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--sections", nargs="*", choices=SECTIONS, default=list(SECTIONS))
    ap.add_argument("--pysph-python", default="/tmp/venv-pysph/bin/python")
    ap.add_argument("--reuse-pysph", action="store_true",
                    help="keep the stored PySPH rows, re-run only ours")
    ap.add_argument("--report-only", action="store_true")
    args = ap.parse_args()
    global RESULTS
    if args.quick:  # never overwrite the full results with the quick ones
        RESULTS = RESULTS / "hrsph_quick"
    if not args.report_only:
        for sec in args.sections:
            log(f"section {sec}")
            if sec == "pysph":
                pysph(args.quick, args.pysph_python, args.reuse_pysph)
            else:
                globals()[sec](args.quick)
    report()


if __name__ == "__main__":
    sys.exit(process.main_exit(main))

"""The spectral reference on MPI ranks: measured cost per step and transpose volumes, and the
strong-scaling model built on them (docs/scaling.md).

    python benchmarks/reference_scaling.py [--steps 4] [--skip-runs]

1. Wall seconds per step of the Taylor-Green reference, 64^3 periodic and the 128^3 octant, on
   1 and 2 ranks x 1 and 2 threads (mpirun --oversubscribe; on a shared 2-core machine, so 2 x 2
   oversubscribes the cores).
2. The bytes each rank sends in the pencil transposes of one field's transform, as the code
   counts them (PencilFFT.transposed_bytes under mpirun on 2 and 3 ranks), against the model's
   formula (``model_bytes``).
3. The model: per step 4 RK stages x 9 field transforms + 3 for the records (39), each with a
   transpose per distributed axis; compute from the measured single-core cost per point and
   log2; the rank count where the transposes (bandwidth + latency per message) or the gather to
   rank 0 would take as long as the transforms, at 256^3, 512^3 and 1024^3.

Writes benchmarks/results/reference_scaling.md and reference_scaling.json.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
RUNS = (("none", 64), ("mirror", 128))
TRANSFORMS_PER_STEP = 4 * 9 + 3  # 4 stages x (6 inverse + 3 forward) + the step's velocity
NETWORK = {"bandwidth_GBps": 10.0, "latency_us": 2.0}
RANKS_PER_NODE = 32

VOLUMES = """
import json, sys
from mpi4py import MPI
from hrsph_ref.reference.distributed import KINDS
kind, n = sys.argv[1], int(sys.argv[2])
p = KINDS[kind](MPI.COMM_WORLD, 3, n, 6.283185307179586, 0.01)
b = MPI.COMM_WORLD.gather(p.fft.transposed_bytes())
if MPI.COMM_WORLD.Get_rank() == 0:
    print(json.dumps({"kind": kind, "n": n, "ranks": MPI.COMM_WORLD.Get_size(),
                      "bytes_per_rank": b, "grid": [c.Get_size() for c in p.fft.physical.subcomm]}))
"""


def env() -> dict[str, str]:
    return dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")


def stage_shapes(kind: str, n: int) -> tuple[list[tuple[int, ...]], list[int]]:
    """Global shapes after 0..3 axes transformed (the last first) and their item sizes."""
    if kind == "none":
        return [(n, n, n), (n, n, n // 2 + 1), (n, n, n // 2 + 1), (n, n, n // 2 + 1)], \
            [8, 16, 16, 16]
    m, kept = n // 2, math.ceil(n / 3)
    return [(m, m, m), (m, m, kept), (m, kept, kept), (kept, kept, kept)], [8, 8, 8, 8]


def grid(ranks: int) -> tuple[int, int]:
    """MPI_Dims_create's 2-D process grid (the first axis the larger)."""
    best = (ranks, 1)
    for a in range(1, int(math.isqrt(ranks)) + 1):
        if ranks % a == 0:
            best = (ranks // a, a)
    return best


def model_bytes(kind: str, n: int, ranks: int) -> tuple[float, int]:
    """Mean bytes a rank sends per field transform and messages it sends, for the pencil grid
    (p0, p1): the transpose to axis 1 moves the stage-1 field over p1 ranks, the one to axis 0
    the stage-2 field over p0 ranks; a rank keeps 1/p of its block."""
    shapes, size = stage_shapes(kind, n)
    p0, p1 = grid(ranks)
    b, msgs = 0.0, 0
    for s, p in ((1, p1), (2, p0)):
        if p > 1:
            b += math.prod(shapes[s]) * size[s] / ranks * (p - 1) / p
            msgs += p - 1
    return b, msgs


def run_case(kind: str, n: int, ranks: int, threads: int, steps: int, tmp: str) -> dict:
    """Wall seconds per step of the step loop (summary.json) and the CPU seconds of all ranks
    per step: the whole command's CPU time (resource's children) less a 1-step run's, over
    steps - 1 (so the start-up drops out; on a shared machine the wall time waits for other
    jobs, the CPU time much less)."""
    cpu, wall = [], 0.0
    for k in (1, steps):
        out = Path(tmp) / f"{kind}{n}_{ranks}x{threads}_{k}"
        cmd = ["mpirun", "-np", str(ranks), "--oversubscribe", "--bind-to", "none",
               sys.executable, "-m", "hrsph_ref", "reference", "taylor-green-3d", "--n", str(n),
               "--dt", "0.01", "--t-end", str(0.01 * k), "--symmetry", kind, "--quiet",
               "--threads", str(threads), "--out", str(out)]
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT, env=env())
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu.append(r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime)
        s = json.loads((out / "summary.json").read_text())
        assert s["status"] == "completed" and s["steps"] == k
        wall = s["wall_seconds"] / k
    return {"kind": kind, "n": n, "ranks": ranks, "threads": threads, "steps": steps,
            "s_per_step": wall, "cpu_s_per_step": (cpu[1] - cpu[0]) / (steps - 1)}


def volumes(kind: str, n: int, ranks: int) -> dict:
    r = subprocess.run(["mpirun", "-np", str(ranks), "--oversubscribe", sys.executable, "-c",
                        VOLUMES, kind, str(n)], check=True, capture_output=True, text=True,
                       cwd=ROOT, env=env())
    v = json.loads(r.stdout.strip().splitlines()[-1])
    v["model_mean_bytes"] = model_bytes(kind, n, ranks)[0]
    return v


def points(kind: str, n: int) -> int:
    return (n // 2) ** 3 if kind == "mirror" else n**3


def crossover(kind: str, n: int, c: float, per_rank_GBps: float) -> dict:
    """The smallest rank count (powers of 2) where the transposes, or the per-step gather of the
    state and velocity to rank 0, take as long as the ranks' share of the transforms."""
    lat = NETWORK["latency_us"] * 1e-6
    t1 = c * points(kind, n) * math.log2(points(kind, n))
    shapes, size = stage_shapes(kind, n)
    gather = 3 * (math.prod(shapes[-1]) * size[-1] + math.prod(shapes[0]) * 8)
    res: dict = {"t1_s": t1, "gather_s": gather / (NETWORK["bandwidth_GBps"] * 1e9)}
    shared = per_rank_GBps < NETWORK["bandwidth_GBps"]
    for key in ("transposes", "gather"):
        res[key] = None
        p = 2
        while p <= 2**20:
            comp = t1 / p
            if key == "transposes":
                b, msgs = model_bytes(kind, n, p)
                if shared:  # ranks on one node exchange through memory: only 1 - 32/P leaves
                    b *= max(0.0, 1.0 - RANKS_PER_NODE / p)
                comm = TRANSFORMS_PER_STEP * (b / (per_rank_GBps * 1e9) + msgs * lat)
            else:
                comm = res["gather_s"]
            if comm >= comp:
                res[key] = p
                break
            p *= 2
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--skip-runs", action="store_true", help="reuse the stored runs' rows")
    a = ap.parse_args(argv)
    store = RESULTS / "reference_scaling.json"
    old = json.loads(store.read_text()) if store.exists() else {}
    if a.skip_runs:
        rows = old["runs"]
    else:
        rows = []
        with tempfile.TemporaryDirectory() as tmp:
            for kind, n in RUNS:
                for ranks in (1, 2):
                    for threads in (1, 2):
                        rows.append(run_case(kind, n, ranks, threads, a.steps, tmp))
                        print(rows[-1], flush=True)
    vols = [volumes(kind, n, r) for kind, n in RUNS for r in (2, 3)]
    # single-core cost per point and log2 of the points, per kind (1 rank, 1 thread)
    cost = {}
    for kind, n in RUNS:
        r = next(x for x in rows if x["kind"] == kind and x["ranks"] == 1 and x["threads"] == 1)
        cost[kind] = r["cpu_s_per_step"] / (points(kind, n) * math.log2(points(kind, n)))
    model = []
    for kind in ("none", "mirror"):
        for n in (256, 512, 1024):
            for label, bw in (("a 10 GB/s link per rank", NETWORK["bandwidth_GBps"]),
                              (f"{RANKS_PER_NODE} ranks per 10 GB/s node",
                               NETWORK["bandwidth_GBps"] / RANKS_PER_NODE)):
                model.append({"kind": kind, "n": n, "network": label,
                              **crossover(kind, n, cost[kind], bw)})
    data = {"date": datetime.date.today().isoformat(), "machine": "shared 2-core machine",
            "runs": rows, "volumes": vols, "cost_s_per_point_log2": cost,
            "transforms_per_step": TRANSFORMS_PER_STEP, "network": NETWORK, "model": model}
    store.write_text(json.dumps(data, indent=1) + "\n")
    (RESULTS / "reference_scaling.md").write_text(report(data))
    print(report(data))
    return 0


def report(d: dict) -> str:
    lines = ["# Spectral reference on MPI ranks: cost per step and transpose volumes", "",
             f"Generated by `python benchmarks/reference_scaling.py` on {d['date']}, a "
             f"{d['machine']} (other jobs running: the times are upper bounds). Taylor-Green "
             "3-D, fixed dt = 0.01, mpirun --oversubscribe.", "",
             "| grid | ranks | threads | wall s per step | CPU s per step (all ranks) |",
             "|---|---|---|---|---|"]
    for r in d["runs"]:
        g = f"{r['n']}^3 octant" if r["kind"] == "mirror" else f"{r['n']}^3 periodic"
        lines.append(f"| {g} | {r['ranks']} | {r['threads']} | {r['s_per_step']:.3f} | "
                     f"{r['cpu_s_per_step']:.3f} |")
    lines += ["", "Bytes each rank sends per field transform (the code's count under mpirun) "
              "against the model's mean:", "",
              "| grid | ranks | process grid | bytes per rank | model mean |",
              "|---|---|---|---|---|"]
    for v in d["volumes"]:
        g = f"{v['n']}^3 octant" if v["kind"] == "mirror" else f"{v['n']}^3 periodic"
        lines.append(f"| {g} | {v['ranks']} | {'x'.join(map(str, v['grid']))} | "
                     f"{', '.join(map(str, v['bytes_per_rank']))} | "
                     f"{v['model_mean_bytes']:.0f} |")
    c = d["cost_s_per_point_log2"]
    lines += ["", "Single-core cost per step (CPU time, 1 rank x 1 thread): "
              f"{c['none']:.3g} s x N log2 N (periodic, N = n^3), "
              f"{c['mirror']:.3g} s x N log2 N (octant, N = (n/2)^3); {d['transforms_per_step']} "
              f"field transforms per step; network {d['network']['bandwidth_GBps']:g} GB/s, "
              f"{d['network']['latency_us']:g} us per message.", "",
              "| grid | network | 1-core s per step | gather s per step | transposes dominate "
              "from | gather dominates from |", "|---|---|---|---|---|---|"]
    for m in d["model"]:
        g = f"{m['n']}^3 octant" if m["kind"] == "mirror" else f"{m['n']}^3 periodic"
        lines.append(f"| {g} | {m['network']} | {m['t1_s']:.3g} | {m['gather_s']:.3g} | "
                     f"{m['transposes'] or '> 10^6'} ranks | {m['gather'] or '> 10^6'} ranks |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())

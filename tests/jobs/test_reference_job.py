"""The spectral reference's SLURM job (hrsph_ref/job.py), run by a real single-node Slurm
(tests/slurmcluster.py) on 2 ranks, against the serial run."""

from __future__ import annotations

import importlib.util
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hrsph_ref import job
from hrsph_ref.cases import get_case
from hrsph_ref.reference.run import ReferenceParams, run_reference
from tests.slurmcluster import missing

ROOT = Path(__file__).resolve().parents[2]
NO_MPI = None if importlib.util.find_spec("mpi4py_fft") else "mpi4py-fft is not installed"
# the octant at n = 16, 5 steps
OPTIONS = ["--n", "16", "--re", "1600", "--t-end", "0.1", "--dt", "0.02", "--symmetry", "mirror"]


def write_job(out: Path, ranks: int, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hrsph_ref", "job", "reference",
                           "taylor-green-3d", *OPTIONS, *extra, "--ranks", str(ranks), "--out",
                           str(out)], capture_output=True, text=True)


@pytest.mark.skipif((missing() or NO_MPI) is not None, reason=str(missing() or NO_MPI))
def test_reference_job_runs_under_sbatch_to_the_serial_result(slurm, tmp_path):
    r = write_job(tmp_path / "job", 2)
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "job/job.slurm").read_text()
    assert "#SBATCH --ntasks=2" in text and 'mpirun -np "$NTASKS"' in text
    jid = slurm.sbatch(tmp_path / "job/job.slurm", tmp_path / "job")
    slurm.wait(jid, timeout=600)
    log = (tmp_path / "job" / f"slurm-{jid}.out").read_text()
    s = json.loads((tmp_path / "job/run/summary.json").read_text())
    assert s["status"] == "completed", log[-3000:]
    assert "on 2 MPI ranks" in s["solver"] and s["steps"] == 5
    case = get_case("taylor-green-3d")
    ser = run_reference(case, case.params(n=16, re=1600.0, t_end=0.1),
                        ReferenceParams(dt=0.02, symmetry="mirror"), tmp_path / "serial",
                        progress=False)
    a = np.load(tmp_path / "serial/checkpoint.npz")
    b = np.load(tmp_path / "job/run/checkpoint.npz")
    for k in ("history/kinetic_energy", "history/E_k", "history/enstrophy"):
        assert np.abs(b[k] - a[k]).max() <= 1e-12 * np.abs(a[k]).max(), k
    assert s["E_k_end"] == pytest.approx(ser["E_k_end"], rel=1e-12)
    # a resubmitted job continues the finished run (--resume), it does not refuse its --out
    jid = slurm.sbatch(tmp_path / "job/job.slurm", tmp_path / "job")
    slurm.wait(jid, timeout=600)
    again = json.loads((tmp_path / "job/run/summary.json").read_text())
    assert again["status"] == "completed" and again["steps"] == 5


def test_job_header_estimates_from_the_committed_benchmark(tmp_path):
    bench = json.loads((ROOT / "benchmarks/results/reference_scaling.json").read_text())
    for kind, c in bench["cost_s_per_point_log2"].items():
        assert job.COST_S_PER_POINT_LOG2[kind] == pytest.approx(c, rel=0.05), kind
    r = write_job(tmp_path / "j", 4)
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "j/job.slurm").read_text()
    # 5 steps (0.1 / 0.02) at the single-core cost of the 8^3 octant's transforms
    per_step = job.COST_S_PER_POINT_LOG2["mirror"] * 512 * 9
    m = re.search(r"Estimated cost: (\S+) core hours: (\d+) steps", text)
    assert m and int(m[2]) == 5
    assert float(m[1]) == pytest.approx(5 * per_step / 3600, rel=5e-3)
    # without --dt: the initial field's limit, cfl h / sum max|u_i| (Taylor-Green: 2 U)
    case = get_case("taylor-green-3d")
    steps = job.estimated_steps(case, case.params(n=64, t_end=20.0), ReferenceParams(cfl=0.5))
    assert steps == math.ceil(20.0 / (0.5 * 2 * math.pi / 64 / 2.0))
    # a second job into the same directory is refused, the first kept
    again = write_job(tmp_path / "j", 2)
    assert again.returncode == 2 and "exists" in again.stderr
    assert (tmp_path / "j/job.slurm").read_text() == text

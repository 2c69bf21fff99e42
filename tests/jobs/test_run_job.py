"""The particle solver's SLURM job (`python -m hrsph_ref job run`, hrsph_ref/job.py): its
estimate from the committed benchmarks, its refusals, the job directory's rules, and a tiny
run through sbatch on a real single-node Slurm (tests/slurmcluster.py) on 2 ranks, against
the serial run."""

from __future__ import annotations

import importlib.util
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

from hrsph_ref import job, solver
from hrsph_ref.__main__ import main
from hrsph_ref.cases import get_case
from hrsph_ref.geometry import cylinder_triangles, write_stl
from hrsph_ref.interpolation import PARALLEL_MIN_PARTICLES
from hrsph_ref.params import SolverParams
from hrsph_ref.resources import BYTES_PER_PARTICLE
from hrsph_ref.state import State
from tests.hrsph_ref.test_mpi import assert_same_run
from tests.slurmcluster import missing

ROOT = Path(__file__).resolve().parents[2]
NO_MPI = None if importlib.util.find_spec("mpi4py") else "mpi4py is not installed"
# 2-D Taylor-Green at n = 16: 10 steps of the acoustic limit (dt = 0.005)
CASE, CP = "taylor-green-2d", {"n": 16, "t_end": 0.05}
OPTIONS = ["--n", "16", "--t-end", "0.05"]


def write_job(out: Path, *extra: str, ranks: int = 2, case: str = CASE,
              options: list[str] = OPTIONS) -> list[str]:
    return ["job", "run", case, *options, *extra, "--ranks", str(ranks), "--out", str(out)]


@pytest.mark.skipif((missing() or NO_MPI) is not None, reason=str(missing() or NO_MPI))
def test_run_job_runs_under_sbatch_to_the_serial_result(slurm, tmp_path):
    r = subprocess.run([sys.executable, "-m", "hrsph_ref",
                        *write_job(tmp_path / "job")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "job/job.slurm").read_text()
    assert "#SBATCH --ntasks=2" in text and 'mpirun -np "$NTASKS"' in text
    assert "OMPI_ALLOW_RUN_AS_ROOT=1" in text
    jid = slurm.sbatch(tmp_path / "job/job.slurm", tmp_path / "job")
    slurm.wait(jid, timeout=600)
    log = (tmp_path / "job" / f"slurm-{jid}.out").read_text()
    s = json.loads((tmp_path / "job/run/summary.json").read_text())
    assert s["status"] == "completed", log[-3000:]
    assert s["steps"] == 10 == int(re.search(r"(\d+) steps", text)[1])
    case = get_case(CASE)
    solver.run(case, case.params(**CP), SolverParams(), tmp_path / "serial", progress=False)
    assert_same_run(tmp_path / "serial", tmp_path / "job/run")


def test_run_job_estimate_is_the_committed_benchmarks(tmp_path, capsys, monkeypatch):
    bench = json.loads((ROOT / "benchmarks/results/hrsph_throughput.json").read_text())
    for dim, rate in job.PARTICLE_STEPS_PER_CORE_SECOND.items():
        rows = [r for r in bench["rows"] if r["kind"] == "full step" and r["dim"] == dim
                and "numba" in r["what"]]
        per_core = [r["particle_steps_per_second"] / (
            bench["threads"] if r["particles"] >= PARALLEL_MIN_PARTICLES else 1) for r in rows]
        assert rate == pytest.approx(min(per_core), rel=0.01), dim
    assert main(write_job(tmp_path / "j", ranks=3)) == 0
    text = (tmp_path / "j/job.slurm").read_text()
    m = re.search(r"Estimated cost: (\S+) core hours: (\d+) steps \(dt = (\S+), the acoustic "
                  r"limit", text)
    assert m and int(m[2]) == 10 and float(m[3]) == pytest.approx(0.005, rel=1e-3)
    assert float(m[1]) == pytest.approx(10 * 256 / job.PARTICLE_STEPS_PER_CORE_SECOND[2] / 3600,
                                        rel=5e-3)
    # rank 0 the whole set and its slab (6 planes of 16 and 2 x 5 ghosts), the others a slab
    mem = re.search(r"Estimated memory: (\S+) GB on rank 0 .*?, (\S+) GB on each other", text,
                    re.S)
    assert float(mem[1]) == pytest.approx(BYTES_PER_PARTICLE * (256 + 16 * 16) / 1e9, rel=5e-3)
    assert float(mem[2]) == pytest.approx(BYTES_PER_PARTICLE * 16 * 16 / 1e9, rel=5e-3)
    meta = json.loads((tmp_path / "j/job.json").read_text())
    assert meta["tool"] == job.TOOL and meta["steps"] == 10
    assert meta["runs"][3:] == ["run", CASE, *OPTIONS, "--quiet", "--threads", "1", "--out",
                                "run"]
    # the case's options and the solver's reach the run's command line (--body-force for the
    # custom case's force), a file's path made absolute: the job runs in its directory
    write_stl(tmp_path / "body.stl", cylinder_triangles((0.5, 0.5), 0.1, 32))
    monkeypatch.chdir(tmp_path)
    assert main(write_job(tmp_path / "c", "--remesh-every", "2", "--body-force", "0.5,0",
                          "--stl", "body.stl", ranks=1, case="custom",
                          options=["--n", "32", "--t-end", "0.01"])) == 0 or \
        pytest.fail(capsys.readouterr().err)
    args = json.loads((tmp_path / "c/job.json").read_text())["runs"]
    assert args[args.index("--stl") + 1] == str((tmp_path / "body.stl").resolve())
    assert args[args.index("--body-force") + 1] == "0.5,0"
    assert args[args.index("--remesh-every") + 1] == "2"
    # the first step of the run itself (solver.choose_dt), from the limits of a 32^2 grid
    tg = get_case(CASE)
    for re_, binding in ((1.0, "viscous"), (100.0, "acoustic")):
        cp = tg.params(n=64, re=re_)
        phys = tg.physics(cp)
        x, u, m = tg.initial(cp, phys)
        dt, name, _ = solver.choose_dt(State(0.0, 0, x, u, m), phys, SolverParams())
        assert name == binding
        assert job.run_time_step(tg, cp, SolverParams()) == (pytest.approx(dt, rel=1e-9), name)
    capsys.readouterr()


@pytest.mark.parametrize("options,message", [
    (["--ranks", "4"], "4 MPI ranks are too many for n = 16: a slab of 4 planes is thinner "
     "than the 5 ghost planes these numerics need; allowed at most 3 ranks"),
    (["--ranks", "0"], "ranks = 0 is out of range: an integer >= 1"),
    (["--ranks", "2", "--threads", "0"], "threads = 0 is out of range: an integer >= 1"),
    (["--ranks", "2", "--cfl", "2"], "cfl"),
])
def test_run_job_refuses_bad_input_before_writing(tmp_path, capsys, options, message):
    argv = ["job", "run", CASE, *OPTIONS, *options, "--out", str(tmp_path / "j")]
    assert main(argv) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "j").exists()


def test_job_directory_is_replaced_only_with_force_and_only_a_jobs(tmp_path, capsys):
    out = tmp_path / "j"
    assert main(write_job(out)) == 0
    first = (out / "job.slurm").read_text()
    # a second job into it needs --force; the first is kept
    assert main(write_job(out, ranks=3)) == 2
    assert "exists and is not empty" in capsys.readouterr().err
    assert (out / "job.slurm").read_text() == first
    # --force replaces the job, its run (an hrsph_ref run) and its Slurm logs
    case = get_case(CASE)
    solver.run(case, case.params(**CP), SolverParams(), out / "run", progress=False)
    (out / "slurm-7.out").write_text("log")
    assert main(write_job(out, "--force", ranks=3)) == 0
    assert "#SBATCH --ntasks=3" in (out / "job.slurm").read_text()
    assert not (out / "run").exists() and not (out / "slurm-7.out").exists()
    # not a run in the job's run directory: refused, nothing touched
    (out / "run").mkdir()
    (out / "run/notes.txt").write_text("mine")
    assert main(write_job(out, "--force")) == 2
    assert "is not an hrsph_ref run" in capsys.readouterr().err
    assert (out / "run/notes.txt").read_text() == "mine"
    assert "#SBATCH --ntasks=3" in (out / "job.slurm").read_text()
    # a directory the job command did not write: refused with --force too
    other = tmp_path / "other"
    other.mkdir()
    (other / "data.csv").write_text("1,2\n")
    assert main(write_job(other, "--force")) == 2
    assert f"no {job.MARKER} written by `hrsph_ref job`" in capsys.readouterr().err
    assert sorted(p.name for p in other.iterdir()) == ["data.csv"]
    # an hrsph_ref run is not a job directory either
    solver.run(case, case.params(**CP), SolverParams(), tmp_path / "a_run", progress=False)
    assert main(write_job(tmp_path / "a_run", "--force")) == 2
    assert "is an hrsph_ref run, not an hrsph_ref job directory" in capsys.readouterr().err
    assert (tmp_path / "a_run/checkpoint.npz").exists()


def test_reference_job_takes_force_alike(tmp_path, capsys):
    argv = ["job", "reference", "taylor-green-3d", "--n", "16", "--t-end", "0.1", "--dt",
            "0.02", "--ranks", "2", "--out", str(tmp_path / "r")]
    assert main(argv) == 0
    assert main(argv) == 2 and "exists" in capsys.readouterr().err
    assert main([*argv, "--force"]) == 0
    assert json.loads((tmp_path / "r/job.json").read_text())["kind"] == "reference"
    assert math.isfinite(json.loads((tmp_path / "r/job.json").read_text())["core_hours"])

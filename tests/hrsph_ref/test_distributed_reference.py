"""The spectral reference under mpirun (pencil decomposition, hrsph_ref/reference/distributed.py)
against the serial code path: the same 20 steps at n = 32 on 1, 2 and 3 ranks (3 does not
divide 32 nor the octant's 16 or 11 kept modes: uneven pencils), periodic and octant."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hrsph_ref.cases import get_case
from hrsph_ref.reference.run import ReferenceParams, run_reference

MPIRUN = shutil.which("mpirun")
MISSING = ("mpirun is not installed (make test installs openmpi-bin)" if MPIRUN is None
           else "mpi4py-fft is not installed (make test installs it)"
           if importlib.util.find_spec("mpi4py_fft") is None else None)
pytestmark = pytest.mark.skipif(MISSING is not None, reason=str(MISSING))

# Re 1600 to t = 1 at a fixed dt: 20 steps in which the nonlinear term moves energy to new modes
ARGS = ["--n", "32", "--re", "1600", "--t-end", "1.0", "--dt", "0.05"]


def mpi_env() -> dict[str, str]:
    """Open MPI refuses root without these (CI runs as root)."""
    return dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                OMPI_MCA_rmaps_base_oversubscribe="1")


def mpirun_reference(ranks: int, out: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [MPIRUN, "-np", str(ranks), "--oversubscribe", sys.executable, "-m", "hrsph_ref",
           "reference", "taylor-green-3d", *ARGS, *extra, "--quiet", "--threads", "1",
           "--out", str(out)]
    return subprocess.run(cmd, capture_output=True, text=True, env=mpi_env(), timeout=900)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The serial runs (in this process, no MPI): periodic and octant."""
    root = tmp_path_factory.mktemp("serial")
    case = get_case("taylor-green-3d")
    cp = case.params(n=32, re=1600.0, t_end=1.0)
    for sym in ("none", "mirror"):
        s = run_reference(case, cp, ReferenceParams(dt=0.05, symmetry=sym), root / sym,
                          progress=False)
        assert s["status"] == "completed" and s["steps"] == 20
    return root


def assert_same_run(a: Path, b: Path, rel: float = 1e-12) -> None:
    """b's recorded history (full precision, in its checkpoint), state and summary are a's."""
    ca, cb = np.load(a / "checkpoint.npz"), np.load(b / "checkpoint.npz")
    cols = [k for k in ca.files if k.startswith("history/")]
    assert {"history/kinetic_energy", "history/E_k", "history/enstrophy"} <= set(cols)
    assert set(cb.files) == set(ca.files)
    for k in cols + ["dts"]:
        x, y = ca[k], cb[k]
        assert x.shape == y.shape, k
        ok = np.isfinite(x)
        assert np.array_equal(ok, np.isfinite(y)), k
        assert np.abs(y[ok] - x[ok]).max(initial=0.0) <= rel * np.abs(x[ok]).max(initial=0.0), k
    for k in ("uh", "u"):
        assert np.abs(cb[k] - ca[k]).max() <= rel * np.abs(ca[k]).max(), k
    # the flow did change over the 20 steps (not a trivially equal pair)
    ens = ca["history/enstrophy"]
    assert ens[-1] > 1.05 * ens[0]
    ta = np.genfromtxt(a / "timeseries.csv", delimiter=",", names=True)
    tb = np.genfromtxt(b / "timeseries.csv", delimiter=",", names=True)
    assert ta.dtype.names == tb.dtype.names and ta.shape == tb.shape == (21,)
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sb["status"] == "completed" and sb["steps"] == sa["steps"] == 20
    for key in ("t", "E_k_end", "initial_energy_truncated"):
        assert sb[key] == pytest.approx(sa[key], rel=rel, abs=1e-300), key
    # -dE/dt from differences of E: its error is the energies' (rel E) over dt
    dt = float(ca["dts"][0])
    assert sb["dissipation_peak"] == pytest.approx(sa["dissipation_peak"],
                                                   abs=2 * rel * sa["E_k_end"] / dt)
    assert sb["divergence_max_end"] < 1e-13
    assert sb["files"] == sa["files"]


@pytest.mark.parametrize("symmetry", ["none", "mirror"])
@pytest.mark.parametrize("ranks", [1, 2, 3])
def test_mpirun_reference_is_the_serial_run(serial, tmp_path, ranks, symmetry):
    r = mpirun_reference(ranks, tmp_path / "run", "--symmetry", symmetry)
    assert r.returncode == 0, r.stderr[-3000:]
    assert_same_run(serial / symmetry, tmp_path / "run")
    s = json.loads((tmp_path / "run/summary.json").read_text())
    assert f"on {ranks} MPI rank" in s["solver"]
    # only rank 0 wrote: one summary line on stdout
    assert r.stdout.count("(spectral reference): completed") == 1


def test_mpirun_refuses_bad_input_on_every_rank(tmp_path):
    r = mpirun_reference(2, tmp_path / "bad", "--cfl", "2")
    assert r.returncode == 2
    assert "cfl = 2.0 is out of range" in r.stderr
    assert not (tmp_path / "bad").exists()


PENCILS_ON_ONE_RANK = """
import numpy as np
from mpi4py import MPI
from hrsph_ref.reference.distributed import PeriodicPencils
p = PeriodicPencils(MPI.COMM_SELF, 3, 16, 1.0, 0.1)
f = np.random.default_rng(1).standard_normal((16, 16, 16))
fh = p.fft.forward(f, p.fw)
print(p.fft.transposed_bytes(), np.abs(fh - np.fft.rfftn(f)).max() / np.abs(fh).max(),
      np.abs(p.fft.backward(fh, p.bw) - f).max())
"""


def test_pencils_on_one_rank_are_numpys_transforms():
    # On one rank nothing is sent, and the pencil FFT is numpy's rfftn / irfftn. In a process
    # of its own: MPI initialised in the test process would leave Open MPI's singleton
    # environment to every mpirun the later tests start (they then exit 1 with no output).
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", PENCILS_ON_ONE_RANK], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    sent, fwd, back = r.stdout.split()
    assert int(sent) == 0 and float(fwd) < 1e-12 and float(back) < 1e-13


def _parent(pid: int) -> int | None:
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return None


@pytest.mark.slow
def test_sigterm_to_the_ranks_stops_with_a_checkpoint_that_resumes_on_other_rank_counts(
        serial, tmp_path):
    # A 2-rank run stopped by SIGTERM to its ranks (rank 0 writes checkpoint and summary, the
    # others wait for it), resumed on 3 ranks: the serial straight run (the module's 20 steps).
    import signal
    import time

    out = tmp_path / "run"
    # Rank 0 exits (143) only after its files are written, and the others have exited 0 by
    # then; mpirun then still waits about twice odls_base_sigkill_timeout before it returns,
    # with no process left (at 120 s: 4 min of this test for nothing).
    env = dict(mpi_env(), OMPI_MCA_odls_base_sigkill_timeout="1")
    cmd = [MPIRUN, "-np", "2", "--oversubscribe", sys.executable, "-m", "hrsph_ref",
           "reference", "taylor-green-3d", *ARGS, "--threads", "1", "--out", str(out)]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    deadline = time.monotonic() + 600
    # rank 0 marks the run from its start, its handlers set: a signal from then on is the
    # run's (kept through the set-up, raised in the step loop, at its first step at the latest)
    while not (out / "summary.json").exists():
        assert p.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    # SIGTERM to every rank, as Slurm's scancel sends it to every process of the job
    ranks = [int(d.name) for d in Path("/proc").iterdir() if d.name.isdigit()
             and _parent(int(d.name)) == p.pid]
    assert len(ranks) == 2
    for pid in ranks:
        os.kill(pid, signal.SIGTERM)
    _, err = p.communicate(timeout=600)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["reason"] == "interrupted by SIGTERM", err[-3000:]
    assert s["steps"] < 20
    r = mpirun_reference(3, out, "--resume")
    assert r.returncode == 0, r.stderr[-3000:]
    # the straight run's history, state, time series and summary, to 1e-12
    assert_same_run(serial / "none", out)


def test_mpirun_2d_reference_is_the_serial_run(tmp_path):
    # the 2-D cases on pencils too: the double shear layer (nonlinear, its time step from the
    # CFL number, so the steps' dt are the serial run's only if the velocity is) on 3 ranks
    case = get_case("double-shear-layer")
    run_reference(case, case.params(n=32, re=1000.0, t_end=0.3), ReferenceParams(),
                  tmp_path / "serial", progress=False)
    r = subprocess.run([MPIRUN, "-np", "3", "--oversubscribe", sys.executable, "-m", "hrsph_ref",
                        "reference", "double-shear-layer", "--n", "32", "--re", "1000",
                        "--t-end", "0.3", "--quiet", "--threads", "1", "--out",
                        str(tmp_path / "run")], capture_output=True, text=True, env=mpi_env(),
                       timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    a, b = np.load(tmp_path / "serial/checkpoint.npz"), np.load(tmp_path / "run/checkpoint.npz")
    assert a["dts"].shape == b["dts"].shape and len(a["dts"]) > 10
    for k in ("dts", "history/kinetic_energy", "history/enstrophy", "uh"):
        assert np.abs(b[k] - a[k]).max() <= 1e-12 * np.abs(a[k]).max(), k
    assert a["history/enstrophy"][-1] != pytest.approx(a["history/enstrophy"][0], rel=1e-3)

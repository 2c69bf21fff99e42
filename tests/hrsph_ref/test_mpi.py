"""The particle solver under mpirun (slab decomposition, hrsph_ref/parallel) against the serial
code path: 20 steps of the 3-D Taylor-Green vortex at n = 32 on 1, 2 and 3 ranks (3 does not
divide 32: uneven slabs), the 2-D one with particles off the nodes between remeshings, a run
resumed on another rank count, and penalised cases (Poiseuille's wall across the slabs, the
cylinder with the porosity factor, the explicit penalty) on 1, 2 and 3 ranks."""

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

from hrsph_ref import solver
from hrsph_ref.cases import get_case
from hrsph_ref.params import SolverParams

MPIRUN = shutil.which("mpirun")
MISSING = ("mpirun is not installed (make test installs openmpi-bin)" if MPIRUN is None
           else "mpi4py is not installed (make test installs it)"
           if importlib.util.find_spec("mpi4py") is None else None)
pytestmark = pytest.mark.skipif(MISSING is not None, reason=str(MISSING))

# The acoustic step binds: t_end 0.3 is 20 steps at n = 32 in 3-D, 0.05 in 2-D (c = 10).
TG3D = ("taylor-green-3d", {"n": 32, "t_end": 0.3}, {})
# Remeshed every third step: particles start steps off the nodes and move between the ranks.
TG2D = ("taylor-green-2d", {"n": 32, "t_end": 0.05}, {"remesh_every": 3, "kernel": "m6"})


# Penalised, 20 steps at n = 16 (slabs of 6, 5 and 5 planes on 3 ranks): the wall across the
# middle of the split axis (y), the drag summed over the ranks.
POISEUILLE = ("poiseuille", {"n": 16, "start": "parabola", "t_end": 0.1}, {})
# The porosity factor (particle masses change in the step) with particles off the nodes
# between remeshings (the penalty and the mass rate interpolated to them).
CYLINDER = ("cylinder", {"n": 16, "porosity": "on", "t_end": 0.01}, {"remesh_every": 2})
# The penalty inside RK3 (explicit), at a fixed dt below its limit 2.51 eta rho.
EXPLICIT = ("poiseuille", {"n": 16, "penalty_scheme": "explicit", "t_end": 0.008},
            {"dt": 0.0004})
PENALISED = {"poiseuille": POISEUILLE, "cylinder": CYLINDER, "explicit": EXPLICIT}

ERRORS = ("history/linf", "history/l2")


def mpi_env() -> dict[str, str]:
    """Open MPI refuses root without these (CI runs as root)."""
    return dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                OMPI_MCA_rmaps_base_oversubscribe="1")


def _options(params: dict) -> list[str]:
    return [a for k, v in params.items() for a in (f"--{k.replace('_', '-')}", str(v))]


def mpirun(ranks: int, spec: tuple, out: Path, *extra: str) -> subprocess.CompletedProcess:
    name, cp, sp = spec
    cmd = [MPIRUN, "-np", str(ranks), "--oversubscribe", sys.executable, "-m", "hrsph_ref",
           "run", name, *_options(cp), *_options(sp), *extra, "--quiet", "--threads", "1",
           "--out", str(out)]
    return subprocess.run(cmd, capture_output=True, text=True, env=mpi_env(), timeout=900)


def serial_run(spec: tuple, out: Path) -> dict:
    name, cp, sp = spec
    case = get_case(name)
    s = solver.run(case, case.params(**cp), SolverParams(**sp), out, progress=False)
    assert s["status"] == "completed" and s["steps"] == 20
    return s


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    root = tmp_path_factory.mktemp("serial")
    serial_run(TG3D, root / "3d")
    serial_run(TG2D, root / "2d")
    return root


def assert_same_run(a: Path, b: Path, rel: float = 1e-12) -> None:
    """b's recorded history (full precision, in its checkpoint) and final particles are a's."""
    ca, cb = np.load(a / "checkpoint.npz"), np.load(b / "checkpoint.npz")
    history = [k for k in ca.files if k.startswith("history/") and ca[k].dtype.kind == "f"]
    assert "history/kinetic_energy" in history
    assert sorted(ca.files) == sorted(cb.files)
    for k in history:
        x, y = ca[k], cb[k]
        assert np.array_equal(np.isnan(x), np.isnan(y)), k
        ok = ~np.isnan(x)
        if not ok.any():
            continue
        # momentum is round-off about zero (relative to the mass times the velocity scale 1),
        # the 2-D errors are differences of velocities of order 1: relative to that
        # the drag likewise: relative to its largest component (the other is round-off)
        scale = (ca["history/mass"][0] if "momentum" in k else 1.0 if k in ERRORS
                 else max(np.nanmax(np.abs(ca[d])) for d in history if "drag_" in d)
                 if "drag_" in k else np.abs(x[ok]).max())
        assert np.abs(y[ok] - x[ok]).max() <= rel * scale, k
    for k in ("x", "u", "m"):
        assert np.abs(cb[k] - ca[k]).max() <= 1e-10 * np.abs(ca[k]).max(), k
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    assert (sb["status"], sb["steps"], sb["binding_counts"], sb["remeshes"]) == (
        sa["status"], sa["steps"], sa["binding_counts"], sa["remeshes"])
    assert sorted(sb["files"]) == sorted(sa["files"])


@pytest.mark.parametrize("ranks", [1, 2, 3])
def test_3d_energy_history_is_the_serial_one(serial, tmp_path, ranks):
    r = mpirun(ranks, TG3D, tmp_path / "run")
    assert r.returncode == 0, r.stderr
    assert_same_run(serial / "3d", tmp_path / "run")


def test_2d_off_node_particles_move_between_ranks(serial, tmp_path):
    r = mpirun(3, TG2D, tmp_path / "run")
    assert r.returncode == 0, r.stderr
    assert_same_run(serial / "2d", tmp_path / "run")


def test_run_resumes_on_another_rank_count(serial, tmp_path):
    # 3 ranks to half-way, then 2 ranks to the end: the checkpoint is the serial one.
    name, cp, sp = TG2D
    half = (name, {**cp, "t_end": 0.025}, sp)
    r = mpirun(3, half, tmp_path / "run")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["steps"] == 10
    r = mpirun(2, TG2D, tmp_path / "run", "--resume")
    assert r.returncode == 0, r.stderr
    assert_same_run(serial / "2d", tmp_path / "run")


def test_too_many_ranks_are_refused_before_the_run(tmp_path):
    # n = 8 on 2 ranks: slabs of 4 planes, thinner than the 5 ghost planes of M'4 at order 2
    r = mpirun(2, ("taylor-green-2d", {"n": 8, "t_end": 0.01}, {}), tmp_path / "run")
    assert r.returncode == 2
    assert "2 MPI ranks are too many for n = 8" in r.stderr
    assert "allowed at most 1 ranks" in r.stderr
    assert not (tmp_path / "run").exists()


# One step of a rank's slab with the communicator wrapped to count the bytes it sends.
COUNT_SCRIPT = """
import json, sys
import numpy as np
from mpi4py import MPI
from hrsph_ref.cases import get_case
from hrsph_ref.params import SolverParams
from hrsph_ref.parallel import session, step

class Counting:
    def __init__(self, comm):
        self.comm, self.sent = comm, 0
    def Sendrecv(self, sendbuf, **kw):
        self.sent += sendbuf.nbytes
        return self.comm.Sendrecv(sendbuf, **kw)
    def __getattr__(self, name):
        return getattr(self.comm, name)

case = get_case("taylor-green-3d")
phys = case.physics(case.params(n=16))
sp = SolverParams()
comm = Counting(MPI.COMM_WORLD)
slab = session.make_slab(comm, phys, sp)
x, u, m = case.initial(case.params(n=16), phys)
part = session._hand_out(slab, x, u, m, phys.h, True)[slab.rank][1]
step.advance(comm, slab, phys, sp, part, 0.0, 0.01, 0.0, 0, 0.0)
# one line from rank 0: lines printed by several ranks can interleave on mpirun's stdout
rows = MPI.COMM_WORLD.gather({"rank": slab.rank, "sent": comm.sent,
                              "model": slab.step_halo_bytes()})
if slab.rank == 0:
    print(json.dumps(rows))
"""


def test_halo_volume_per_step_is_the_model(tmp_path):
    r = subprocess.run([MPIRUN, "-np", "3", "--oversubscribe", sys.executable, "-c",
                        COUNT_SCRIPT], capture_output=True, text=True, env=mpi_env(),
                       timeout=600)
    assert r.returncode == 0, r.stderr
    rows = json.loads(next(line for line in r.stdout.splitlines() if line.startswith("[")))
    assert sorted(row["rank"] for row in rows) == [0, 1, 2]
    # 16^3 on 3 ranks, M'4 at order 2: 5 ghost planes of 16 x 16 nodes, 4 fields, 7 exchanges
    for row in rows:
        assert row["sent"] == row["model"] == 7 * 2 * 5 * 16 * 16 * 4 * 8


# A run remeshed every third step on 3 ranks with rank 0's scatters and the ranks' particle
# migrations counted: the particles stay on the ranks between steps.
KEPT_SCRIPT = """
import json, tempfile
from mpi4py import MPI
from hrsph_ref import solver
from hrsph_ref.cases import get_case
from hrsph_ref.params import SolverParams
from hrsph_ref.parallel import session

class Counting:
    def __init__(self, comm):
        self.comm, self.calls = comm, {"scatter": 0, "sendrecv": 0}
    def scatter(self, *a, **k):
        self.calls["scatter"] += 1
        return self.comm.scatter(*a, **k)
    def sendrecv(self, *a, **k):
        self.calls["sendrecv"] += 1
        return self.comm.sendrecv(*a, **k)
    def __getattr__(self, name):
        return getattr(self.comm, name)

comm = Counting(MPI.COMM_WORLD)
session._comm = lambda: comm
case = get_case("taylor-green-2d")
cp, sp = case.params(n=32, t_end=0.05), SolverParams(remesh_every=3)
s = None
if MPI.COMM_WORLD.Get_rank() > 0:
    session.serve()
else:
    with tempfile.TemporaryDirectory() as tmp, session.session(case, cp, sp):
        s = solver.run(case, cp, sp, tmp + "/run", progress=False)
rows = MPI.COMM_WORLD.gather(comm.calls)
if s is not None:
    print(json.dumps({"steps": s["steps"], "remeshes": s["remeshes"], "calls": rows}))
"""


def test_particles_stay_on_their_ranks_between_steps():
    r = subprocess.run([MPIRUN, "-np", "3", "--oversubscribe", sys.executable, "-c",
                        KEPT_SCRIPT], capture_output=True, text=True, env=mpi_env(),
                       timeout=600)
    assert r.returncode == 0, r.stderr
    out = json.loads(next(line for line in r.stdout.splitlines() if line.startswith("{")))
    assert out["steps"] == 20 and out["remeshes"] == 6
    # rank 0 handed the particles out once, for the first step's time step; the steps that
    # start off the nodes (20 less the first and the 6 after a remesh: 13) move particles
    # between neighbours, two exchanges each
    assert out["calls"][0]["scatter"] == 1
    assert [c["sendrecv"] for c in out["calls"]] == [2 * 13] * 3


@pytest.fixture(scope="module")
def serial_penalised(tmp_path_factory):
    root = tmp_path_factory.mktemp("serial_penalised")
    for name, spec in PENALISED.items():
        serial_run(spec, root / name)
    return root


@pytest.mark.parametrize("name,ranks", [("poiseuille", 1), ("poiseuille", 2),
                                        ("poiseuille", 3), ("cylinder", 3), ("explicit", 2)])
def test_penalised_history_is_the_serial_one(serial_penalised, tmp_path, name, ranks):
    r = mpirun(ranks, PENALISED[name], tmp_path / "run")
    assert r.returncode == 0, r.stderr
    assert_same_run(serial_penalised / name, tmp_path / "run")
    if name != "explicit":  # (the split scheme's removed momentum: none in RK3)
        drag = np.load(tmp_path / "run/checkpoint.npz")["history/drag_x"]
        assert np.nanmax(np.abs(drag)) > 0.1  # the solid holds the flow back: a drag to compare


# The time step's maxima over 3 ranks' slabs (16^3: 5 ghost planes at order 2, slabs of 6, 5, 5)
# against the serial step_limits on rank 0.
MAXIMA_SCRIPT = """
import json
import numpy as np
from mpi4py import MPI
from hrsph_ref import solver
from hrsph_ref.cases import get_case
from hrsph_ref.params import SolverParams
from hrsph_ref.parallel import session
from hrsph_ref.state import State

comm = MPI.COMM_WORLD
case = get_case("taylor-green-3d")
cp = case.params(n=16)
phys = case.physics(cp)
sp = SolverParams(model="smagorinsky", fd_order=2)
x, u, m = case.initial(cp, phys)
rng = np.random.default_rng(3)
moved = x + rng.uniform(-0.4, 0.4, x.shape) * phys.h  # off the nodes, as between remeshings
rows = []
for xs, since in ((x, 0), (moved, 1)):
    state = State(0.0, 0, xs, u * 1.7, m, since_remesh=since)
    if comm.Get_rank() > 0:
        session.serve()
        continue
    _, _, g_serial = solver.step_limits(state, phys, sp)
    nu_serial = solver.step_limits(state, phys, sp)[0]["viscous"]
    with session.session():
        _, _, g = solver.step_limits(state, phys, sp)
        nu = solver.step_limits(state, phys, sp)[0]["viscous"]
    rows.append([g_serial, g, nu_serial, nu])
if comm.Get_rank() == 0:
    print(json.dumps(rows))
"""


def test_time_step_maxima_over_the_slabs_are_the_serial_ones():
    r = subprocess.run([MPIRUN, "-np", "3", "--oversubscribe", sys.executable, "-c",
                        MAXIMA_SCRIPT], capture_output=True, text=True, env=mpi_env(),
                       timeout=600)
    assert r.returncode == 0, r.stderr
    (on_g_s, on_g, on_nu_s, on_nu), (off_g_s, off_g, off_nu_s, off_nu) = json.loads(
        r.stdout.splitlines()[-1])
    # on the nodes the slab's node values are the serial ones: the maxima are exact
    assert on_g == on_g_s and on_nu == on_nu_s
    assert off_g == pytest.approx(off_g_s, rel=1e-12) and off_g != on_g
    assert off_nu == pytest.approx(off_nu_s, rel=1e-12)


def test_sigterm_to_rank_0_ends_interrupted_and_resumes_on_three_ranks(tmp_path):
    import re
    import signal
    import time

    out = tmp_path / "run"
    name = TG2D[0]
    cmd = [MPIRUN, "-np", "2", "--oversubscribe", sys.executable, "-m", "hrsph_ref", "run",
           name, "--n", "32", "--t-end", "20", "--quiet", "--threads", "1", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=mpi_env())
    try:
        # rank 0 holds the run directory's lock; its summary names it while it runs
        deadline = time.monotonic() + 300
        pid = None
        while pid is None and time.monotonic() < deadline:
            time.sleep(1.0)
            path = out / "summary.json"
            if path.exists() and (out / "checkpoint.npz").exists():
                with open(path) as f:
                    m = re.search(r"\(process (\d+)\)", f.read())
                pid = int(m.group(1)) if m else None
        assert pid is not None, "the run did not start"
        time.sleep(5.0)  # some steps, on an unloaded machine (a stop before any is fine too)
        os.kill(pid, signal.SIGTERM)
        proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["reason"] == "interrupted by SIGTERM"
    assert s["t"] < 20.0
    t_end = s["t"] + 0.0125  # five more steps
    r = mpirun(3, (name, {"n": 32, "t_end": t_end}, {}), out, "--resume")
    assert r.returncode == 0, r.stderr
    serial_out = tmp_path / "serial"
    case = get_case(name)
    solver.run(case, case.params(n=32, t_end=t_end), SolverParams(), serial_out, progress=False)
    assert_same_run(serial_out, out)

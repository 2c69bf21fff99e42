"""The command line: list, run (files and their columns), resume."""

import csv
import json
import math

import numpy as np
import pytest

from hrsph_ref.__main__ import main


def header(path):
    with open(path) as f:
        return next(csv.reader(f))


def test_list_shows_cases_parameters_and_defaults(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for text in ("taylor-green-2d", "taylor-green-3d", "--n", "--re", "--ma", "--t-end",
                 "--model", "dns", "--remesh-every", "--acoustic-cfl", "0.8", "1600.0"):
        assert text in out


def test_run_2d_writes_summary_series_figures_and_checkpoint(tmp_path, capsys):
    out = tmp_path / "tg"
    assert main(["run", "taylor-green-2d", "--n", "16", "--t-end", "0.1", "--out", str(out),
                 "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    for key in ("parameters", "steps", "wall_seconds", "particle_steps_per_second",
                "binding_limit", "linf_max"):
        assert key in s
    assert s["binding_limit"] == "acoustic" and s["steps"] == 20  # dt = 0.8 h / c = 0.005
    assert header(out / "max_velocity.csv") == ["t", "u_max", "u_exact"]
    rows = np.genfromtxt(out / "max_velocity.csv", delimiter=",", skip_header=1)
    assert rows.shape == (21, 3)
    assert rows[-1, 2] == pytest.approx(math.exp(-8 * math.pi**2 / 100 * 0.1), rel=1e-9)
    assert s["linf_max"] == pytest.approx(np.max(np.abs(rows[:, 1] / rows[:, 2] - 1)), rel=1e-6)
    for f in ("timeseries.csv", "max_velocity.png", "vorticity.png", "checkpoint.npz"):
        assert (out / f).stat().st_size > 0
    assert "taylor-green-2d: completed at t = 0.1 after 20 steps" in capsys.readouterr().out


def test_run_3d_writes_energy_csv(tmp_path):
    out = tmp_path / "tg3"
    assert main(["run", "taylor-green-3d", "--n", "8", "--t-end", "0.2", "--out", str(out),
                 "--quiet"]) == 0
    assert header(out / "energy.csv") == ["t", "E_k", "dissipation", "enstrophy"]
    e = np.genfromtxt(out / "energy.csv", delimiter=",", names=True)
    # dissipation = -dE_k/dt of the recorded series (second-order differences)
    np.testing.assert_allclose(e["dissipation"][1:-1],
                               -np.gradient(e["E_k"], e["t"])[1:-1], rtol=1e-6)


def test_resume_continues_where_the_checkpoint_left_off(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    common = ["run", "taylor-green-2d", "--n", "16", "--quiet"]
    assert main(common + ["--t-end", "0.1", "--out", str(b)]) == 0
    assert main(common + ["--t-end", "0.05", "--out", str(a)]) == 0
    assert main(["run", "taylor-green-2d", "--resume", "--t-end", "0.1", "--out", str(a),
                 "--quiet"]) == 0
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    assert sa["steps"] == sb["steps"] == 20 and sa["t"] == pytest.approx(0.1)
    ua, ub = (np.load(d / "checkpoint.npz")["u"] for d in (a, b))
    # 0.05 is a whole number of steps (dt = 0.005): the resumed run is the same run.
    np.testing.assert_allclose(ua, ub, rtol=0, atol=1e-14)
    ts = np.genfromtxt(a / "max_velocity.csv", delimiter=",", skip_header=1)[:, 0]
    assert len(ts) == 21 and np.all(np.diff(ts) > 0)


def test_resume_refuses_changed_physics(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "taylor-green-2d", "--n", "16", "--t-end", "0.02", "--out", str(out),
                 "--quiet"]) == 0
    assert main(["run", "taylor-green-2d", "--resume", "--re", "50", "--out", str(out),
                 "--quiet"]) == 2
    assert "resume: parameter re = 50.0 differs from the checkpoint's 100.0" in \
        capsys.readouterr().err


def test_resume_without_checkpoint_is_refused(tmp_path, capsys):
    assert main(["run", "taylor-green-2d", "--resume", "--out", str(tmp_path / "none")]) == 2
    assert "resume: there is no checkpoint" in capsys.readouterr().err


def test_sigterm_stops_a_run_with_its_checkpoint_and_the_same_command_resumes(tmp_path):
    # kill -TERM (a time limit, the end of a session) must not lose the run: the process
    # stops as on Ctrl-C, with an "interrupted" summary and a checkpoint at its last step.
    import os
    import re
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "hrsph_ref", "run", "taylor-green-2d", "--n", "64",
           "--t-end", "50", "--out", str(out)]
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
    seen = b""
    deadline = time.monotonic() + 300
    # the progress bar past t = 0 (a fresh clone compiles the kernels in the first step)
    while not re.search(rb"t=(?!0/)[0-9.e+-]+/", seen) and time.monotonic() < deadline:
        chunk = os.read(p.stderr.fileno(), 256)
        assert chunk, f"the run ended before its first step: {seen.decode()[-500:]}"
        seen += chunk
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted", err.decode()[-500:]
    assert 0 < s["t"] < 50 and s["steps"] > 0
    ckpt = np.load(out / "checkpoint.npz")
    assert json.loads(str(ckpt["__meta__"]))["step"] == s["steps"]  # not an older one
    # the same command resumes it (to a nearer end, to keep the test short)
    assert main(["run", "taylor-green-2d", "--resume", "--t-end", str(s["t"] + 0.05),
                 "--out", str(out), "--quiet"]) == 0
    done = json.loads((out / "summary.json").read_text())
    assert done["status"] == "completed" and done["steps"] == s["steps"] + 40  # dt 0.00125
    assert done["t"] == pytest.approx(s["t"] + 0.05, rel=1e-12)

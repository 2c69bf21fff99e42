"""Faults injected into real runs (`python -m hrsph_ref` in a process of its own): SIGTERM,
SIGINT, two SIGTERMs 50 ms apart, SIGKILL, a second run into the same --out, a full disk.
Each checks the exit code, the summary, the checkpoint, and that --resume continues."""

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hrsph_ref import output, rundir

ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}
# dt = 0.8 h / c = 0.0025 at n = 32; t_end far away: the run is stopped long before it
RUN = ["run", "taylor-green-2d", "--n", "32", "--t-end", "50", "--checkpoint-every", "0.05"]
# 2000 steps of a fixed dt: long enough to be stopped, short enough to be resumed to the end
REF = ["reference", "taylor-green-2d", "--n", "16", "--dt", "0.002", "--t-end", "4",
       "--record-every", "20"]


def start(args: list[str], out: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "hrsph_ref", *args, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV)


def wait_for_steps(p: subprocess.Popen, out: Path, timeout: float = 300.0) -> int:
    """Until the run's checkpoint is past step 0 (numba compiles the kernels in the first
    step of a new process: the signal must come after, inside the step loop)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert p.poll() is None, f"the run ended early: {p.communicate()[1].decode()[-800:]}"
        with contextlib.suppress(OSError, ValueError):
            step = output.load_meta(out / output.CHECKPOINT)["step"]
            if step > 0:
                return step
        time.sleep(0.1)
    p.kill()
    raise AssertionError("no step in time")


def finish(p: subprocess.Popen) -> tuple[int, str]:
    _, err = p.communicate(timeout=120)
    return p.returncode, err.decode()


def summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def resume(out: Path, t_end: float, command: str = "run") -> subprocess.CompletedProcess:
    case = ["taylor-green-2d", "--t-end", str(t_end), "--quiet"] if command == "run" else \
        REF[1:]  # a reference resumes with the same options; its bar shows where it starts
    return subprocess.run([sys.executable, "-m", "hrsph_ref", command, *case, "--resume",
                           "--out", str(out)], capture_output=True, text=True, env=ENV,
                          timeout=600)


def check_stopped(out: Path, code: int, err: str, sig: signal.Signals) -> dict:
    assert code == 128 + sig, err[-800:]
    assert "Traceback" not in err
    assert f"interrupted by {sig.name} at t = " in err and "--resume" in err
    s = summary(out)
    assert s["tool"] == "hrsph_ref" and s["status"] == "interrupted"
    assert s["reason"] == f"interrupted by {sig.name}"
    assert s["steps"] > 0 and 0 < s["t"] < s["t_end"]
    meta = output.load_meta(out / output.CHECKPOINT)
    assert meta["step"] == s["steps"] and meta["t"] == s["t"]  # the last step, not older
    assert not list(out.glob("*.tmp")) and not rundir.lock_path(out).exists()
    return s


@pytest.mark.parametrize("sig, repeat", [(signal.SIGTERM, 1), (signal.SIGINT, 1),
                                         (signal.SIGTERM, 2)])
def test_a_signal_mid_run_exits_128_plus_it_with_checkpoint_summary_and_resume(
        tmp_path, sig, repeat):
    out = tmp_path / "run"
    p = start(RUN, out)
    wait_for_steps(p, out)
    for i in range(repeat):
        if i:
            time.sleep(0.05)
        p.send_signal(sig)
    code, err = finish(p)
    s = check_stopped(out, code, err, sig)
    if repeat > 1:
        assert "already stopping" in err
    # --resume continues: 20 more steps of dt 0.0025 from where it stopped
    r = resume(out, s["t"] + 0.05)
    assert r.returncode == 0, r.stderr[-800:]
    done = summary(out)
    assert done["status"] == "completed" and done["steps"] == s["steps"] + 20


def test_the_reference_stops_on_sigterm_twice_and_resumes(tmp_path):
    out = tmp_path / "ref"
    p = start(REF, out)
    seen = b""
    while b"t=0/4" not in seen:  # the bar, drawn as the step loop begins
        chunk = os.read(p.stderr.fileno(), 256)
        assert chunk, "the reference ended before its first step"
        seen += chunk
    time.sleep(1.0)
    p.send_signal(signal.SIGTERM)
    time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    code, err = finish(p)
    s = check_stopped(out, code, err, signal.SIGTERM)
    r = resume(out, 4.0, command="reference")
    assert r.returncode == 0, r.stderr[-800:]
    assert f"t={s['t']:.4g}/4" in r.stderr  # continued from the checkpoint, not from 0
    done = summary(out)
    assert done["status"] == "completed" and done["steps"] == 2000
    assert done["t"] == pytest.approx(4.0, rel=1e-12)


def test_sigkill_leaves_a_running_summary_and_a_stale_lock_that_resume_takes_over(tmp_path):
    out = tmp_path / "run"
    p = start(RUN, out)
    wait_for_steps(p, out)
    p.kill()
    p.communicate(timeout=60)
    s = summary(out)  # the marker written at the start: still an hrsph_ref run
    assert s["tool"] == "hrsph_ref" and s["status"] == "running"
    assert f"process {p.pid}" in s["reason"]
    lock = rundir.lock_path(out)
    assert json.loads(lock.read_text())["pid"] == p.pid  # left by the killed process
    meta = output.load_meta(out / output.CHECKPOINT)
    r = resume(out, meta["t"] + 0.05)
    assert r.returncode == 0, r.stderr[-800:]
    assert f"the lock {lock} of process {p.pid}" in r.stderr and "taken over" in r.stderr
    done = summary(out)
    assert done["status"] == "completed" and done["steps"] == meta["step"] + 20
    assert not lock.exists()


def test_a_second_run_into_the_same_out_is_refused_while_the_first_lives(tmp_path, capsys):
    from hrsph_ref.__main__ import main

    out = tmp_path / "run"
    first = start(RUN, out)
    wait_for_steps(first, out)
    # the second run in this process (the lock is the first process's, held across
    # processes): refused before its set-up, so no interpreter start and import per attempt
    for extra in ([], ["--force"], ["--resume"]):
        code = main(["run", "taylor-green-2d", "--n", "32", "--t-end", "50", "--quiet",
                     *extra, "--out", str(out)])
        err = capsys.readouterr().err
        assert code == 2, (extra, err[-800:])
        assert f"is being written by process {first.pid}" in err, extra
        assert summary(out)["status"] == "running"  # the first run's own marker, untouched
    assert first.poll() is None  # the first run went on
    first.send_signal(signal.SIGTERM)
    code, err = finish(first)
    check_stopped(out, code, err, signal.SIGTERM)


@contextlib.contextmanager
def small_disk(path: Path, size: str):
    path.mkdir()
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                           capture_output=True, text=True)
    except FileNotFoundError:
        pytest.skip("no mount command here")
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root): {r.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def fill(path: Path) -> Path:
    """Write path until the disk is full."""
    with open(path, "wb") as f:
        with contextlib.suppress(OSError):
            while True:
                f.write(b"\0" * 65536)
                f.flush()
    return path


def test_a_full_disk_fails_the_run_and_keeps_the_last_good_checkpoint(tmp_path):
    with small_disk(tmp_path / "disk", "8m") as disk:
        out = disk / "run"
        p = start(RUN, out)
        step = wait_for_steps(p, out)
        filler = fill(disk / "filler")
        code, err = finish(p)
        assert code == 1, err[-800:]
        assert "Traceback" not in err and "No space left on device" in err
        assert str(out) in err  # the file that could not be written
        meta = output.load_meta(out / output.CHECKPOINT)  # the last good one, whole
        assert meta["step"] >= step
        assert not list(out.glob("*.tmp"))
        # a new run cannot start on the full disk either: refused with the file, exit 1
        r = subprocess.run([sys.executable, "-m", "hrsph_ref", *RUN[:5], "0.01", "--quiet",
                            "--out", str(disk / "other")], capture_output=True, text=True,
                           env=ENV, timeout=300)
        assert r.returncode == 1 and "No space left on device" in r.stderr, r.stderr[-800:]
        assert output.load_meta(out / output.CHECKPOINT) == meta  # untouched by it
        filler.unlink()  # space again: the run continues from that checkpoint
        r = resume(out, meta["t"] + 0.05)
        assert r.returncode == 0, r.stderr[-800:]
        done = summary(out)
        assert done["status"] == "completed" and done["steps"] == meta["step"] + 20


# A benchmark script's own run loop, on a small run in a temporary directory, under the exit
# handling its __main__ uses (process.main_exit).
BENCH = """
import importlib.util, sys
from pathlib import Path
from hrsph_ref import process
spec = importlib.util.spec_from_file_location("bench", {script!r})
bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench)
tmp = Path({tmp!r})
{body}
"""
ROOT = Path(__file__).resolve().parents[2]


def start_bench(script: str, tmp: Path, body: str) -> subprocess.Popen:
    code = BENCH.format(script=str(ROOT / "benchmarks" / script), tmp=str(tmp), body=body)
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=ENV)


def test_hardcases_benchmark_exits_143_on_two_sigterms_with_the_runs_checkpoint(tmp_path):
    body = """bench.RUNS = tmp
sys.exit(process.main_exit(lambda: bench._run(
    "tg", "taylor-green-2d", {"n": 32, "t_end": 50.0}, "sph", {"checkpoint_every": 0.05})))"""
    out = tmp_path / "tg"
    p = start_bench("hrsph_hardcases.py", tmp_path, body)
    wait_for_steps(p, out)
    p.send_signal(signal.SIGTERM)
    time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    code, err = finish(p)
    assert code == 143 and "Traceback" not in err, err[-800:]
    s = summary(out)
    assert s["status"] == "interrupted" and s["reason"] == "interrupted by SIGTERM"
    assert output.load_meta(out / output.CHECKPOINT)["step"] == s["steps"] > 0
    # the same command resumes it (can_resume: an interrupted run of the same parameters)
    assert output.can_resume(out, s["parameters"])


def test_penalisation_benchmark_exits_130_on_sigint_keeping_the_checkpoint(tmp_path):
    body = """bench.RESULTS = tmp
from hrsph_ref.params import SolverParams
bench.SolverParams = lambda: SolverParams(checkpoint_every=0.05)  # a checkpoint to wait for
bench._plan = lambda quick: {"poiseuille": [("p", "poiseuille", {"n": 16, "t_end": 50.0})]}
sys.exit(process.main_exit(lambda: bench.run_sections(["poiseuille"], True)))"""
    out_dir = tmp_path / "hrsph_penal_quick"
    out = out_dir / "hrsph_penal_runs" / "p"
    p = start_bench("hrsph_penalisation.py", tmp_path, body)
    wait_for_steps(p, out)
    p.send_signal(signal.SIGINT)
    code, err = finish(p)
    assert code == 130 and "Traceback" not in err, err[-800:]
    s = summary(out)
    assert s["status"] == "interrupted" and s["reason"] == "interrupted by SIGINT"
    # not a result: no row stored, and the state kept for the same command to resume
    assert not (out_dir / "hrsph_penal_results.json").exists()
    assert output.load_meta(out / output.CHECKPOINT)["step"] == s["steps"] > 0


def test_main_exit_codes():
    from hrsph_ref import process

    def stopped():
        raise process.Interrupted(signal.SIGTERM)

    def refused():
        raise ValueError("n = 4 is out of range")

    assert process.main_exit(lambda: None) == 0
    assert process.main_exit(lambda: 3) == 3
    assert process.main_exit(stopped) == 143
    assert process.main_exit(refused) == 2
    with pytest.raises(process.Interrupted) as e:
        process.stop_if_interrupted({"status": "interrupted"})
    assert e.value.signum == signal.SIGINT  # no signal came: Ctrl-C's
    assert process.stop_if_interrupted({"status": "completed"}) == {"status": "completed"}

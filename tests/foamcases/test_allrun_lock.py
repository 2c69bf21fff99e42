"""Allrun (and job.slurm, which runs it) and `foamcases run` share one lock per case."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest

from foamcases.dictionaries import write_case
from foamcases.lock import LockError, case_lock
from foamcases.spec import CaseSpec


def test_allrun_refuses_a_case_the_runner_holds_and_the_runner_one_allrun_holds(tmp_path):
    case = write_case(CaseSpec(mesh="tiny", T_1=0.0, T_2=0.3, write_interval_T=0.1),
                      tmp_path / "c")
    with case_lock(case, log_fn=lambda s: None):
        r = subprocess.run(["sh", "./Allrun"], cwd=case, capture_output=True, text=True)
    assert r.returncode == 2
    assert "is being run by another process" in r.stderr and ".foamcases.lock" in r.stderr
    assert not (case / "log.blockMesh").exists()  # refused before its first step
    # Allrun holding the lock (a shell that has taken it and waits) refuses the runner.
    holder = subprocess.Popen(["sh", "-c", "exec 9>>.foamcases.lock; flock -n 9 && "
                               "echo held && sleep 30"], cwd=case, stdout=subprocess.PIPE,
                              text=True, start_new_session=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(LockError, match="is being run"), case_lock(case):
            pass
    finally:
        os.killpg(holder.pid, signal.SIGKILL)  # the shell and its sleep, which shares fd 9
        holder.wait()
    # free again once the group is gone (the sleep may outlive the shell by a moment)
    for _ in range(100):
        try:
            with case_lock(case, log_fn=lambda s: None):
                break
        except LockError:
            time.sleep(0.05)
    else:
        pytest.fail("the lock stayed held after its holder was killed")

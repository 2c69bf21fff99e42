"""The flock lock every writer of the project shares (outdirs.lock), and the kept signal of
interrupts.deferred(raise_at_end=False)."""

import json
import os
import signal
import subprocess

import pytest

from outdirs import interrupts, lock


def _busy(who):
    return lock.LockError(f"held by {lock.describe(who, 'nobody named')}")


def test_a_held_lock_refuses_and_names_its_holder(tmp_path):
    path = tmp_path / "x.lock"
    with lock.held(path, _busy, print) as p:
        assert p == path and json.loads(path.read_text())["pid"] == os.getpid()
        assert lock.holder(path)["pid"] == os.getpid()
        with pytest.raises(lock.LockError, match=f"held by process {os.getpid()} on "):
            with lock.held(path, _busy, print):
                pass
    assert not path.exists() and lock.holder(path) is None  # removed on release


def test_a_kept_file_is_emptied_and_an_empty_lock_names_nobody(tmp_path):
    path = tmp_path / "x.lock"
    with lock.held(path, _busy, print, remove=False, record={"start_time": 7}):
        assert json.loads(path.read_text())["start_time"] == 7
    assert path.read_text() == ""
    # a shell that holds it with flock(1) and writes nothing
    sh = subprocess.Popen(["sh", "-c", f"exec 9>>{path}; flock -n 9 && echo held && sleep 30"],
                          stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        assert sh.stdout.readline().strip() == "held"
        assert lock.holder(path) == {}
        with pytest.raises(lock.LockError, match="held by nobody named"):
            with lock.held(path, _busy, print, remove=False):
                pass
    finally:
        os.killpg(sh.pid, signal.SIGKILL)
        sh.wait()


def test_a_stale_lock_is_taken_over_and_a_check_refuses_before_anything_is_said(tmp_path):
    path = tmp_path / "x.lock"
    path.write_text(json.dumps({"pid": 999999999, "host": "h", "command": "old",
                                "started": "then"}))
    said = []

    def refuse():
        raise lock.LockError("in use")

    with pytest.raises(lock.LockError, match="in use"):
        with lock.held(path, _busy, said.append, remove=False, check=refuse):
            pass
    assert said == [] and path.read_text() == ""
    path.write_text("{not json")
    with lock.held(path, _busy, said.append):
        pass
    assert said == [f"the lock {path} of process ? on ? (an unreadable lock file, since ?) is "
                    "stale (that process is gone): taken over"]


def test_a_signal_kept_past_a_deferred_block_waits_for_the_next_interruptible():
    reached = []
    with pytest.raises(interrupts.Interrupted), interrupts.handling():
        with interrupts.deferred(raise_at_end=False):
            os.kill(os.getpid(), signal.SIGTERM)
        reached.append("after the block")  # kept: the summary can still be written
        assert interrupts.exit_code(0) == 143
        with interrupts.interruptible():
            reached.append("never")
    assert reached == ["after the block"]

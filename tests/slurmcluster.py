"""A private single-node Slurm for the tests: munged, slurmctld and slurmd started as root with
every file (slurm.conf, munge key, sockets, spool, logs) in one temporary directory, and stopped
by their PIDs. Debian's slurm-wlm and munge; the machine's own Slurm, if any, is not touched."""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

DAEMONS = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo")


def missing() -> str | None:
    """Why a private Slurm cannot run here, or None."""
    if os.geteuid() != 0:
        return "the Slurm test starts its daemons as root"
    gone = [d for d in DAEMONS if shutil.which(d) is None
            and not Path("/usr/sbin", d).exists()]
    return f"not installed: {', '.join(gone)} (make test installs slurm-wlm and munge)" \
        if gone else None


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:  # all bound at once: distinct ports
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


@dataclass
class Slurm:
    root: Path
    env: dict[str, str]

    def run(self, *args: str, **kw) -> subprocess.CompletedProcess:
        return subprocess.run(list(args), env=self.env, capture_output=True, text=True,
                              check=False, **kw)

    def sbatch(self, script: Path, cwd: Path, *extra: str) -> int:
        r = self.run("sbatch", "--parsable", "--export=ALL", *extra, str(script), cwd=cwd)
        assert r.returncode == 0, f"sbatch failed: {r.stderr}"
        return int(r.stdout.strip().split(";")[0])

    def wait(self, job: int, timeout: float) -> None:
        """Until the job has left the queue."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            r = self.run("squeue", "-h", "-j", str(job))
            if r.returncode == 0 and not r.stdout.strip():
                return
            if r.returncode != 0 and "Invalid job id" in r.stderr:
                return
            time.sleep(1.0)
        raise TimeoutError(f"job {job} still queued or running after {timeout:g} s; "
                           f"logs in {self.root / 'log'}")


def _conf(root: Path, host: str, cpus: int, sock: Path) -> str:
    ctld, slurmd = _free_ports(2)
    return "\n".join([
        "ClusterName=enginetest",
        # the loopback address: the host name need not resolve inside a container
        f"SlurmctldHost={host}(127.0.0.1)",
        f"SlurmctldPort={ctld}",
        f"SlurmdPort={slurmd}",
        "AuthType=auth/munge",
        "CredType=cred/munge",
        f"AuthInfo=socket={sock}",
        "ProctrackType=proctrack/linuxproc",
        "TaskPlugin=task/none",
        "ReturnToService=2",
        f"SlurmctldPidFile={root}/slurmctld.pid",
        f"SlurmdPidFile={root}/slurmd.pid",
        f"SlurmdSpoolDir={root}/spool/slurmd",
        f"StateSaveLocation={root}/spool/slurmctld",
        "SlurmUser=root",
        "SlurmdUser=root",
        "SchedulerType=sched/backfill",
        "SelectType=select/cons_tres",
        "SelectTypeParameters=CR_Core",
        "JobAcctGatherType=jobacct_gather/none",
        "MpiDefault=none",
        f"SlurmctldLogFile={root}/log/slurmctld.log",
        f"SlurmdLogFile={root}/log/slurmd.log",
        f"NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN",
        f"PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP",
        "",
    ])


def _stop(pidfile: Path) -> None:
    with contextlib.suppress(OSError, ValueError):
        pid = int(pidfile.read_text().split()[0])
        os.kill(pid, signal.SIGTERM)
        for _ in range(50):
            os.kill(pid, 0)
            time.sleep(0.1)
        os.kill(pid, signal.SIGKILL)


@contextlib.contextmanager
def private_slurm(root: Path) -> Iterator[Slurm]:
    root.mkdir(parents=True, exist_ok=True)
    for d in ("spool/slurmd", "spool/slurmctld", "log", "munge"):
        (root / d).mkdir(parents=True, exist_ok=True)
    host = socket.gethostname().split(".")[0]
    key, sock = root / "munge" / "munge.key", root / "munge" / "munge.sock"
    key.write_bytes(secrets.token_bytes(1024))
    key.chmod(0o400)
    (root / "munge").chmod(0o700)
    conf = root / "slurm.conf"
    conf.write_text(_conf(root, host, os.cpu_count() or 1, sock))
    env = dict(os.environ, SLURM_CONF=str(conf))
    munged = shutil.which("munged") or "/usr/sbin/munged"
    pids = [root / "munge" / "munged.pid", root / "slurmctld.pid", root / "slurmd.pid"]
    try:
        subprocess.run([munged, "--force", f"--key-file={key}", f"--socket={sock}",
                        f"--pid-file={pids[0]}", f"--log-file={root / 'log' / 'munged.log'}",
                        f"--seed-file={root / 'munge' / 'munged.seed'}"],
                       env=env, check=True, capture_output=True)
        for daemon in ("slurmctld", "slurmd"):
            exe = shutil.which(daemon) or f"/usr/sbin/{daemon}"
            subprocess.run([exe], env=env, check=True, capture_output=True)
        slurm = Slurm(root, env)
        end = time.monotonic() + 30
        while time.monotonic() < end:
            r = slurm.run("sinfo", "-h", "-o", "%t")
            if r.returncode == 0 and r.stdout.strip() in ("idle", "mix", "alloc"):
                break
            time.sleep(0.5)
        else:
            raise RuntimeError(f"the private Slurm did not come up; logs in {root / 'log'}")
        yield slurm
    finally:
        for p in reversed(pids):
            _stop(p)

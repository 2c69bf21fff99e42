"""One private single-node Slurm (tests/slurmcluster.py) for every job test of the session:
starting and stopping one costs about 5 s, and a test's jobs are waited for before it ends."""

from __future__ import annotations

import pytest

from tests.slurmcluster import private_slurm


@pytest.fixture(scope="session")
def slurm(tmp_path_factory):
    with private_slurm(tmp_path_factory.mktemp("slurm")) as s:
        yield s

"""Generated SLURM scripts, run by a real single-node Slurm (Debian's slurm-wlm with munge,
started privately by the test in a temporary directory; root only)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from foamcases.dictionaries import write_case
from foamcases.spec import CaseSpec
from tests.slurmcluster import missing

pytestmark = [pytest.mark.openfoam,
              pytest.mark.skipif(missing() is not None, reason=str(missing()))]


def test_foamcases_job_runs_to_its_end_time_under_sbatch(slurm, tmp_path):
    # 2 ranks through mpirun inside the allocation; 0.1 T of the tiny mesh (about 140 steps).
    spec = CaseSpec(mesh="tiny", model="OEM", np=2, T_1=0.05, T_2=0.1, write_interval_T=0.05)
    case = write_case(spec, tmp_path / "case")
    script = (case / "job.slurm").read_text()
    assert "#SBATCH --ntasks=2" in script
    job = slurm.sbatch(case / "job.slurm", case)
    slurm.wait(job, timeout=600)
    out = (case / f"slurm-{job}.out").read_text()
    log = (case / "log.pisoFoam").read_text()
    assert re.search(r"^End$", log, re.M) and "Finalising parallel run" in log, out[-2000:]
    # mpirun started both ranks (the decomposition's), not one serial solver
    assert re.search(r"nProcs\s*:\s*2", log)
    times = sorted((float(p.name), p) for p in case.iterdir()
                   if re.fullmatch(r"[0-9.e+-]+", p.name) and p.name != "0")
    # the last write is endTime to within half a step (a fixed step ends there)
    assert abs(times[-1][0] - spec.end_time) < 0.5 * spec.dt_initial, times
    # the reconstructed fields are finite, and the run conserved mass: inlet = outlet flux
    u = (times[-1][1] / "U").read_text()
    assert "nan" not in u.lower()
    inflow = np.loadtxt(case / "postProcessing/inletFlux/0/surfaceFieldValue.dat")[-1, 1]
    outflow = np.loadtxt(case / "postProcessing/outletFlux/0/surfaceFieldValue.dat")[-1, 1]
    assert abs(inflow) == pytest.approx(math.pi * spec.R**2 * spec.V_b, rel=5e-3)
    assert abs(outflow) == pytest.approx(abs(inflow), rel=5e-3)


def test_job_refuses_a_task_count_other_than_the_decomposition(slurm, tmp_path):
    spec = CaseSpec(mesh="tiny", model="OEM", np=2, T_1=0.05, T_2=0.1, write_interval_T=0.05)
    case = write_case(spec, tmp_path / "case")
    job = slurm.sbatch(case / "job.slurm", case, "--ntasks=1")
    slurm.wait(job, timeout=120)
    out = (case / f"slurm-{job}.out").read_text()
    assert "decomposed for 2 ranks, the job has 1 tasks" in out
    assert not (case / "log.pisoFoam").exists()

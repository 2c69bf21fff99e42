#!/bin/bash
# Cluster job for @{case_name} (@{cells} cells, @{np} MPI ranks).
# Estimated cost: @{core_hours} core hours (from the measured per-cell-step cost in
# benchmarks/foamcases_cost.md; @{steps} steps). Adjust partition and modules to your site.
#SBATCH --job-name=@{case_name}
#SBATCH --ntasks=@{np}
#SBATCH --time=@{wall_limit}
#SBATCH --output=slurm-%j.out
#
# The steps are Allrun's. Its ranks start with mpirun by default, which works with any Open MPI
# inside an allocation (Debian's Open MPI has no Slurm PMI support, so srun cannot start them).
# Where the site's MPI has PMIx: sbatch --export=ALL,LAUNCHER=srun job.slurm

# module load openfoam/v1912   # or source your OpenFOAM v1912 bashrc
export WM_PROJECT_DIR="${WM_PROJECT_DIR:-/usr/share/openfoam}"
export LAUNCHER="${LAUNCHER:-mpirun}"
if [ -n "${SLURM_NTASKS:-}" ] && [ "$SLURM_NTASKS" != @{np} ]; then
    echo "the case is decomposed for @{np} ranks, the job has $SLURM_NTASKS tasks" >&2
    exit 2
fi
cd "${SLURM_SUBMIT_DIR:-${0%/*}}" || exit 1
exec ./Allrun

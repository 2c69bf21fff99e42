#!/bin/bash
# Cluster job for @{case_name} (@{cells} cells, @{np} MPI ranks).
# Estimated cost: @{core_hours} core hours (from the measured per-cell-step cost in
# benchmarks/foamcases_cost.md; @{steps} steps). Adjust partition and modules to your site.
#SBATCH --job-name=@{case_name}
#SBATCH --ntasks=@{np}
#SBATCH --time=@{wall_limit}
#SBATCH --output=slurm-%j.out

# module load openfoam/v1912   # or source your OpenFOAM v1912 bashrc
export WM_PROJECT_DIR="${WM_PROJECT_DIR:-/usr/share/openfoam}"
cd "$SLURM_SUBMIT_DIR" || exit 1
[ -f constant/polyMesh/faces ] || blockMesh > log.blockMesh 2>&1 || exit 1
checkMesh > log.checkMesh 2>&1 || exit 1
[ -d processor0 ] || decomposePar > log.decomposePar 2>&1 || exit 1
srun pisoFoam -parallel > log.pisoFoam 2>&1 || exit 1
reconstructPar -newTimes > log.reconstructPar 2>&1

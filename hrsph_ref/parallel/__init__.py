"""hrSPH on MPI ranks: a slab decomposition of the periodic mesh along its last axis.

decomposition.py holds the slabs, the ghost width and the halo exchanges; step.py one time
step of a rank's slab, penalised cases' included (each rank holds the solids on its extended
slab); session.py the driver under ``mpirun`` (rank 0 runs the serial run loop, every rank
does its slab's share of each step). docs/cluster.md describes the whole.
"""

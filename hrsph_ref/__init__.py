"""Hybrid remeshed SPH: a NumPy reference implementation with numba hot paths."""

"""Pseudo-spectral incompressible Navier-Stokes reference for periodic boxes (2-D and 3-D).

Independent of the hrSPH numerics: Fourier-Galerkin in space (NumPy FFT, 2/3-rule
dealiasing), integrating-factor RK4 in time. ``spectral.py`` holds the numerics as functions
on arrays, ``run.py`` runs a hrSPH case with it and writes the same files as ``run``.
"""

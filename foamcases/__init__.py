"""Generate, build and run pisoFoam LES cases of the swirling flow in a model engine cylinder."""

__version__ = "0.1.0"

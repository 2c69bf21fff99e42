"""The particles between two steps (State) and the error that ends a run (Instability).

A module of its own so that the step (solver), the penalty (penalisation) and the ranks'
slabs (parallel) share them without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class Instability(RuntimeError):
    """The run cannot go on; ``reason`` says why, in words for the user."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass
class State:
    t: float
    step: int
    x: Array  # (d, N) positions
    u: Array  # (d, N) velocities
    m: Array  # (N,) masses
    strain: float = 0.0  # sum of dt |grad u| since the last remesh
    since_remesh: int = 0  # steps since the last remesh; 0: the particles sit on the nodes

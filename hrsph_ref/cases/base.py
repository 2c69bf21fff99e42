"""What a case provides to the solver: parameters, initial particles, measures and outputs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..params import Physics

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Snapshot:
    """The particles after a step, with the mesh velocity and density when they sit on nodes."""

    t: float
    x: Array  # (d, N)
    u: Array  # (d, N)
    m: Array  # (N,)
    u_mesh: Array  # (d, *shape)
    rho_mesh: Array  # (*shape)


@dataclass(frozen=True)
class Case:
    """A benchmark: one module in hrsph_ref/cases builds one of these."""

    name: str
    summary: str
    params: type  # a dataclass: its fields are the case's command-line options
    physics: Callable[[Any], Physics]
    t_end: Callable[[Any], float]
    initial: Callable[[Any, Physics], tuple[Array, Array, Array]]  # x, u, m
    # Scalars recorded after every step, by column name.
    record: Callable[[Any, Physics, Snapshot], dict[str, float]]
    # Error measures and other results for summary.json, from the recorded columns.
    measures: Callable[[Any, Physics, dict[str, Array]], dict[str, Any]]
    # Case-specific CSV files and figures; returns the file names written.
    write: Callable[[Any, Physics, dict[str, Array], Snapshot, Path], list[str]]
    # For flows without an energy source: the largest allowed rise of the kinetic energy
    # above its running minimum, as a fraction. A larger rise is an instability that has not
    # (yet) produced a NaN or a negative density. None: no check.
    energy_rise_limit: float | None = None
    # Brinkman penalisation: builds the solids' Penalty (hrsph_ref/penalisation.py)
    # for the physics; None: no solids, the plain step.
    penalty: Callable[[Any, Physics], Any] | None = None
    # The flow keeps the Taylor-Green mirror symmetry (u_i odd in x_i, even in the others):
    # the spectral reference may solve it in one octant (reference/mirror.py).
    mirror_symmetric: bool = False
    # The run's verdict from its summary (status and measures), where the measures' own
    # "verdict" judges only the flow; None: run_verdict below.
    verdict: Callable[[dict[str, Any]], str] | None = None


def run_verdict(case: Case, summary: dict[str, Any]) -> str | None:
    """The verdict written to summary.json: the case's own, or the measures' verdict of the
    flow, after the failure's reason when the run stopped unstable (or that it was stopped)."""
    if case.verdict is not None:
        return case.verdict(summary)
    flow = summary.get("verdict")
    before = f" (before it: {flow})" if flow else ""
    if summary["status"] == "unstable":
        return f"failed at t = {summary['t']:.3g}: {summary['reason']}{before}"
    if summary["status"] == "interrupted":
        return f"interrupted at t = {summary['t']:.3g}{before}"
    return flow

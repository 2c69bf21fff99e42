"""The benchmark cases, by command-line name. A new case is one module and one line here."""

from __future__ import annotations

from .base import Case
from .taylor_green_2d import CASE as TAYLOR_GREEN_2D
from .taylor_green_3d import CASE as TAYLOR_GREEN_3D

CASES: dict[str, Case] = {c.name: c for c in (TAYLOR_GREEN_2D, TAYLOR_GREEN_3D)}


def get_case(name: str) -> Case:
    if name not in CASES:
        raise ValueError(f"case = {name!r} is not known; allowed: {', '.join(CASES)}")
    return CASES[name]

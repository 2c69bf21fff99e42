"""The allowed range of every CaseSpec parameter, as the command line states it when a value
is not even a number (CaseSpec's validation states the same ranges, with numbers, otherwise).
R is the cylinder radius, T_0 a mapped case's start."""

from __future__ import annotations

from .resolution import RESOLUTION_MAX
from .spec import (
    ALL_MODELS,
    CELLS_PER_RANK_MIN,
    CO_MIN,
    L_C_MAX_OVER_R,
    L_E_MAX_OVER_R,
    MAX_CELLS,
    MAX_STEPS,
    PRESETS,
    SCALE_RANGE,
)

RANGES: dict[str, str] = {
    "R": f"[{SCALE_RANGE[0]:g}, {SCALE_RANGE[1]:g}]",
    "opening": "(0, 1]",
    "h": "(0, 10 R], with S_d in [0.01, 2] (None: from S_d_target)",
    "S_d_target": "[0.01, 2]",
    "R_i": "(1.05 R, 20 R] (None: from continuity)",
    "L_c": f"(7.48 R, {L_C_MAX_OVER_R:g} R]",
    "R_e": "(0, R)",
    "L_e": f"(0, {L_E_MAX_OVER_R:g} R]",
    "core_fraction": "[0.2, 0.9]",
    "V_b": f"[{SCALE_RANGE[0]:g}, {SCALE_RANGE[1]:g}]",
    "Re": "[1e2, 1e7]",
    "V_r_i": "> 0, with R_i in (1.05 R, 20 R]",
    "V_theta_i": ">= 0, with S_d in [0.01, 2]",
    "inlet_intensity": "[0, 0.3]",
    "model": "one of " + ", ".join(ALL_MODELS),
    "mesh": "one of " + ", ".join(PRESETS),
    "resolution": f"8 integers n_t,n_ra,n_rb,n_rc,n_zl,n_zp,n_zc,n_ze, each in [1, "
                  f"{RESOLUTION_MAX}] (n_t >= 2)",
    "cells": f"at most {MAX_CELLS:.3g}",
    "T_1": "[0, T_2)",
    "T_2": "(T_1, 1000]",
    "max_co": "(0, 5]",
    "dt": f"[the step of Courant number {CO_MIN:g}, the write interval] (None: from max_co)",
    "write_interval_T": "[one time step, T_2], with a write in [T_1, T_2] (from T_0)",
    "np": f"[1, cells / {CELLS_PER_RANK_MIN}] (at most 4096)",
    "steps": f"at most {MAX_STEPS:.0e}",
}
RANGES.update({f"resolution.{n}": f"[{2 if n == 'n_t' else 1}, {RESOLUTION_MAX}]"
               for n in ("n_t", "n_ra", "n_rb", "n_rc", "n_zl", "n_zp", "n_zc", "n_ze")})

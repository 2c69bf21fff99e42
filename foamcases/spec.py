"""CaseSpec: every parameter of a case (docs/case.md), its validation and its derived numbers.

All lengths are in units of the cylinder radius R and velocities in units of V_b unless the
user sets R and V_b otherwise; OpenFOAM's time is t (R / V_b units), the non-dimensional time is
T = t V_b / L_c.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from .errors import SpecError
from .geometry import base_cell_count, smallest_spacing
from .resolution import Resolution
from .resolved import (
    RESOLVED_PRESETS,
    base_resolution,
    fast_flow_spacing,
    is_resolved,
    refined_cell_count,
)

MODELS = ("OEM", "DOEM", "LDOEM", "MSM")  # the study's four (DOEM: OpenFOAM 1.6 dynOneEqEddy)
# Every --model choice: the four and DOEMvw, the volume-weighted DOEM variant (foamcases/models.py).
ALL_MODELS = MODELS + ("DOEMvw",)
# RESOLVED_PRESETS: the resolved family (foamcases/resolved.py), a coarse base refined where
# the flow is measured.
PRESETS = ("tiny", "coarse", "medium", "paper") + RESOLVED_PRESETS

# The sampled planes and lines (docs/analysis.md), in units of R.
PLANES_Z_OVER_R = (0.00, 1.72, 2.77, 3.82, 4.87, 5.93, 6.98)
PROFILE_PLANES = (1, 3, 5)
MONITOR_OVER_R = (0.27, 0.0, 0.55)


# Peak speed in the domain over the exhaust pipe's bulk speed (see CaseSpec.dt_initial).
U_PEAK_FACTOR = 1.77


# Ranges of the scales, lengths, counts and times; every refusal states its range.
SCALE_RANGE = (1e-6, 1e6)  # R and V_b: any unit system whose numbers 10 digits write exactly
L_C_MAX_OVER_R = 100.0
L_E_MAX_OVER_R = 50.0
# OpenFOAM's labels are 32-bit and a hex mesh has about 3 faces per cell: the face count
# reaches 2^31 - 1 at about 7e8 cells.
MAX_CELLS = 700_000_000
# Fewer cells per rank and the ranks exchange more than they compute (and a block may get
# none: decomposePar fails).
CELLS_PER_RANK_MIN = 1000
MAX_STEPS = 100_000_000
# A fixed dt below this Courant number at the peak speed is a typo, not a choice.
CO_MIN = 1e-3


# Cells per R for each preset; chosen so the cell counts land in the ranges below
# (tiny <= 20 k, coarse 100-200 k, medium ~1 M, paper ~8 M) at the default geometry.
# coarse is 14.5, not 15: 14 cells per quarter circle instead of 15 make the steps 7 % longer
# and the cells 15 % fewer, which brings T = 25-30 on 2 ranks to about 40 min.
PRESET_SCALE = {"tiny": 7.0, "coarse": 14.5, "medium": 31.0, "paper": 62.0}


def _real(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


@dataclass(frozen=True)
class CaseSpec:
    # geometry; R is the length scale
    R: float = 1.0
    opening: float = 1.0
    h: float | None = None  # port height; None: from the design swirl number S_d_target
    S_d_target: float = 0.22
    R_i: float | None = None  # inlet radius; None: from continuity
    L_c: float = 10.0
    R_e: float = 0.5
    L_e: float = 4.0
    core_fraction: float = 0.7  # corner radius of the O-grid's core square, as a fraction of R_e
    # flow and boundary conditions
    V_b: float = 1.0
    Re: float = 1.0e5
    V_r_i: float = 0.23
    V_theta_i: float = 0.11
    inlet_intensity: float = 0.0
    # model and numerics
    model: str = "LDOEM"
    mesh: str = "coarse"
    resolution: Resolution | None = None  # overrides the preset when given
    T_1: float = 25.0
    T_2: float = 30.0
    max_co: float = 0.8
    dt: float | None = None  # fixed time step (t units); None: from max_co (dt_initial)
    write_interval_T: float = 1.0  # time between written fields, in T units
    np: int = 1
    # Extra samples for the flow-feature measures (docs/measures.md), off by default:
    # wallShearStress and yPlus every step, averaged from T_1 like U ...
    wall_stats: bool = False
    # ... and the planes z_1 and z_3 every plane_series_T (in T) from T_1 (vortex-core motion,
    # POD); None: not written
    plane_series_T: float | None = None

    def __post_init__(self) -> None:
        self._validate()

    # ---- validation -------------------------------------------------------------------
    def _validate(self) -> None:
        def positive(name: str) -> None:
            v = getattr(self, name)
            if v is None:
                return
            if not (_real(v) and math.isfinite(v) and v > 0):
                raise SpecError(f"{name} must be a positive finite number, got {v!r}")

        for name in ("R", "L_c", "R_e", "L_e", "V_b", "Re", "V_r_i", "h", "R_i", "max_co",
                     "dt", "write_interval_T", "S_d_target", "plane_series_T"):
            positive(name)
        if not isinstance(self.wall_stats, bool):
            raise SpecError(f"wall_stats must be true or false, got {self.wall_stats!r}")
        # Before any comparison: nan compares false with every bound.
        for name in ("opening", "core_fraction", "V_theta_i", "inlet_intensity", "T_1", "T_2"):
            v = getattr(self, name)
            if not (_real(v) and math.isfinite(v)):
                raise SpecError(f"{name} must be a finite number, got {v!r}")
        lo, hi = SCALE_RANGE
        for name in ("R", "V_b"):
            if not (lo <= getattr(self, name) <= hi):
                raise SpecError(f"{name} must be in [{lo:g}, {hi:g}], got {getattr(self, name)!r}")
        if self.L_c > L_C_MAX_OVER_R * self.R:
            raise SpecError(f"L_c must be <= {L_C_MAX_OVER_R:g} R = {L_C_MAX_OVER_R * self.R:g}, "
                            f"got {self.L_c!r}")
        if self.L_e > L_E_MAX_OVER_R * self.R:
            raise SpecError(f"L_e must be in (0, {L_E_MAX_OVER_R:g} R] = (0, "
                            f"{L_E_MAX_OVER_R * self.R:g}], got {self.L_e!r}")
        if not (0.0 < self.opening <= 1.0):
            raise SpecError(f"opening must be in (0, 1], got {self.opening!r}")
        if not (0.0 < self.R_e < self.R):
            raise SpecError(f"R_e must be in (0, R) = (0, {self.R}), got {self.R_e!r}")
        if not (0.2 <= self.core_fraction <= 0.9):
            raise SpecError(f"core_fraction must be in [0.2, 0.9], got {self.core_fraction!r}")
        if not math.isfinite(self.V_theta_i) or self.V_theta_i < 0:
            raise SpecError(f"V_theta_i must be >= 0, got {self.V_theta_i!r}")
        if not (0.0 <= self.inlet_intensity <= 0.3):
            raise SpecError(f"inlet_intensity must be in [0, 0.3], got {self.inlet_intensity!r}")
        if not (1.0e2 <= self.Re <= 1.0e7):
            raise SpecError(f"Re must be in [1e2, 1e7], got {self.Re!r}")
        if self.model not in ALL_MODELS:
            raise SpecError(f"model must be one of {', '.join(ALL_MODELS)}, got {self.model!r}")
        if self.resolution is None and self.mesh not in PRESETS:
            raise SpecError(f"mesh must be one of {', '.join(PRESETS)}, got {self.mesh!r}")
        if not (0.0 < self.max_co <= 5.0):
            raise SpecError(f"max_co must be in (0, 5], got {self.max_co!r}")
        if not (0.0 <= self.T_1 < self.T_2):
            raise SpecError(f"T_1 must be in [0, T_2) = [0, {self.T_2}), got {self.T_1!r}")
        if self.T_2 > 1000:
            raise SpecError(f"T_2 must be in (0, 1000], got {self.T_2!r}")
        if not (isinstance(self.np, int) and not isinstance(self.np, bool)
                and 1 <= self.np <= 4096):
            raise SpecError(f"np (MPI ranks) must be an integer in [1, 4096], got {self.np!r}")
        if self.h is not None and self.h > 10 * self.R:
            raise SpecError(f"h must be in (0, 10 R] = (0, {10 * self.R}], got {self.h!r}")
        # The sampled planes must lie inside the cylinder, clear of the head.
        zmax = PLANES_Z_OVER_R[-1] * self.R
        if self.L_c <= zmax + 0.5 * self.R:
            raise SpecError(
                f"L_c must be > {zmax + 0.5 * self.R:g} (the last plane z_6 = {zmax:g} plus "
                f"0.5 R), got {self.L_c!r}"
            )
        # A design swirl number far outside what an engine cylinder sees means a typo in h or
        # the inlet speeds (the source's is 0.22; scavenging designs lie well below 2).
        if not (0.01 <= self.S_d <= 2.0):
            raise SpecError(
                f"design swirl number S_d = (V_theta_i/V_r_i)(2R/4h) = {self.S_d:.4g} must be in "
                f"[0.01, 2]: check h (= {self.port_height:.4g}), V_theta_i and V_r_i"
            )
        if self.inlet_radius <= self.R * 1.05:
            raise SpecError(
                f"R_i must be > 1.05 R = {1.05 * self.R:g}; from continuity it is "
                f"{self.inlet_radius:.4g} (lower V_r_i or h)"
            )
        if self.R_i is not None and self.R_i > 20 * self.R:
            raise SpecError(f"R_i must be in (1.05 R, 20 R], got {self.R_i!r}")
        if self.inlet_radius > 20 * self.R:
            raise SpecError(
                f"R_i must be in (1.05 R, 20 R] = ({1.05 * self.R:g}, {20 * self.R:g}]; from "
                f"continuity it is {self.inlet_radius:.4g} (raise V_r_i or h)"
            )
        if self.dt is not None:
            period = self.write_interval_T * self.L_c / self.V_b
            if self.dt > period:
                raise SpecError(f"dt must be <= the write interval {period:g}, got {self.dt!r}")
        self._validate_counts()

    def _validate_counts(self) -> None:
        """Cells, ranks, time step, writes and steps: each against its range (the lengths are
        bounded first, so that counting the cells is cheap)."""
        # Resolution is validated by its own dataclass; build it here once to check the preset.
        cells = self.cells
        if cells > MAX_CELLS:
            raise SpecError(f"cells (of the {self.mesh_name} mesh) must be at most "
                            f"{MAX_CELLS:.3g} (OpenFOAM's 32-bit labels count the faces, about "
                            f"3 per cell), got {cells:.4g}: choose a coarser mesh or resolution")
        max_np = max(1, min(4096, cells // CELLS_PER_RANK_MIN))
        if not (isinstance(self.np, int) and 1 <= self.np <= max_np):
            raise SpecError(f"np (MPI ranks) must be an integer in [1, {max_np}] (at least "
                            f"{CELLS_PER_RANK_MIN} cells per rank; this mesh has {cells}), "
                            f"got {self.np!r}")
        step = self.dt_at_courant(self.max_co)
        if self.dt is not None:
            lo, hi = self.dt_at_courant(CO_MIN), self.write_interval
            if self.dt < lo:
                raise SpecError(f"dt must be in [{lo:.3g}, {hi:.6g}] (a Courant number of at "
                                f"least {CO_MIN:g} at the peak speed, at most the write "
                                f"interval), got {self.dt!r}")
            step = self.dt
        lo_T = step / self.t_scale
        if not (lo_T <= self.write_interval_T <= self.T_2):
            raise SpecError(f"write_interval_T must be in [{lo_T:.3g}, {self.T_2:g}] (at least "
                            "one time step, at most T_2, so that fields are written), got "
                            f"{self.write_interval_T!r}")
        last = self.last_write_T()
        if last is None or last < self.T_1 - 1e-9 * self.T_2:
            raise SpecError(f"write_interval_T = {self.write_interval_T:g} writes no fields in "
                            f"[T_1, T_2] = [{self.T_1:g}, {self.T_2:g}] (the last write is at "
                            f"T = {last or 0:g}); at most T_2 - T_1 = "
                            f"{self.T_2 - self.T_1:g} always writes there")
        if self.steps_estimate > MAX_STEPS:
            raise SpecError(f"steps (T_2 over the time step) must be at most {MAX_STEPS:.0e}, "
                            f"got {self.steps_estimate:.3g}: raise dt or max_co, or lower T_2")

    def last_write_T(self, T_0: float = 0.0) -> float | None:
        """T of the last field write of a run from T_0 to T_2 (pisoFoam writes at T_0 + k
        write_interval_T, k >= 1, and not at endTime unless it is one of those), or None."""
        k = math.floor((self.T_2 - T_0) / self.write_interval_T + 1e-9)
        return T_0 + k * self.write_interval_T if k >= 1 else None

    # ---- derived numbers (the one place they are computed) ------------------------------
    @property
    def nu(self) -> float:
        return 2.0 * self.R * self.V_b / self.Re

    @property
    def port_height(self) -> float:
        """h; from S_d = (V_theta_i / V_r_i)(2R / 4h) when not given."""
        if self.h is not None:
            return self.h
        return (self.V_theta_i / self.V_r_i) * 2.0 * self.R / (4.0 * self.S_d_target)

    @property
    def S_d(self) -> float:
        return (self.V_theta_i / self.V_r_i) * 2.0 * self.R / (4.0 * self.port_height)

    @property
    def inlet_radius(self) -> float:
        """R_i; from continuity 2 pi R_i h V_r_i = pi R^2 V_b when not given."""
        if self.R_i is not None:
            return self.R_i
        return self.R**2 * self.V_b / (2.0 * self.port_height * self.V_r_i)

    @property
    def z_piston(self) -> float:
        return -self.port_height * self.opening

    @property
    def flow_rate(self) -> float:
        """Volumetric flow rate through the inlet, 2 pi R_i h V_r_i (= pi R^2 V_b by default)."""
        return 2.0 * math.pi * self.inlet_radius * self.port_height * self.V_r_i

    @property
    def bulk_velocity(self) -> float:
        """The cylinder's actual bulk velocity, flow rate / (pi R^2)."""
        return self.flow_rate / (math.pi * self.R**2)

    @property
    def rpm(self) -> float:
        """Inlet rotation rate for cylindricalInletVelocity: V_theta_i at r = R_i."""
        omega = self.V_theta_i / self.inlet_radius
        return omega * 60.0 / (2.0 * math.pi)

    @property
    def t_scale(self) -> float:
        """t per unit T: L_c / V_b."""
        return self.L_c / self.V_b

    @property
    def start_average(self) -> float:
        return self.T_1 * self.t_scale

    @property
    def end_time(self) -> float:
        return self.T_2 * self.t_scale

    @property
    def write_interval(self) -> float:
        return self.write_interval_T * self.t_scale

    @property
    def res(self) -> Resolution:
        if self.resolution is not None:
            return self.resolution
        if self.mesh in RESOLVED_PRESETS:
            return base_resolution(self.mesh, self)
        return Resolution.from_scale(PRESET_SCALE[self.mesh] / self.R, self)

    @property
    def mesh_name(self) -> str:
        return "custom" if self.resolution is not None else self.mesh

    @property
    def resolved_family(self) -> bool:
        """Meshed as the resolved family: a base refined in zones (foamcases.resolved)."""
        return is_resolved(self)

    @property
    def cells(self) -> int:
        """Cells of the final mesh (after the resolved family's local refinement)."""
        return refined_cell_count(self) if self.resolved_family else base_cell_count(self)

    @property
    def delta_min(self) -> float:
        """An estimate of the smallest cell size (graded), for the time-step estimate."""
        return fast_flow_spacing(self) if self.resolved_family else smallest_spacing(self)

    @property
    def dt_initial(self) -> float:
        """Start (or fixed) time step: max_co at the peak speed over the smallest cell.

        The largest Courant numbers sit in the last cells below the head at r ~ R_e, where the
        swirl spins up into the exhaust pipe. The peak speed is U_PEAK_FACTOR times the pipe's
        bulk speed, calibrated on developed fields (a T = 15 spin-up mapped onto the mesh, 60-85
        steps): max Co 0.69 on tiny at dt = 0.00589 and 0.85 on coarse at dt = 0.004, so 1.77
        puts both near max_co = 0.8 in such a sample (a whole run's peaks are about 12 % higher,
        measured on tiny)."""
        if self.dt is not None:
            return self.dt
        dt = self.dt_at_courant(self.max_co)
        # A whole number of steps per write interval: writes and endTime land on steps.
        return self.write_interval / math.ceil(self.write_interval / dt)

    def dt_at_courant(self, co: float) -> float:
        """The time step of Courant number co at the peak speed over the smallest cell."""
        u_max = U_PEAK_FACTOR * self.bulk_velocity * (self.R / self.R_e) ** 2
        return co * self.delta_min / u_max

    @property
    def steps_estimate(self) -> int:
        return self.steps_from(0.0)

    def steps_from(self, t_start: float) -> int:
        """Steps from t_start (a mapped case's first time) to endTime."""
        return max(0, math.ceil((self.end_time - t_start) / self.dt_initial - 1e-9))

    def derived(self) -> dict[str, float | int]:
        return {
            "nu": self.nu,
            "S_d": self.S_d,
            "h": self.port_height,
            "R_i": self.inlet_radius,
            "L_c": self.L_c,
            "V_b": self.bulk_velocity,
            "z_piston": self.z_piston,
            "flow_rate": self.flow_rate,
            "rpm": self.rpm,
            "dt_initial": self.dt_initial,
            "start_average": self.start_average,
            "end_time": self.end_time,
            "cells": self.cells,
            "steps_estimate": self.steps_estimate,
            "delta_bl_over_R": 0.37 * self.Re ** (-0.2),
        }

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CaseSpec:
        d = dict(d)
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise SpecError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        if d.get("resolution") is not None:
            d["resolution"] = Resolution(**d["resolution"])
        return cls(**d)

    @classmethod
    def as_written(cls, d: dict[str, Any]) -> CaseSpec:
        """The spec of a case an earlier version wrote, held to the types of its parameters
        but not to today's ranges: a record of a run that was made is kept as it is (a range
        may have narrowed since: ranks per cell count, for one)."""
        d = dict(d)
        fields = {f.name: f for f in dataclasses.fields(cls)}
        unknown = set(d) - set(fields)
        if unknown:
            raise SpecError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        if d.get("resolution") is not None:
            d["resolution"] = Resolution(**d["resolution"])
        spec = object.__new__(cls)  # frozen, and __init__ would check the ranges
        for name, f in fields.items():
            v = d.get(name, f.default)
            if not _of_type(v, str(f.type)):
                raise SpecError(f"{name} must be of type {f.type}, got {v!r}")
            object.__setattr__(spec, name, v)
        return spec


def _of_type(v: object, annotation: str) -> bool:
    """v is of the annotated type (the names CaseSpec's fields use)."""
    kinds = {"float": _real, "int": lambda x: isinstance(x, int) and not isinstance(x, bool),
             "bool": lambda x: isinstance(x, bool), "str": lambda x: isinstance(x, str),
             "None": lambda x: x is None, "Resolution": lambda x: isinstance(x, Resolution)}
    return any(kinds[k.strip()](v) for k in annotation.split("|"))

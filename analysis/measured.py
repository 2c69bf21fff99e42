"""Typed records of a case's measures: what each measure of ``analysis.casemeasures``
returns, the keys it fills in summary.json (``summary()``), and how a reader of a stored
summary.json gets the record back (``from_summary``), so the report and the study read the
same fields by name.

A value that could not be measured is None; the reason is in the record's ``notes`` (the
summary's ``notes``) and, in a few words for a table cell, in ``why``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

PROFILE_LINES = ("z1", "z3", "z5")
Series = list[float | None]


@dataclass
class Measured:
    """What every record carries besides its values: the reasons of its nulls."""

    notes: dict[str, str] = field(default_factory=dict, kw_only=True)
    why: dict[str, str] = field(default_factory=dict, kw_only=True)


@dataclass
class Window(Measured):
    """The latest plane sample holding the mean field, and the averaging window it covers."""

    sample: str | None = None  # the sample time's folder name, as written
    T_1: float | None = None
    T_2: float | None = None

    @property
    def sample_time(self) -> float | None:
        return None if self.sample is None else float(self.sample)

    def summary(self) -> dict[str, Any]:
        win = None if self.sample is None else {"T_1": self.T_1, "T_2": self.T_2}
        return {"averaging_window": win, "sample_time": self.sample_time}

    @classmethod
    def from_summary(cls, s: dict) -> Window:
        w = s.get("averaging_window") or {}
        t = s.get("sample_time")
        return cls(None if t is None else repr(t), w.get("T_1"), w.get("T_2"))


@dataclass
class SamplingError(Measured):
    """Standard error of the mean S per plane from the instantaneous samples of the window."""

    sem: Series
    lag1_correlation: Series
    mean_of_samples: Series
    samples: int
    interval_T: float

    def summary(self) -> dict[str, Any]:
        return {"sem": self.sem, "lag1_correlation": self.lag1_correlation,
                "mean_of_samples": self.mean_of_samples, "samples": self.samples,
                "interval_T": self.interval_T}

    @classmethod
    def from_summary(cls, d: dict | None) -> SamplingError | None:
        if not d:
            return None
        return cls(d["sem"], d["lag1_correlation"], d["mean_of_samples"], d["samples"],
                   d["interval_T"])


FLUX_KEYS = ("swirl_number", "F_zz_norm", "F_theta_z_norm", "volume_flux_norm",
             "plane_area_norm", "swirl_number_sem", "F_theta_z_turb_norm")


@dataclass
class Fluxes(Measured):
    """S, the momentum and volume fluxes and the cut's area per plane z_0..z_6, from one
    integration surface (the plane cuts or the mesh's face layers)."""

    swirl_number: Series | None = None
    F_zz_norm: Series | None = None
    F_theta_z_norm: Series | None = None
    volume_flux_norm: Series | None = None  # mean field's volume flux / (pi R^2 V_b)
    plane_area_norm: Series | None = None  # cut area / pi R^2
    sem: SamplingError | None = None
    F_theta_z_turb_norm: Series | None = None  # the resolved fluctuations' share of F_theta_z
    nut_over_nu: Series | None = None  # area mean of the averaged subgrid viscosity / nu
    z_over_R: Series | None = None  # where a face layer lies (None: at the planes)

    def values(self) -> dict[str, Any]:
        return {"swirl_number": self.swirl_number, "F_zz_norm": self.F_zz_norm,
                "F_theta_z_norm": self.F_theta_z_norm,
                "volume_flux_norm": self.volume_flux_norm,
                "plane_area_norm": self.plane_area_norm,
                "swirl_number_sem": self.sem.summary() if self.sem else None,
                "F_theta_z_turb_norm": self.F_theta_z_turb_norm}

    @classmethod
    def from_values(cls, d: dict, z_over_R: Series | None = None,
                    nut_over_nu: Series | None = None) -> Fluxes:
        return cls(d.get("swirl_number"), d.get("F_zz_norm"), d.get("F_theta_z_norm"),
                   d.get("volume_flux_norm"), d.get("plane_area_norm"),
                   SamplingError.from_summary(d.get("swirl_number_sem")),
                   d.get("F_theta_z_turb_norm"), nut_over_nu, z_over_R)


@dataclass
class PlaneFluxes(Measured):
    """The fluxes of record (``fluxes``: the face layers where the case has the fields for
    them, else the cuts) and the cuts' own (``cut``, kept beside face layers' for
    comparison)."""

    fluxes: Fluxes | None = None  # None: no mean field sampled yet
    cut: Fluxes | None = None  # only when the face layers gave the fluxes
    source: str | None = None  # "face layers" or "cuts"

    def summary(self) -> dict[str, Any]:
        if self.fluxes is None:
            return {}
        head = self.fluxes
        out: dict[str, Any] = {**head.values(), "nut_over_nu": head.nut_over_nu}
        if self.cut is not None:
            out["cut"] = self.cut.values()
            out["face_layer_z_over_R"] = head.z_over_R
        out["flux_source"] = self.source
        return out

    @classmethod
    def from_summary(cls, s: dict) -> PlaneFluxes:
        if s.get("swirl_number") is None:
            return cls()
        head = Fluxes.from_values(s, s.get("face_layer_z_over_R"), s.get("nut_over_nu"))
        cut = Fluxes.from_values(s["cut"], None, s.get("nut_over_nu")) if s.get("cut") \
            else None
        return cls(head, cut, s.get("flux_source", "cuts"))

    @property
    def z_over_R(self) -> Series | None:
        """Where the fluxes of record were integrated (None: at the planes)."""
        return self.fluxes.z_over_R if self.fluxes else None


@dataclass
class SolidBody:
    Omega: float | None
    rms: float | None


@dataclass
class LambOseen:
    Omega: float | None
    c: float | None
    rms: float | None
    Omega_stderr: float | None = None
    c_stderr: float | None = None


@dataclass
class Profile(Measured):
    """One sampled line (z_1, z_3 or z_5): the vortex centre, the profiles shifted to it and
    the fits of the tangential one."""

    line: str
    centre_x_over_R: float | None = None
    lamb_oseen: LambOseen | None = None  # None: the profile has no core (reason in notes)
    solid_body: SolidBody | None = None
    better_fit: str | None = None  # "lamb_oseen" or "solid_body"
    centre_slope: float | None = None
    axial_vorticity_centre: float | None = None
    Vz_axis_over_max: float | None = None  # V_z on the vortex axis / its maximum
    # the arrays (not in summary.json: the report writes them as CSV)
    x: np.ndarray | None = None  # x / R shifted to the centre
    Vz: np.ndarray | None = None
    Vtheta: np.ndarray | None = None
    fit: tuple[np.ndarray, np.ndarray] | None = None  # the Lamb-Oseen curve, where a core

    ENTRIES = ("lamb_oseen", "solid_body", "better_fit", "vortex_centre_x_over_R",
               "centre_slope", "axial_vorticity_centre", "Vz_axis_over_max")

    def entries(self) -> dict[str, Any]:
        lo = None if self.lamb_oseen is None else vars(self.lamb_oseen).copy()
        sb = None if self.solid_body is None else vars(self.solid_body).copy()
        return {"lamb_oseen": lo, "solid_body": sb, "better_fit": self.better_fit,
                "vortex_centre_x_over_R": self.centre_x_over_R,
                "centre_slope": self.centre_slope,
                "axial_vorticity_centre": self.axial_vorticity_centre,
                "Vz_axis_over_max": self.Vz_axis_over_max}

    @classmethod
    def from_summary(cls, s: dict, line: str) -> Profile:
        lo, sb = s["lamb_oseen"].get(line), s["solid_body"].get(line)
        return cls(line, s["vortex_centre_x_over_R"].get(line),
                   None if lo is None else LambOseen(**lo),
                   None if sb is None else SolidBody(**sb), s["better_fit"].get(line),
                   s["centre_slope"].get(line), s["axial_vorticity_centre"].get(line),
                   s.get("Vz_axis_over_max", {}).get(line))

    @property
    def has_profile(self) -> bool:
        return self.x is not None


def profiles_summary(profiles: dict[str, Profile]) -> dict[str, Any]:
    """The summary's per-line entries: each key holds a dict by line."""
    rows = {line: p.entries() for line, p in profiles.items()}
    return {key: {line: rows[line][key] for line in rows} for key in Profile.ENTRIES}


@dataclass
class Separation(Measured):
    """The separation zone next to the liner (reversed V_z on the wall line)."""

    length: float | None = None
    start: float | None = None
    end: float | None = None
    measured: bool = False

    def summary(self) -> dict[str, Any]:
        zone = {"start": self.start, "end": self.end} if self.measured else None
        return {"separation_length_over_R": self.length, "separation_zone_over_R": zone}

    @classmethod
    def from_summary(cls, s: dict) -> Separation:
        zone = s.get("separation_zone_over_R")
        return cls(s.get("separation_length_over_R"), (zone or {}).get("start"),
                   (zone or {}).get("end"), zone is not None)


@dataclass
class StatError(Measured):
    """Statistical error of the mean of U_z at the monitor point, and its integral time."""

    eps: float | None = None
    tau: float | None = None  # in T
    samples: int = 0
    measured: bool = False
    series: tuple[np.ndarray, np.ndarray] | None = None  # (T, U) at the monitor point

    def summary(self) -> dict[str, Any]:
        if not self.measured:
            return {"stat_error": None}
        return {"stat_error": {"eps": self.eps, "tau": self.tau, "tau_units": "T",
                               "signal": "U_z at the monitor point", "samples": self.samples}}

    @classmethod
    def from_summary(cls, s: dict) -> StatError:
        d = s.get("stat_error")
        if not d:
            return cls()
        return cls(d.get("eps"), d.get("tau"), d.get("samples", 0), True)


@dataclass
class Meridional(Measured):
    """The meridional plane y = 0 (x, z in R; U and UMean where sampled), and the averaged
    subgrid viscosity over its regions."""

    x: np.ndarray | None = None
    z: np.ndarray | None = None
    U: np.ndarray | None = None
    UMean: np.ndarray | None = None
    nut_over_nu_regions: dict[str, float | None] | None = None

    def summary(self) -> dict[str, Any]:
        return {"nut_over_nu_regions": self.nut_over_nu_regions}

    def arrays(self) -> dict[str, np.ndarray] | None:
        """What the report's figures draw (None: no plane sampled)."""
        if self.x is None:
            return None
        return {"x": self.x, "z": self.z, "U": self.U, "UMean": self.UMean}


@dataclass
class Cost(Measured):
    """The solver's cost from run.json, over all its runs (resumed ones included)."""

    steps: int | None = None
    cpu_s: float | None = None
    wall_s: float | None = None
    ranks: int | None = None

    @property
    def measured(self) -> bool:
        return self.steps is not None

    def summary(self) -> dict[str, Any]:
        if not self.measured:
            return {"cost": None}
        return {"cost": {"steps": self.steps, "cpu_s": self.cpu_s, "wall_s": self.wall_s,
                         "ranks": self.ranks}}

    @classmethod
    def from_summary(cls, s: dict) -> Cost:
        d = s.get("cost") or {}
        return cls(d.get("steps"), d.get("cpu_s"), d.get("wall_s"), d.get("ranks"))

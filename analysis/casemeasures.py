"""The measures of one case, each a function from the case's inputs to its record
(analysis.measured): the averaging window, S and the fluxes per plane, the profiles and their
fits, the liner's separation zone, the statistical error at the monitor point, the meridional
plane and the cost. A missing input gives a null value and its reason, never a made-up
number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from foamcases.caserecord import CaseRecord, Derived
from foamcases.spec import CaseSpec

from . import corefit, facelayers, measures
from .cylindrical import vortex_centre_line
from .measured import (
    PROFILE_LINES,
    Cost,
    Fluxes,
    LambOseen,
    Meridional,
    PlaneFluxes,
    Profile,
    SamplingError,
    Separation,
    SolidBody,
    StatError,
    Window,
)
from .readers import (
    DamagedData,
    MissingData,
    damaged,
    latest_sample_time,
    read_case_record,
    read_line,
    read_plane,
    read_probe,
    run_record,
    sample_times,
)

# Fits use the profile within this radius of the vortex centre (the wall layer is left out).
FIT_RADIUS = 0.9
CENTRE_HALF_WIDTH = 0.15


def finite(x: float | None) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass(frozen=True)
class CaseInputs:
    """What every measure needs of a case: its folder and its case.json record (typed)."""

    case: Path
    record: CaseRecord

    @classmethod
    def of(cls, case: Path) -> CaseInputs:
        return cls(Path(case), read_case_record(case))

    @cached_property
    def rec(self) -> dict:
        """The record's JSON form, for the measures that index it (analysis.features)."""
        return self.record.to_dict()

    @property
    def spec(self) -> CaseSpec:
        return self.record.spec

    @property
    def derived(self) -> Derived:
        return self.record.derived

    @property
    def R(self) -> float:
        return self.spec.R

    @property
    def V_b(self) -> float:
        return self.derived.V_b

    @property
    def nu(self) -> float:
        return self.derived.nu

    @property
    def t_scale(self) -> float:
        """The time unit T = L_c / V_b."""
        return self.spec.L_c / self.spec.V_b

    @property
    def planes(self) -> tuple[float, ...]:
        return self.record.planes_z_over_R

    def in_window(self, t: str) -> bool:
        return self.spec.T_1 < float(t) / self.t_scale <= self.spec.T_2 + 1e-9


def window(ci: CaseInputs) -> Window:
    """The latest plane sample with the mean field, and the window T_1..its time."""
    try:
        t_mean = latest_sample_time(ci.case, "planes", need="UMean")
    except MissingData as exc:
        return Window(notes={"averaging_window": str(exc)})
    return Window(t_mean, ci.spec.T_1, float(t_mean) / ci.t_scale)


def _whole(values: list, n: int) -> list | None:
    """A per-plane series only when every plane has its value."""
    return values if len(values) == n else None


def plane_fluxes(ci: CaseInputs, win: Window) -> PlaneFluxes:
    """S and the fluxes of the mean field on the plane cuts, and on the mesh's face layers
    nearest them where the case has the fields; the face layers keep continuity (their
    volume flux is the inflow's to a fraction of a per cent), the cuts do not, so the layers'
    fluxes are the ones of record."""
    notes: dict[str, str] = {}
    if win.sample is None:
        for key in ("swirl_number", "F_zz_norm", "F_theta_z_norm"):
            notes[key] = "no mean field sampled yet (the run has not reached T_1)"
        return PlaneFluxes(notes=notes)
    R, V_b = ci.R, ci.V_b
    S, fzz, ftz, nut, ftz_turb, qn, an = [], [], [], [], [], [], []
    for k in range(len(ci.planes)):
        try:
            p = read_plane(ci.case, f"z{k}", win.sample)
            U = p.fields["UMean"]
            # self-checks of the cut: its area and the mean field's volume flux, both 1 for
            # an exact cut (continuity); their error bounds that of the fluxes
            an.append(finite(float(np.sum(p.area)) / (np.pi * R**2)))
            qn.append(finite(float(np.sum(U[:, 2] * p.area)) / (np.pi * R**2 * V_b)))
            if "UPrime2Mean" in p.fields:
                ftz_turb.append(finite(measures.flux_thetaz_resolved_turbulent_norm(
                    p.xyz, p.area, p.fields["UPrime2Mean"], R=R, V_b=V_b)))
            if "nutMean" in p.fields:  # the subgrid viscosity the model carried
                nut.append(finite(float(np.sum(p.fields["nutMean"] * p.area)
                                        / np.sum(p.area) / ci.nu)))
            S.append(finite(measures.swirl_number(p.xyz, p.area, U, R=R)))
            fzz.append(finite(measures.flux_zz_norm(p.xyz, p.area, U, R=R, V_b=V_b)))
            ftz.append(finite(measures.flux_thetaz_norm(p.xyz, p.area, U, R=R, V_b=V_b)))
        except (MissingData, KeyError) as exc:
            S.append(None)
            fzz.append(None)
            ftz.append(None)
            notes[f"plane_z{k}"] = str(exc)
    n = len(S)
    cuts = Fluxes(S, fzz, ftz, _whole(qn, n), _whole(an, n),
                  swirl_sampling_error(ci, notes), _whole(ftz_turb, n), _whole(nut, n))
    layers = face_layer_fluxes(ci, win.sample, notes)
    if layers is None:
        return PlaneFluxes(cuts, None, "cuts", notes=notes)
    # the face layers carry the mean velocity alone: the resolved fluctuations' share and the
    # subgrid viscosity are the cuts'
    layers.F_theta_z_turb_norm, layers.nut_over_nu = cuts.F_theta_z_turb_norm, cuts.nut_over_nu
    return PlaneFluxes(layers, cuts, "face layers", notes=notes)


def _sampling_error(inst: list[np.ndarray], times: list[str], t_scale: float) -> SamplingError:
    sem, r1s, mean_inst = [], [], []
    for v in inst:
        ok = len(v) >= 3
        e, r1 = measures.mean_standard_error(v) if ok else (None, None)
        sem.append(finite(e) if ok else None)
        r1s.append(finite(r1) if ok else None)
        mean_inst.append(finite(float(v.mean())) if ok else None)
    return SamplingError(sem, r1s, mean_inst, len(times),
                         (float(times[1]) - float(times[0])) / t_scale)


def swirl_sampling_error(ci: CaseInputs, notes: dict) -> SamplingError | None:
    """Standard error of the mean S per plane from the instantaneous S of the plane samples
    written inside the averaging window (one per write interval, taken as independent: the
    write interval is checked against the monitor point's integral time in the report)."""
    times = [t for t in sample_times(ci.case, "planes") if ci.in_window(t)]
    if len(times) < 3:
        notes["swirl_number_sem"] = f"only {len(times)} plane samples in the window (need 3)"
        return None
    inst = []
    skipped: list[str] = []
    for k in range(len(ci.planes)):
        vals = []
        for t in times:
            try:
                p = read_plane(ci.case, f"z{k}", t)
                vals.append(measures.swirl_number(p.xyz, p.area, p.fields["U"], R=ci.R))
            except DamagedData as exc:
                skipped.append(str(exc))
            except (MissingData, KeyError):
                continue
        inst.append(np.array([x for x in vals if np.isfinite(x)]))
    if skipped:
        notes["swirl_number_sem_skipped"] = "; ".join(skipped)
    return _sampling_error(inst, times, ci.t_scale)


def _damaged(path: Path, exc: Exception) -> DamagedData:
    """The reader's error naming the file (facelayers' own messages may not)."""
    if str(path) in str(exc) or (isinstance(exc, MissingData) and not path.exists()):
        return DamagedData(str(exc) if str(path) in str(exc) else f"{path} missing")
    return damaged(path, exc)


def face_layer_fluxes(ci: CaseInputs, t_mean: str, notes: dict) -> Fluxes | None:
    """S, the momentum fluxes and the volume flux on the layer of mesh faces nearest each
    plane (analysis.facelayers), from the reconstructed fields of the case's time folders;
    None (with the reason in notes) where the case has no such fields."""
    case, R, V_b = Path(ci.case), ci.R, ci.V_b
    where = case / "constant/polyMesh"
    try:
        mesh = facelayers.read_polymesh(case)
        ncell = mesh.cell_centres.shape[0]
        layers = [facelayers.face_layer(mesh, z * R) for z in ci.planes]
        where = case / t_mean / "UMean"
        U = facelayers.read_internal_field(where, ncell)
    except (MissingData, OSError, ValueError, KeyError) as exc:
        # not written (a decomposed-only case), or cut short or damaged: named either way
        notes["face_layers"] = f"fluxes from the cuts: {_damaged(where, exc)}"
        return None
    S, fzz, ftz, qn, an = [], [], [], [], []
    for lay in layers:
        p = facelayers.layer_plane(mesh, lay, {"UMean": U})
        Um = p.fields["UMean"]
        an.append(finite(float(np.sum(p.area)) / (np.pi * R**2)))
        qn.append(finite(float(np.sum(Um[:, 2] * p.area)) / (np.pi * R**2 * V_b)))
        S.append(finite(measures.swirl_number(p.xyz, p.area, Um, R=R)))
        fzz.append(finite(measures.flux_zz_norm(p.xyz, p.area, Um, R=R, V_b=V_b)))
        ftz.append(finite(measures.flux_thetaz_norm(p.xyz, p.area, Um, R=R, V_b=V_b)))
    out = Fluxes(S, fzz, ftz, qn, an, z_over_R=[lay.z / R for lay in layers])
    # Sampling error from the instantaneous U of every time folder in the window.
    times = [t for t in sample_times(case, "planes")
             if ci.in_window(t) and (case / t / "U").exists()]
    if len(times) < 3:
        notes["swirl_number_sem"] = (f"only {len(times)} time folders with U in the window "
                                     "(need 3)")
        return out
    inst = np.full((len(times), len(layers)), np.nan)
    skipped = []
    for i, t in enumerate(times):
        try:
            u = facelayers.read_internal_field(case / t / "U", ncell)
        except (MissingData, OSError, ValueError, KeyError) as exc:
            # a folder being written, or damaged: its sample is left out, with the reason
            skipped.append(str(_damaged(case / t / "U", exc)))
            continue
        for k, lay in enumerate(layers):
            p = facelayers.layer_plane(mesh, lay, {"U": u})
            inst[i, k] = measures.swirl_number(p.xyz, p.area, p.fields["U"], R=R)
    if skipped:
        notes["swirl_number_sem_skipped"] = "; ".join(skipped)
    out.sem = _sampling_error([inst[:, k][np.isfinite(inst[:, k])] for k in range(len(layers))],
                              times, ci.t_scale)
    return out


def line_time(ci: CaseInputs) -> tuple[str | None, dict[str, str]]:
    """The latest line sample with the mean field (None, with the reason, if there is none)."""
    try:
        return latest_sample_time(ci.case, "lines", need="UMean"), {}
    except MissingData as exc:
        return None, {"profiles": str(exc)}


def profile(ci: CaseInputs, line: str, t_line: str) -> Profile:
    """The mean profiles on one line, shifted to the vortex centre (the zero of V_y), and the
    Lamb-Oseen and solid-body fits of V_theta within FIT_RADIUS."""
    out = Profile(line)
    try:
        ln = read_line(ci.case, line, t_line)
        x = ln.coord / ci.R
        U = ln.fields["UMean"] / ci.V_b
        vz, uy = U[:, 2], U[:, 1]
        try:
            x0 = vortex_centre_line(x, uy)
        except Exception as exc:  # no zero crossing near the axis
            x0 = 0.0
            out.notes[f"vortex_centre_{line}"] = f"not found ({exc}); profile not shifted"
        out.centre_x_over_R = finite(x0)
        xs = x - x0
        out.x, out.Vz, out.Vtheta = xs, vz, uy
        core = corefit.lamb_oseen_core(xs, uy, r_max=FIT_RADIUS)
        fit = measures.better_fit(xs, uy, r_max=FIT_RADIUS,
                                  lamb_oseen_fit=(core.Omega_fit, core.c_fit, core.rms_fit))
        entry = corefit.summary_entry(core)
        out.lamb_oseen = None if entry is None else LambOseen(**entry)
        out.solid_body = SolidBody(finite(fit.Omega_solid_body), finite(fit.rms_solid_body))
        # without a core the Lamb-Oseen fit is no candidate: solid-body rotation is left
        out.better_fit = fit.better if core.found else "solid_body"
        if core.found:
            xf = np.linspace(-FIT_RADIUS, FIT_RADIUS, 181)
            out.fit = (xf, measures.lamb_oseen(xf, fit.Omega_lamb_oseen, fit.c))
        else:
            out.notes[f"lamb_oseen_{line}"] = core.reason or ""
            out.why[f"lamb_oseen_{line}"] = core.short or ""
        slope = measures.centre_slope(xs, uy, CENTRE_HALF_WIDTH)
        out.centre_slope = finite(slope)
        out.axial_vorticity_centre = finite(measures.axial_vorticity_from_slope(slope))
        out.Vz_axis_over_max = finite(measures.axis_over_max(xs, vz))
    except (MissingData, KeyError, ValueError) as exc:
        out.notes[f"profile_{line}"] = str(exc)
    return out


def profiles(ci: CaseInputs, t_line: str | None) -> dict[str, Profile]:
    return {line: profile(ci, line, t_line) if t_line is not None else Profile(line)
            for line in PROFILE_LINES}


def separation(ci: CaseInputs, t_line: str | None) -> Separation:
    """The zone of reversed V_z on the line next to the liner."""
    if t_line is None:
        return Separation()
    try:
        wl = read_line(ci.case, "wall", t_line)
        zone = measures.separation_length(wl.coord / ci.R, wl.fields["UMean"][:, 2])
    except (MissingData, KeyError, ValueError) as exc:
        return Separation(notes={"separation_length_over_R": str(exc)})
    return Separation(finite(zone.length), finite(zone.start), finite(zone.end), True)


def stat_error(ci: CaseInputs, win: Window) -> StatError:
    """The statistical error of the mean of U_z at the monitor point over the window."""
    out = StatError()
    try:
        t, u = read_probe(ci.case, "U")
        T = t / ci.t_scale
        out.series = (T, u)
        if win.sample is None:
            raise MissingData("no averaging window yet")
        a, b = win.T_1, min(win.T_2, T[-1])
        inside = (T >= a) & (T <= b)
        if inside.sum() < 20 or b <= a:
            raise MissingData(f"only {int(inside.sum())} monitor samples in T = [{a:g}, {b:g}]")
        eps, tau = measures.statistical_error(T, u[:, 2], a, b)
    except (MissingData, ValueError) as exc:
        out.notes["stat_error"] = str(exc)
        return out
    out.eps, out.tau, out.samples, out.measured = finite(eps), finite(tau), int(inside.sum()), True
    return out


# Regions of the meridional plane (x, z in R): where the swirl enters, and the cylinder.
NUT_REGIONS = {
    "inlet_r_gt_R": lambda r, z: r > 1.0,
    "liner_band_z_0_3": lambda r, z: (r > 0.9) & (r <= 1.0) & (z > 0.0) & (z < 3.0),
    "cylinder_z_0_2": lambda r, z: (r <= 1.0) & (z > 0.0) & (z < 2.0),
    "cylinder_z_gt_2": lambda r, z: (r <= 1.0) & (z >= 2.0),
}


def nut_regions(xyz: np.ndarray, area: np.ndarray, nut: np.ndarray) -> dict[str, float | None]:
    """Area means of nu_t / nu over the regions of NUT_REGIONS on the meridional plane."""
    r, z = np.abs(xyz[:, 0]), xyz[:, 2]
    out: dict[str, float | None] = {}
    for name, sel in NUT_REGIONS.items():
        m = sel(r, z)
        out[name] = finite(float(np.sum(nut[m] * area[m]) / np.sum(area[m]))) if m.any() else None
    return out


def meridional(ci: CaseInputs) -> Meridional:
    """The meridional plane of the latest sample, instantaneous and mean."""
    try:
        mp = read_plane(ci.case, "meridional", latest_sample_time(ci.case, "planes"))
    except MissingData as exc:
        return Meridional(notes={"meridional": str(exc)})
    out = Meridional(mp.xyz[:, 0] / ci.R, mp.xyz[:, 2] / ci.R, mp.fields.get("U"),
                     mp.fields.get("UMean"))
    if "nutMean" in mp.fields:
        out.nut_over_nu_regions = nut_regions(mp.xyz / ci.R, mp.area, mp.fields["nutMean"] / ci.nu)
    return out


def cost(ci: CaseInputs) -> Cost:
    """Steps, core and wall seconds and ranks from run.json (all runs of a resumed case)."""
    try:
        run = run_record(ci.case)
    except DamagedData as exc:
        return Cost(notes={"cost": str(exc)})
    if run is None:
        return Cost(notes={"cost": "no run.json (the case was not run with `python -m "
                                   "foamcases run`)"})
    tot = run.get("total", run)
    return Cost(tot["steps"], tot["cpu_s"], tot["wall_s"], run["ranks"])

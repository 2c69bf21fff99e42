"""Read what a foamcases case wrote: planes, lines, probe, fluxes, cost; full fields via pyvista.

Layout written by the case's function objects (foamcases/templates/system/controlDict):
    postProcessing/planes/<t>/z0..z6.vtp, meridional.vtp   cutting planes (cell values)
    postProcessing/lines/<t>/<set>_<f1>_<f2>...xy          sets z1, z3, z5 (along x), wall (z)
    postProcessing/probes/<t0>/U, p                         monitor point, every step
    postProcessing/{inlet,outlet}Flux/<t0>/surfaceFieldValue.dat
A resumed run starts a new <t0> folder for the per-step series; they are concatenated here.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from foamcases.caserecord import CaseRecord
from foamcases.records import RecordError
from outdirs.interrupts import deferred

N_COMPONENTS = {3: "vector", 1: "scalar", 6: "symmTensor", 9: "tensor"}


class MissingData(LookupError):
    """An input the case has not written (yet); the message says which and why."""


class DamagedData(MissingData):
    """An input the case wrote but that cannot be read (truncated or damaged); the message
    names the file. A MissingData, so that the measure it feeds is null with this note."""


def damaged(path: Path, why: object) -> DamagedData:
    return DamagedData(f"{path}: unreadable, truncated or damaged ({why})")


def _json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise damaged(path, exc) from None
    if not isinstance(data, dict):
        raise damaged(path, "not a JSON object")
    return data


@dataclass
class Plane:
    xyz: np.ndarray  # (N, 3) face centres
    area: np.ndarray  # (N,)
    fields: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class Line:
    coord: np.ndarray  # (M,) the set's axis coordinate (x for z1..z5, z for 'wall')
    fields: dict[str, np.ndarray] = field(default_factory=dict)


def _times(folder: Path) -> list[Path]:
    out = []
    if folder.is_dir():
        for d in folder.iterdir():
            try:
                float(d.name)
            except ValueError:
                continue
            if d.is_dir():
                out.append(d)
    return sorted(out, key=lambda d: float(d.name))


def read_case_record(case: Path) -> CaseRecord:
    """The case's case.json as it was written (foamcases.caserecord: an earlier version's
    record too, its parameters not held to today's ranges); MissingData when the case has
    none, DamagedData naming it when it is damaged."""
    path = Path(case) / "case.json"
    if not path.exists():
        raise MissingData(f"{case}: no case.json (not a foamcases case)")
    try:
        return CaseRecord.read(case, strict=False)
    except RecordError as exc:
        raise damaged(path, exc.why) from None


def case_record(case: Path) -> dict:
    """read_case_record as case.json's JSON object, for the callers that index it by key
    (analysis.report and analysis.features, analysis.convergence_report)."""
    return read_case_record(case).to_dict()


def fluid_volume(rec: CaseRecord | dict) -> float:
    """The fluid volume of a case from its case.json record: the inlet annulus (R to R_i,
    height h), the cylinder from the piston to the head, and the exhaust pipe. (A dict is
    case_record's JSON form.)"""
    if isinstance(rec, dict):
        rec = CaseRecord.from_dict(rec, strict=False)
    sp, d = rec.spec, rec.derived
    R, h, R_i = sp.R, d.h, d.R_i
    return math.pi * ((R_i**2 - R**2) * h + R**2 * (d.L_c - d.z_piston)
                      + sp.R_e ** 2 * sp.L_e)


def run_record(case: Path) -> dict | None:
    path = Path(case) / "run.json"
    return _json(path) if path.exists() else None


def sample_times(case: Path, kind: str = "planes") -> list[str]:
    return [d.name for d in _times(Path(case) / "postProcessing" / kind)]


def latest_sample_time(case: Path, kind: str = "planes", need: str | None = None) -> str:
    """The latest written sample time; with need, the latest that holds that field."""
    times = sample_times(case, kind)
    if not times:
        raise MissingData(f"{case}: no postProcessing/{kind} written yet (run the case first)")
    if need is None:
        return times[-1]
    for t in reversed(times):
        folder = Path(case) / "postProcessing" / kind / t
        if kind == "planes":
            # The first readable plane says what the time holds: a damaged file is named
            # (by read_plane, later) instead of sending the report to an older time.
            bad = []
            for f in sorted(folder.glob("z*.vtp")):
                try:
                    arrays = _vtp_arrays(f)
                except DamagedData as exc:
                    bad.append(str(exc))
                    continue
                if need in arrays:
                    return t
                break
            else:
                if bad:
                    raise DamagedData("; ".join(bad))
        elif any(need in p.stem.split("_")[1:] for p in folder.glob("*.xy")):
            return t
    raise MissingData(f"{case}: no postProcessing/{kind} time holds {need} (averaging not "
                      "started: the run has not reached T_1)")


def _read_vtp(path: Path):
    """A plane sample as pyvista PolyData; DamagedData for a file that does not end its XML
    (written part-way) or that VTK reads as empty."""
    with deferred():
        import pyvista as pv

    with path.open("rb") as fh:
        fh.seek(max(0, path.stat().st_size - 64))
        tail = fh.read()
    if not tail.rstrip().endswith(b"</VTKFile>"):
        raise damaged(path, "the XML does not end with </VTKFile>")
    try:
        with deferred():
            mesh = pv.read(path)
    except (OSError, ValueError, RuntimeError) as exc:
        raise damaged(path, exc) from None
    if mesh.n_cells == 0:
        raise damaged(path, "no polygons")
    return mesh


def _vtp_arrays(path: Path) -> list[str]:
    return list(_read_vtp(path).cell_data.keys())


def read_plane(case: Path, name: str, time: str) -> Plane:
    path = Path(case) / "postProcessing/planes" / time / f"{name}.vtp"
    if not path.exists():
        raise MissingData(f"{path} missing")
    mesh = _read_vtp(path)
    sized = mesh.compute_cell_sizes(length=False, area=True, volume=False)
    xyz = np.asarray(mesh.cell_centers().points, dtype=float)
    fields = {k: np.asarray(mesh.cell_data[k], dtype=float) for k in mesh.cell_data.keys()}
    return merge_duplicate_faces(
        Plane(xyz, np.asarray(sized.cell_data["Area"], dtype=float), fields))


def merge_duplicate_faces(p: Plane) -> Plane:
    """One polygon per place. A cutting plane that falls on mesh faces returns such a face once
    for each of its two cells (same centroid, same area), which would count its area twice
    (the coarse 50 % mesh's z_4 cut came out 1.20 pi R^2). The copies are merged into one
    polygon carrying the mean of the cells' values: the face's interpolated value."""
    scale = float(np.max(np.abs(p.xyz))) or 1.0
    key = np.round(p.xyz / scale, 9)
    _, first, inv, cnt = np.unique(key, axis=0, return_index=True, return_inverse=True,
                                   return_counts=True)
    if cnt.max() == 1:
        return p
    inv = inv.ravel()
    order = np.argsort(first)  # keep the file's order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)

    def mean(v: np.ndarray) -> np.ndarray:
        flat = v.reshape(v.shape[0], -1)
        out = np.zeros((cnt.size, flat.shape[1]))
        np.add.at(out, inv, flat)
        return (out / cnt[:, None])[order].reshape((cnt.size, *v.shape[1:]))

    return Plane(p.xyz[first][order], p.area[first][order],
                 {k: mean(v) for k, v in p.fields.items()})


def read_line(case: Path, name: str, time: str) -> Line:
    folder = Path(case) / "postProcessing/lines" / time
    files = sorted(folder.glob(f"{name}_*.xy"))
    if not files:
        raise MissingData(f"{folder}/{name}_*.xy missing")
    coord = None
    fields: dict[str, np.ndarray] = {}
    for f in files:
        names = f.stem[len(name) + 1:].split("_")
        try:
            data = np.atleast_2d(np.loadtxt(f, ndmin=2))
        except ValueError as exc:  # a row cut short, or text that is not numbers
            raise damaged(f, exc) from None
        if data.size == 0:
            raise damaged(f, "empty")
        ncomp = (data.shape[1] - 1) // len(names)
        if ncomp not in N_COMPONENTS or ncomp * len(names) + 1 != data.shape[1]:
            raise damaged(f, f"{data.shape[1]} columns do not fit fields {names}")
        if coord is None:
            coord = data[:, 0]
        elif data.shape[0] != coord.size or not np.array_equal(data[:, 0], coord):
            # the set's files are written together: fewer rows is a file cut short
            raise damaged(f, f"{data.shape[0]} points, {files[0].name} has {coord.size}")
        for i, n in enumerate(names):
            block = data[:, 1 + i * ncomp: 1 + (i + 1) * ncomp]
            fields[n] = block[:, 0] if ncomp == 1 else block
    return Line(coord, fields)


_VEC = re.compile(r"\(([^)]*)\)")


def read_probe(case: Path, field_name: str = "U") -> tuple[np.ndarray, np.ndarray]:
    """Time and values of the monitor point, over every (resumed) run segment."""
    ts, vs = [], []
    for d in _times(Path(case) / "postProcessing/probes"):
        path = d / field_name
        if not path.exists():
            continue
        width = None
        for i, line in enumerate(path.read_text(errors="replace").splitlines()):
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            head, _, rest = line.strip().partition(" ")
            m = _VEC.search(rest)
            try:
                vals = [float(x) for x in (m.group(1) if m else rest).split()]
                ts.append(float(head))
            except ValueError as exc:
                raise damaged(path, f"line {i + 1}: {exc}") from None
            if width is None:
                width = len(vals)
            elif len(vals) != width:
                raise damaged(path, f"line {i + 1}: {len(vals)} values, not {width}")
            vs.append(vals)
    if not ts:
        raise MissingData(f"{case}: no probe data for {field_name}")
    t = np.asarray(ts)
    v = np.asarray(vs)
    order = np.argsort(t, kind="stable")
    t, v = t[order], v[order]
    keep = np.concatenate([np.diff(t) > 0, [True]])  # a resumed segment repeats its first time
    return t[keep], (v[keep, 0] if v.shape[1] == 1 else v[keep])


def read_flux(case: Path, patch: str) -> tuple[np.ndarray, np.ndarray]:
    ts, qs = [], []
    for d in _times(Path(case) / "postProcessing" / f"{patch}Flux"):
        data = np.atleast_2d(np.loadtxt(d / "surfaceFieldValue.dat"))
        ts.append(data[:, 0])
        qs.append(data[:, 1])
    if not ts:
        raise MissingData(f"{case}: no {patch} flux written")
    return np.concatenate(ts), np.concatenate(qs)


def is_decomposed_only(case: Path) -> bool:
    case = Path(case)
    serial = [d for d in _times(case) if float(d.name) > 0]
    return (case / "processor0").is_dir() and not serial


def foam_reader(case: Path):
    """pyvista's OpenFOAM reader of a case (its case.foam made if missing), reading the
    processor directories of a case that was never reconstructed."""
    with deferred():
        import pyvista as pv

    foam = Path(case) / "case.foam"
    if not foam.exists():
        foam.write_text("")
    reader = pv.POpenFOAMReader(str(foam))
    if is_decomposed_only(Path(case)):
        reader.case_type = "decomposed"
    return reader


def read_full_field(case: Path, time: float | None = None, fields: tuple[str, ...] = ("U",)):
    """The internal mesh with cell and point data at a time (latest by default).

    Works on reconstructed cases and on decomposed ones (processor*/)."""
    case = Path(case)
    reader = foam_reader(case)
    times = [t for t in reader.time_values if t > 0]
    if not times:
        raise MissingData(f"{case}: no written time directory (run longer than one write "
                          "interval, or `reconstructPar` a parallel run)")
    reader.set_active_time_value(time if time is not None else times[-1])
    reader.disable_all_cell_arrays()
    for f in fields:
        if f in reader.cell_array_names:
            reader.enable_cell_array(f)
    reader.cell_to_point_creation = True
    with deferred():
        mesh = reader.read()["internalMesh"]
    return mesh, reader.active_time_value

"""CaseRecord: what a case's case.json holds, typed, read and checked in this one place.

write_case writes it next to the dictionaries; the runner, `foamcases info`, the analysis and
the study read it back through CaseRecord.read. A damaged or hand-broken record is refused
with the file and the key named (RecordError). Records written before a key existed still
read: no "init_from" (before --map-from) is a case started from 0/, and a "spec" without
the later parameters takes their defaults (CaseSpec.from_dict).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import __version__
from .models import model as les_model
from .records import RecordError, read_record
from .spec import MONITOR_OVER_R, PLANES_Z_OVER_R, PROFILE_PLANES, CaseSpec, SpecError

FILE = "case.json"
OPENFOAM = "v1912"
ADVICE = "restore it from a copy, or move it aside"


@dataclass(frozen=True)
class LesModelRecord:
    name: str  # the --model choice (foamcases.models)
    # The OpenFOAM class it ran: a model's class may change between versions (DOEM's did),
    # so a run names the one it used.
    openfoam_type: str


@dataclass(frozen=True)
class InitFrom:
    """The case whose fields a case starts from (initial.check_source; mapFields)."""

    case: str  # the source case's directory
    time: str  # the name of the source's time directory that is mapped
    T: float  # that time in T units: the mapped case's first time


@dataclass(frozen=True)
class Derived:
    """CaseSpec.derived() as the case was written with: a later version may derive some of
    them differently, and the case's dictionaries hold the written ones."""

    nu: float
    S_d: float
    h: float
    R_i: float
    L_c: float
    V_b: float
    z_piston: float
    flow_rate: float
    rpm: float
    dt_initial: float
    start_average: float
    end_time: float
    cells: int
    steps_estimate: int
    delta_bl_over_R: float

    @classmethod
    def of(cls, spec: CaseSpec) -> Derived:
        return cls(**spec.derived())

    def to_dict(self) -> dict[str, float | int]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class CaseRecord:
    """case.json; the fields in the order the file holds them."""

    foamcases_version: str
    openfoam: str
    created: str  # ISO 8601, UTC
    name: str  # the case directory's name when written
    spec: CaseSpec
    derived: Derived
    les_model: LesModelRecord
    planes_z_over_R: tuple[float, ...]
    profile_planes: tuple[int, ...]
    monitor_over_R: tuple[float, ...]
    init_from: InitFrom | None = None
    note: str | None = None  # a remark added by hand (one committed study run has one)

    @classmethod
    def new(cls, spec: CaseSpec, name: str, init_from: InitFrom | None = None) -> CaseRecord:
        """The record of a case written now from spec."""
        return cls(
            foamcases_version=__version__,
            openfoam=OPENFOAM,
            created=_dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            name=name,
            spec=spec,
            derived=Derived.of(spec),
            les_model=LesModelRecord(spec.model, les_model(spec.model).foam_type),
            planes_z_over_R=tuple(PLANES_Z_OVER_R),
            profile_planes=tuple(PROFILE_PLANES),
            monitor_over_R=tuple(MONITOR_OVER_R),
            init_from=init_from,
        )

    @classmethod
    def read(cls, case_dir: Path, strict: bool = True) -> CaseRecord:
        """The case's record; FileNotFoundError when it has none, RecordError naming
        case.json (and the key) when it is damaged.

        strict: the parameters must be in today's ranges (a case to run, or to map from);
        otherwise the record of a case as it was written, perhaps by an earlier version (to
        analyse or publish what it ran): their types are checked, not their ranges."""
        path = Path(case_dir) / FILE
        if not path.exists():
            raise FileNotFoundError(f"{case_dir} is not a foamcases case: no {FILE}")
        return cls.from_dict(read_record(path), path, strict)

    @classmethod
    def from_dict(cls, data: dict[str, Any], path: Path | str = FILE,
                  strict: bool = True) -> CaseRecord:
        """The record of case.json's object data; path names the file in a refusal."""
        return _parse(data, Path(path), strict)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of case.json (what write writes)."""
        out: dict[str, Any] = {
            "foamcases_version": self.foamcases_version,
            "openfoam": self.openfoam,
            "created": self.created,
            "name": self.name,
            "spec": self.spec.to_dict(),
            "derived": self.derived.to_dict(),
            "les_model": dataclasses.asdict(self.les_model),
            "planes_z_over_R": list(self.planes_z_over_R),
            "profile_planes": list(self.profile_planes),
            "monitor_over_R": list(self.monitor_over_R),
            "init_from": dataclasses.asdict(self.init_from) if self.init_from else None,
        }
        if self.note is not None:
            out["note"] = self.note
        return out

    def write(self, case_dir: Path) -> Path:
        path = Path(case_dir) / FILE
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path


# ---- reading and checking ---------------------------------------------------------------------

def _refuse(path: Path, why: str) -> RecordError:
    return RecordError(f"{path} is damaged ({why}): {ADVICE}", why=why)


def _real(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _integer(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _text(v: object) -> bool:
    return isinstance(v, str)


Check = Callable[[object], bool]


def _get(data: dict[str, Any], key: str, path: Path, ok: Check, what: str,
         where: str = "") -> Any:
    """data[key] when ok says it is what; where: the enclosing object's name and a dot."""
    name = f"{where}{key}"
    if key not in data:
        raise _refuse(path, f'no "{name}"')
    value = data[key]
    if not ok(value):
        raise _refuse(path, f'"{name}" must be {what}, got {_short(value)}')
    return value


def _short(value: object) -> str:
    text = json.dumps(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _numbers(ok: Check, n: int | None = None) -> Check:
    return lambda v: (isinstance(v, list) and all(ok(x) for x in v)
                      and (n is None or len(v) == n))


def _object(data: dict[str, Any], key: str, path: Path, keys: tuple[str, ...]) -> dict:
    obj = _get(data, key, path, lambda v: isinstance(v, dict),
               "an object with " + ", ".join(keys))
    unknown = sorted(set(obj) - set(keys))
    if unknown:
        raise _refuse(path, f'unknown key "{key}.{unknown[0]}" (it holds '
                      f"{', '.join(keys)})")
    return obj


KEYS = tuple(f.name for f in dataclasses.fields(CaseRecord))


def _parse(data: dict[str, Any], path: Path, strict: bool) -> CaseRecord:
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise _refuse(path, f'unknown key "{unknown[0]}" (a case record holds '
                      f"{', '.join(KEYS)})")
    # The parameters first: without them nothing else in the record means anything.
    if not isinstance(data.get("spec"), dict):
        raise RecordError(f"{path} is damaged (no \"spec\" object with the case's "
                          "parameters): restore it from a copy", why='no "spec" object')
    try:
        spec = (CaseSpec.from_dict if strict else CaseSpec.as_written)(data["spec"])
    except (SpecError, TypeError) as exc:
        raise RecordError(f"{path}: its parameters are refused: {exc}",
                          why=f"its parameters are refused: {exc}") from None
    text = {k: _get(data, k, path, _text, "a string")
            for k in ("foamcases_version", "openfoam", "created", "name")}
    fields = {f.name: f for f in dataclasses.fields(Derived)}
    d = _object(data, "derived", path, tuple(fields))
    derived = Derived(**{
        k: _get(d, k, path, _integer if f.type == "int" else _real,
                "an integer" if f.type == "int" else "a number", "derived.")
        for k, f in fields.items()})
    m = _object(data, "les_model", path, ("name", "openfoam_type"))
    model = LesModelRecord(*(_get(m, k, path, _text, "a string", "les_model.")
                             for k in ("name", "openfoam_type")))
    init = None
    if data.get("init_from") is not None:
        i = _object(data, "init_from", path, ("case", "time", "T"))
        init = InitFrom(_get(i, "case", path, _text, "a string", "init_from."),
                        _get(i, "time", path, _text, "a string", "init_from."),
                        _get(i, "T", path, _real, "a number", "init_from."))
    note = None
    if "note" in data:
        note = _get(data, "note", path, _text, "a string")
    return CaseRecord(
        spec=spec, derived=derived, les_model=model, init_from=init, note=note,
        planes_z_over_R=tuple(_get(data, "planes_z_over_R", path, _numbers(_real),
                                   "a list of numbers")),
        profile_planes=tuple(_get(data, "profile_planes", path, _numbers(_integer),
                                  "a list of integers")),
        monitor_over_R=tuple(_get(data, "monitor_over_R", path, _numbers(_real, 3),
                                  "a list of 3 numbers")),
        **text)

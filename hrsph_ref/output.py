"""Files of a run directory: CSV time series, summary.json and checkpoints.

Writes are atomic (temporary file, then rename), so an interrupted run or a full disk never
leaves a half-written checkpoint in place of the last good one, nor its temporary file.
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

CHECKPOINT = "checkpoint.npz"
SUMMARY = "summary.json"


class CheckpointError(ValueError):
    """A checkpoint that cannot be read (truncated, empty, not one)."""


def _atomic(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException as err:
        tmp.unlink(missing_ok=True)
        if isinstance(err, OSError) and err.errno is not None:
            # the file the user knows, not its temporary name
            raise OSError(err.errno, err.strerror, str(path)) from err
        raise


def write_csv(path: Path, columns: Mapping[str, Sequence], names: Sequence[str] | None = None):
    """Columns of equal length to a CSV file with a header line."""
    names = list(names or columns)
    rows = zip(*(columns[k] for k in names), strict=True)

    def fmt(v) -> str:
        if isinstance(v, str | np.str_):
            return str(v)
        if isinstance(v, int | np.integer):
            return str(int(v))
        return f"{float(v):.10g}"

    def write(tmp: Path) -> None:
        with open(tmp, "w") as f:
            f.write(",".join(names) + "\n")
            for row in rows:
                f.write(",".join(fmt(v) for v in row) + "\n")

    _atomic(Path(path), write)


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    return obj


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    def write(tmp: Path) -> None:
        with open(tmp, "w") as f:
            json.dump(_jsonable(dict(data)), f, indent=2)
            f.write("\n")

    _atomic(Path(path), write)


def save_checkpoint(path: Path, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]):
    """Particle arrays, recorded time series and a JSON header in one .npz file."""

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez(f, __meta__=np.array(json.dumps(_jsonable(dict(meta)))), **arrays)

    _atomic(Path(path), write)


def _load(path: Path, arrays: bool) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    try:
        with np.load(path, allow_pickle=False) as data:
            out = {k: data[k] for k in data.files if k != "__meta__"} if arrays else {}
            meta = json.loads(str(data["__meta__"]))
        if not isinstance(meta, dict):
            raise ValueError("its header is not a JSON object")
    except FileNotFoundError:
        raise
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
        size = path.stat().st_size if path.exists() else 0
        raise CheckpointError(
            f"checkpoint {path} cannot be read ({size} bytes; {type(err).__name__}: {err}): "
            "it is left as it is; restore it from a copy, or start the run over with --force "
            "(which replaces the whole directory)") from None
    return out, meta


def load_checkpoint(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Arrays and header of a checkpoint; CheckpointError, naming it, if it is unreadable."""
    return _load(Path(path), arrays=True)


def load_meta(path: Path) -> dict[str, Any]:
    """A checkpoint's header alone (the arrays are not read)."""
    return _load(Path(path), arrays=False)[1]


def read_summary(path: Path) -> dict[str, Any] | None:
    """A summary.json's content, or None if it is missing or unreadable (truncated)."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def stored_value(stored: Mapping[str, Any], group: str, key: str) -> Any:
    """A stored run's parameter; one added to the code since takes its value of before."""
    from .params import ADDED_LATER

    values = stored.get(group, {})
    if key in values:
        return values[key]
    return ADDED_LATER.get(group, {}).get(key, MISSING)


MISSING = object()


def first_difference(stored: Mapping[str, Any], now: Mapping[str, Any],
                     allowed: frozenset[str] = frozenset()) -> str | None:
    """The first parameter (not in allowed) whose value now differs from a stored run's, as
    "parameter k = now differs from the checkpoint's stored"; None if none does."""
    now = json.loads(json.dumps(now))
    for group, values in now.items():
        for k in sorted(set(values) | set(stored.get(group, {}))):
            was = stored_value(stored, group, k)
            if k not in allowed and values.get(k) != was:
                had = "none" if was is MISSING else repr(was)
                return f"parameter {k} = {values.get(k)!r} differs from the checkpoint's {had}"
    return None


def same_parameters(stored: Mapping[str, Any], now: Mapping[str, Any]) -> bool:
    """Whether a stored run's parameters are these (JSON-normalised; see stored_value)."""
    now = json.loads(json.dumps(now))
    if set(stored) != set(now):
        return False
    return all(set(stored[g]) <= set(now[g])
               and all(stored_value(stored, g, k) == v for k, v in now[g].items())
               for g in now)


def can_resume(out: Path, parameters: Mapping[str, Any]) -> bool:
    """Whether the run directory holds an unfinished run (a checkpoint, and a summary that is
    missing, unreadable, "interrupted" or "running": a killed run's) with exactly these
    parameters, so that it can continue. An unreadable checkpoint raises CheckpointError."""
    ckpt, summary = out / CHECKPOINT, out / SUMMARY
    if not ckpt.exists():
        return False
    s = read_summary(summary) if summary.exists() else None
    if s is not None and s.get("status") not in ("interrupted", "running"):
        return False
    return same_parameters(load_meta(ckpt).get("parameters", {}), parameters)

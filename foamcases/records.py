"""A case's JSON records (case.json, run.json): a damaged one is named, not a traceback; a
record is written whole or not at all (a temporary file renamed over it)."""

from __future__ import annotations

import json
import os
from pathlib import Path


class RecordError(ValueError):
    """A record that cannot be read; the message names the file and what is wrong, why
    what is wrong alone (for a caller that names the file its own way)."""

    def __init__(self, message: str, why: str | None = None):
        super().__init__(message)
        self.why = why or message


def read_record(path: Path) -> dict:
    path = Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise RecordError(f"{path} is damaged (not UTF-8 text): restore it from a copy, or "
                          "move it aside", why="not UTF-8 text") from None
    except OSError as exc:
        raise RecordError(f"{path} cannot be read: {exc.strerror}",
                          why=f"cannot be read: {exc.strerror}") from None
    try:
        data = json.loads(text)
    except ValueError as exc:
        where = (f" at line {exc.lineno}, column {exc.colno}"
                 if isinstance(exc, json.JSONDecodeError) else "")
        what = "empty" if not text.strip() else "not valid JSON"
        raise RecordError(f"{path} is damaged ({what}{where}): restore it from a copy, or "
                          "move it aside", why=f"{what}{where}") from None
    if not isinstance(data, dict):
        why = f"a JSON {type(data).__name__}, not an object"
        raise RecordError(f"{path} is damaged ({why}): restore it from a copy, or move it "
                          "aside", why=why)
    return data


def write_record(path: Path, data: dict) -> None:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with tmp.open("w") as fh:
            fh.write(json.dumps(data, indent=2) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise

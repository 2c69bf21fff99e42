"""foamcases' errors: a refused parameter (the spec and the mesh modules), a failed step (the
runner and the field mapping)."""

from __future__ import annotations

from pathlib import Path


class SpecError(ValueError):
    """A parameter out of its allowed range; the message names both."""


class RunError(RuntimeError):
    """A step failed; the message gives the reason and the log's path (and line)."""

    def __init__(self, reason: str, log: Path, line: int | None = None):
        where = f"{log}:{line}" if line else str(log)
        super().__init__(f"{reason} (see {where})")
        self.reason, self.log, self.line = reason, log, line

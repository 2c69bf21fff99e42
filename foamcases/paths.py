"""Paths OpenFOAM can take: its file names drop whitespace and quotes, so a case (or a
--map-from source) whose absolute path holds one cannot run."""

from __future__ import annotations

from pathlib import Path

from .spec import SpecError

# What OpenFOAM's fileName::valid refuses (besides whitespace).
FOAM_BAD_CHARS = "\"'"


def check_foam_path(path: Path | str, what: str) -> Path:
    """The resolved path; SpecError naming what and the character when OpenFOAM cannot take
    it (blockMesh then fails, or reads another directory)."""
    p = Path(path).expanduser().resolve()
    for ch in str(p):
        if ch.isspace() or ch in FOAM_BAD_CHARS or not ch.isprintable():
            raise SpecError(f"{what} {path}: its path {str(p)!r} holds {ch!r}, which "
                            "OpenFOAM cannot take in a path (it drops whitespace, quotes and "
                            "control characters); choose a path without them")
    return p

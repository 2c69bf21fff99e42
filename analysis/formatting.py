"""One way to print a measured value in a table: a missing (or non-finite) value as a word,
with its reason where it has one, so that no table shows a made-up number."""

from __future__ import annotations

import math
from numbers import Integral

import numpy as np


def fmt(v, nd: int = 3, why: str | None = None, missing: str = "null") -> str:
    """A number to nd significant digits, an integer or a text as it is; None or a
    non-finite number as ``missing`` ("null" in the report, "n/a" in the study), followed by
    ``why`` in brackets where given."""
    if v is None or (isinstance(v, (float, np.floating)) and not math.isfinite(v)):
        return f"{missing} ({why})" if why else missing
    if isinstance(v, (str, Integral)):
        return str(v)
    return f"{v:.{nd}g}"

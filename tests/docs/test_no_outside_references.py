"""Code and docs cite what a reader has: no section of an outside specification, no issue
number and no numbered round of work (the history is CHANGELOG.md's)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TREES = ("foamcases", "analysis", "hrsph_ref", "outdirs", "study", "tests", "benchmarks",
         "experiments", "docs", "templates", ".ci")
FILES = ("README.md", "Makefile", "pyproject.toml")
TEXT = {".py", ".md", ".csv", ".json", ".txt", ".toml", ".sh", ".C", ".H", ".in", ""}
# built from pieces so that this file does not match itself
PATTERN = re.compile(r"\b" + "SP" + r"EC\b|\b[Ii]ssue[s]? (?:#|no\. )?[0-9]|\b[Ss]" + "ession"
                     + r"[s]? [0-9]")


def _files():
    for tree in TREES:
        for p in sorted((ROOT / tree).rglob("*")):
            if p.is_file() and p.suffix in TEXT and "__pycache__" not in p.parts \
                    and p.stat().st_size < 2_000_000:
                yield p
    for name in FILES:
        yield ROOT / name


def test_no_specification_sections_issue_numbers_or_numbered_rounds():
    hits = []
    n = 0
    for p in _files():
        n += 1
        try:
            text = p.read_text()
        except UnicodeDecodeError:
            continue
        for i, line in enumerate(text.splitlines(), 1):
            if PATTERN.search(line):
                hits.append(f"{p.relative_to(ROOT)}:{i}: {line.strip()[:100]}")
    assert n > 300  # the walk found the tree
    assert not hits, "\n".join(hits)


def test_the_pattern_finds_what_it_is_for():
    for bad in ("SP" + "EC A.3", "iss" + "ue 7", "Iss" + "ue #12", "S" + "ession 7",
                "s" + "essions 3"):
        assert PATTERN.search(bad), bad
    for fine in ("the specification", "a session's lock", "ISSUES", "respect"):
        assert not PATTERN.search(fine), fine

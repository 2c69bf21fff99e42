"""benchmarks/results/README.md indexes every committed result file by the command that
writes it."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("results_index",
                                              ROOT / "benchmarks" / "results_index.py")
ri = importlib.util.module_from_spec(spec)
sys.modules["results_index"] = ri  # its dataclasses look their module up while being made
spec.loader.exec_module(ri)


def test_the_committed_index_is_current():
    assert ri.main(["--check"]) == 0


def test_every_file_has_exactly_one_entry():
    names = ri.committed()
    by, none, many = ri.assign(names)
    assert len(names) > 200 and not none and not many
    assert sum(len(v) for v in by.values()) == len(names)
    # the commands name scripts that exist
    for e in ri.ENTRIES:
        script = e.command.split()[1]
        assert (ROOT / script).is_file(), e.command


def test_a_file_without_an_entry_is_refused_by_name(tmp_path):
    (tmp_path / "foamcases_cost.csv").write_text("x\n")
    (tmp_path / "stray_result.csv").write_text("x\n")
    with pytest.raises(SystemExit, match="stray_result.csv: no entry"):
        ri.render(tmp_path)
    (tmp_path / "stray_result.csv").unlink()
    assert "`foamcases_cost.csv`" in ri.render(tmp_path)

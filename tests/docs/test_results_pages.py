"""The results pages in docs/ are what the committed results give, and the docs hold no history."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
# Pages that other parts of the project write; the README and docs link them before they exist.


def _make_results():
    spec = importlib.util.spec_from_file_location("make_results", DOCS / "make_results.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _pages() -> list[Path]:
    return [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]


def test_results_pages_are_what_the_results_give():
    assert _make_results().main(["--check"]) == 0


def test_every_placeholder_is_filled():
    mod = _make_results()
    for page, text in mod.build().items():
        assert "@{" not in text, page


def test_a_table_number_is_the_json_value():
    mod = _make_results()
    r = mod.Results()
    text = (DOCS / "results-hrsph.md").read_text()
    row = next(s for s in text.splitlines() if s.startswith("| hrSPH 128^3 |"))
    assert f"{r.tg3d('tg3d_sph_128').E_err_max * 100:.1f} %" in row
    row = next(s for s in text.splitlines() if s.startswith("| 200 | 0.02 |"))
    assert f"{r.pen('cyl_re1_200').drag_coefficient:.2f}" in row


@pytest.mark.parametrize("page", _pages(), ids=lambda p: p.name)
def test_docs_hold_no_history(page):
    text = page.read_text()
    assert not re.search(r"ession[s]? [0-9]", text, re.IGNORECASE), page
    assert not re.search(r"\bS[P]EC\b", text), page  # a specification's section named
    for phrase in ("since fixed", "the next issue", "was not converged then"):
        assert phrase not in text, (page, phrase)


@pytest.mark.parametrize("page", _pages(), ids=lambda p: p.name)
def test_relative_links_exist(page):
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
        if re.match(r"[a-z]+://", target):
            continue
        path = (page.parent / target).resolve()
        assert path.exists(), (page.name, target)


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


@pytest.mark.parametrize("page", _pages(), ids=lambda p: p.name)
def test_anchors_exist(page):
    for target, anchor in re.findall(r"\]\(([^)#\s]*)#([^)\s]+)\)", page.read_text()):
        path = (page.parent / target).resolve() if target else page
        if not path.exists() or path.suffix != ".md":
            continue
        slugs = {_slug(s.lstrip("#")) for s in path.read_text().splitlines()
                 if s.startswith("#")}
        assert anchor in slugs, (page.name, target, anchor)


def test_the_doem_engine_table_gives_each_runs_numbers():
    mod = _make_results()
    r = mod.Results()
    run = {"setup": {"mesh": "coarse", "np": 1, "T_1": 16.0, "T_2": 19.0, "source": "tiny100",
                     "source_T": 15.0},
           "swirl_number": [0.2, 0.181, 0.182, 0.183, 0.184, 0.185, 0.186],
           "swirl_number_sem": [0.001, 0.002, 0.002, 0.002, 0.002, 0.002, float("nan")],
           "mean": {"kMean": 1.5e-3}, "Ck_mean": 0.031, "Ck_std": 0.004, "Ce_mean": -0.25,
           "Ce_std": 0.05, "Ck_negative_fraction": 0.0, "Ce_negative_fraction": 0.75}
    r.doem_engine = {"runs": {"DOEM": run, "DOEMvw": {**run, "Ce_mean": 0.03}},
                     "against_DOEM": {"DOEMvw": {"max_abs_dS": 0.0125, "max_abs_dS_over_sem": 4.4,
                                                 "kMean_ratio": 0.8}}}
    text = r.table("doem_engine")
    row = next(s for s in text.splitlines() if s.startswith("| DOEM |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == "0.181 ± 0.002" and cells[6] == "0.186"  # no error: the value alone
    assert cells[7] == "0.0015" and cells[8] == "0.031 ± 0.004" and cells[11] == "75 %"
    assert "| DOEMvw | 0.013 | 4.4 | 0.8 |" in text
    assert "averaged over T = 16..19" in text

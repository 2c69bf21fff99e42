"""What the study keeps of a run (study/publish.py): scalars and series, the figures the README
shows, under about 200 kB; the committed runs are as the rules leave them."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from outdirs import OutDirError
from study import make_report, publish

STUDY = Path(publish.__file__).resolve().parent
PUBLISHED = publish.published(STUDY / "runs")


@pytest.mark.skipif(not PUBLISHED, reason="no study run committed yet")
def test_committed_runs_are_as_the_rules_leave_them():
    assert publish.main(["--check"]) == 0
    for d in PUBLISHED:
        assert publish.size(d) < 1.25 * publish.BUDGET, d


def test_every_link_of_the_study_readme_exists():
    readme = STUDY / "README.md"
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", readme.read_text()):
        if not re.match(r"[a-z]+://", target):
            assert (readme.parent / target).exists(), target


def _figure(path: Path, width: int = 1200) -> None:
    rng = np.random.default_rng(0)
    x = np.linspace(0, 1, width)
    img = np.stack([np.outer(np.linspace(0, 1, 120), x)] * 3, axis=-1) * 255
    img[::7, ::5] = rng.integers(0, 255, img[::7, ::5].shape)
    Image.fromarray(img.astype(np.uint8)).save(path)


def _as_analysed(tmp_path: Path, kind: str = "main") -> tuple[Path, dict]:
    """A committed run's records and profiles with what the analysis report writes besides:
    every figure, a report.md linking them, a monitor series with a row per step."""
    src = STUDY / "runs" / "tiny" / "open100_LDOEM"
    d = tmp_path / "open100_LDOEM"
    shutil.copytree(src, d)
    names = [f"open100_LDOEM_{k}.png" for k in ("meridional_UMean", "meridional_U",
                                               "streamlines", "meridional_vorticity",
                                               "monitor", "planes_pope_M", "pod")]
    names += ["profiles.png", "swirl.png", "wall_layer.png"]
    for n in names:
        _figure(d / n)
    figs = "".join(f"![caption {n}]({n})\n\n*caption {n}*\n\n" for n in names)
    (d / "report.md").write_text(f"# Report\n\n## Figures\n\n{figs}")
    t = 20 + np.arange(6000) * 4e-4
    rows = "\n".join(f"{x:.8g},{np.sin(x):.8g},{np.cos(x):.8g},1.2345678" for x in t)
    (d / "open100_LDOEM_monitor_U.csv").write_text(f"T,Ux,Uy,Uz\n{rows}\n")
    record = {"name": "open100_LDOEM", "kind": kind}
    return d, record


def test_trim_keeps_what_the_readme_needs_and_drops_the_rest(tmp_path):
    d, record = _as_analysed(tmp_path)
    before = make_report.load_runs(tmp_path)["open100_LDOEM"]
    publish.trim(d, record)
    assert sorted(p.name for p in d.glob("*.png")) == [
        "open100_LDOEM_meridional_UMean.png", "open100_LDOEM_meridional_vorticity.png",
        "open100_LDOEM_streamlines.png"]
    for p in d.glob("*.png"):
        assert Image.open(p).width <= 1200
    md = (d / "report.md").read_text()
    linked = re.findall(r"\]\(([^)]+)\)", md)
    assert sorted(linked) == sorted(p.name for p in d.glob("*.png"))
    assert publish.LEFT_OUT in md and "caption profiles.png" not in md
    rows = (d / "open100_LDOEM_monitor_U.csv").read_text().splitlines()
    assert rows[0] == "T,Ux,Uy,Uz" and len(rows) - 1 == 600
    assert record["monitor_csv_every_nth_step"] == 10
    assert rows[1] == "20,0.9129,0.4081,1.235"
    # what the README reads of the run is what it was (the profiles to 6 digits)
    after = make_report.load_runs(tmp_path)["open100_LDOEM"]
    assert after.summary == before.summary
    for k, prof in before.profiles.items():
        for a, b in zip(prof, after.profiles[k], strict=True):
            np.testing.assert_allclose(b, a, rtol=1e-5, atol=1e-9)
    # the rules applied again change nothing
    files = {p.name: p.read_bytes() for p in d.iterdir()}
    publish.trim(d, record)
    assert {p.name: p.read_bytes() for p in d.iterdir()} == files
    assert record["monitor_csv_every_nth_step"] == 10


def test_a_run_outside_the_readme_tables_keeps_no_figure(tmp_path):
    d, record = _as_analysed(tmp_path, kind="ladder")
    publish.trim(d, record)
    assert list(d.glob("*.png")) == []
    assert "![" not in (d / "report.md").read_text()


def test_republish_replaces_a_study_run_only_and_once(tmp_path, capsys):
    results = tmp_path / "runs"
    d, record = _as_analysed(results / "tiny")
    (d / "study_run.json").write_text(json.dumps(record))
    assert publish.main(["--results", str(results), "--check"]) == 1
    assert publish.main(["--results", str(results)]) == 0
    assert "tiny/open100_LDOEM:" in capsys.readouterr().out
    assert publish.main(["--results", str(results), "--check"]) == 0
    assert json.loads((d / "study_run.json").read_text())["monitor_csv_every_nth_step"] == 10
    assert publish.republish(d) is False  # nothing left to change: nothing written
    assert sorted(p.name for p in results.joinpath("tiny").iterdir()) == ["open100_LDOEM"]
    mine = tmp_path / "mine"
    shutil.copytree(d, mine)
    (mine / "study_run.json").unlink()
    with pytest.raises(OutDirError):
        publish.republish(mine)

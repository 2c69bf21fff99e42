"""Grid convergence index (Celik et al. 2008) on series of known order and limit, the paper's
own example, the refusals, and the committed coarse mesh ladder of the study."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from analysis.__main__ import main
from analysis.convergence import ConvergenceError, series, triplet
from analysis.convergence_report import Level, analyse, check_levels, flatten, load_level

RUNS = Path(__file__).resolve().parents[2] / "study" / "runs" / "coarse"
LADDER = ("ladder_n7", "ladder_n10", "open100_LDOEM", "ladder_n20")


def power(h, limit, C, p, sign=1.0):
    """phi = limit + C h^p, with the sign alternating from level to level when sign < 0."""
    return tuple(limit + C * (sign ** i) * x**p for i, x in enumerate(h))


def test_celik_paper_example():
    # Celik et al. 2008, Table 1, phi = the reattachment length: r21 = 1.5, r32 = 1.333
    t = triplet((1.0, 1.5, 2.0), (6.063, 5.972, 5.863))
    assert t.status == "monotone" and not t.flags
    assert t.p == pytest.approx(1.53, abs=0.005)
    assert t.phi_ext == pytest.approx(6.1685, abs=5e-4)
    assert t.e_a == pytest.approx(0.015, abs=5e-4)
    assert t.e_ext == pytest.approx(0.017, abs=5e-4)
    assert t.gci_fine == pytest.approx(0.022, abs=5e-4)


@pytest.mark.parametrize("h", [(0.1, 0.14, 0.196), (0.1, 0.15, 0.2), (0.05, 0.08, 0.1)])
@pytest.mark.parametrize("p", [1.0, 2.0, 3.2])
def test_monotone_series_recovers_order_and_limit(h, p):
    phi = power(h, 0.3, 0.8, p)
    t = triplet(h, phi)
    assert t.status == "monotone" and t.p == pytest.approx(p, rel=1e-8)
    assert t.phi_ext == pytest.approx(0.3, rel=1e-9)
    # exact power law: the true error of phi_1 is e_a / (r^p - 1), so GCI = 1.25 times it
    assert t.gci_fine == pytest.approx(1.25 * abs(phi[0] - 0.3) / abs(phi[0]), rel=1e-8)
    assert t.e_ext == pytest.approx(abs(phi[0] - 0.3) / 0.3, rel=1e-8)
    ratio_flags = [f for f in t.flags if "ratio" in f]
    assert bool(ratio_flags) == (min(h[1] / h[0], h[2] / h[1]) < 1.3)


def test_oscillatory_series_is_flagged_with_its_order_and_a_range_bound():
    h = (0.1, 0.15, 0.2)
    phi = power(h, 1.0, 0.5, 2.0, sign=-1.0)  # phi_1 above, phi_2 below, phi_3 above
    t = triplet(h, phi)
    assert t.status == "oscillatory" and any("oscillatory" in f for f in t.flags)
    assert t.p == pytest.approx(2.0, rel=1e-8)  # Celik's iteration with s = -1
    celik = 1.25 * abs(phi[0] - phi[1]) / abs(phi[0]) / ((h[1] / h[0]) ** 2 - 1)
    data_range = 3 * (max(phi) - min(phi)) / abs(phi[0])
    assert t.gci_fine == pytest.approx(max(celik, data_range), rel=1e-10)
    # a bound: the finest level's true error is inside the GCI band
    assert abs(phi[0] - 1.0) / abs(phi[0]) <= t.gci_fine


@pytest.mark.parametrize("p", [0.3, 6.0])
def test_order_out_of_range_is_flagged_and_the_gci_is_the_larger(p):
    h = (0.1, 0.15, 0.2)
    phi = power(h, 2.0, 3.0, p)
    t = triplet(h, phi)
    assert t.p == pytest.approx(p, rel=1e-8)
    assert any("outside 0.5-4" in f for f in t.flags)
    r = h[1] / h[0]
    e_a = abs(phi[0] - phi[1]) / phi[0]
    celik = 1.25 * e_a / (r**p - 1)
    formal = 3.0 * e_a / (r**2 - 1)
    assert t.gci_fine == pytest.approx(max(celik, formal), rel=1e-10)
    assert t.gci_fine == pytest.approx(celik if p < 0.5 else formal, rel=1e-10)
    assert abs(phi[0] - 2.0) / phi[0] <= t.gci_fine


def test_undefined_where_a_level_has_no_value_or_two_agree():
    h = (0.1, 0.15, 0.2)
    t = triplet(h, (0.8, 0.4, None), absent="no separation zone")
    assert t.status == "undefined" and t.gci_fine is None and t.p is None
    assert t.reason == "level 3: no separation zone"
    t = triplet(h, (None, 2.0, 1.0), absent="no vortex core found by the fit")
    assert t.status == "undefined" and "level 1" in t.reason
    t = triplet(h, (1.0, 1.0, 0.9))
    assert t.status == "undefined" and "same value" in t.reason
    t = triplet(h, (0.0, 0.1, 0.3))
    assert t.status == "undefined" and "phi_1 = 0" in t.reason


def test_sampling_error_above_a_difference_gives_no_order():
    h = (0.1, 0.15, 0.2)
    phi = (0.200, 0.203, 0.180)
    t = triplet(h, phi, sem=(0.003, 0.003, 0.004))
    assert t.status == "not resolved by sampling" and t.p is None and t.gci_fine is None
    assert "0.00424" in t.reason  # hypot(0.003, 0.003): the difference's standard error
    assert t.sampling_rel == pytest.approx(0.003 / 0.2)
    # the same values with a tenth of the error: resolved, an order
    t = triplet(h, phi, sem=(0.0003, 0.0003, 0.0004))
    assert t.status == "oscillatory" and t.p is not None


def test_more_levels_give_every_consecutive_triplet():
    h = [0.05, 0.075, 0.1, 0.14]
    phi = list(power(h, 1.0, 2.0, 2.0))
    trips = series(h, phi)
    assert [t.h for t in trips] == [tuple(h[:3]), tuple(h[1:])]
    assert all(t.p == pytest.approx(2.0, rel=1e-8) for t in trips)
    with pytest.raises(ConvergenceError, match="need at least 3"):
        series(h[:2], phi[:2])


def _level(name, cells, **kw):
    s = {"opening": 1.0, "model": "LDOEM", "Re": 1e5, "cells": cells, "fluid_volume": 48.2,
         "planes_z_over_R": [0.0, 1.72], **kw}
    return Level(name, Path(name), s, cells, 48.2)


def test_levels_refused_by_name():
    a, b, c = _level("a", 1000), _level("b", 3000), _level("c", 9000)
    with pytest.raises(ConvergenceError, match="need at least 3"):
        check_levels([a, b])
    with pytest.raises(ConvergenceError, match="b, d have the same cell count"):
        check_levels([a, b, _level("d", 3000)])
    odd = _level("e", 27000)
    odd.summary["model"] = "OEM"
    with pytest.raises(ConvergenceError, match="model differs"):
        check_levels([a, b, odd])
    assert [lv.name for lv in check_levels([a, c, b])] == ["c", "b", "a"]


def test_flatten_names_measures_and_their_standard_errors():
    s = {"planes_z_over_R": [0, 1], "swirl_number": [0.2, 0.3],
         "swirl_number_sem": {"sem": [0.01, 0.02], "samples": 12},
         "lamb_oseen": {"z1": {"Omega": 2.0, "c": 0.3, "rms": 0.1, "Omega_stderr": 0.1,
                               "c_stderr": 0.02}, "z3": None},
         "separation_length_over_R": 0.4, "cells": 10, "notes": {}, "better_fit": {"z1": "x"},
         "new_measure": {"z1": 5.0}}
    f = flatten(s)
    assert f["swirl_number.z1"] == (0.3, 0.02)
    assert f["lamb_oseen.z1.Omega"] == (2.0, 0.1) and f["lamb_oseen.z1.c"] == (0.3, 0.02)
    assert f["lamb_oseen.z3"] == (None, None)
    assert f["new_measure.z1"] == (5.0, None) and f["separation_length_over_R"] == (0.4, None)
    assert not any(k.startswith(("cells", "notes", "better_fit", "swirl_number_sem"))
                   or k.endswith(("rms", "_stderr")) for k in f)


def _report_dir(root: Path, name: str, cells: int, S: float, sem: float, L: float) -> Path:
    d = root / name
    d.mkdir()
    s = {"opening": 1.0, "model": "LDOEM", "Re": 1e5, "cells": cells, "fluid_volume": 48.2,
         "planes_z_over_R": [0.0], "swirl_number": [S], "swirl_number_sem": {"sem": [sem]},
         "separation_length_over_R": L, "notes": {}}
    (d / "summary.json").write_text(json.dumps({name: s}))
    return d


def test_command_writes_table_json_and_a_figure_per_measure(tmp_path, capsys):
    cells = (64000, 27000, 8000)
    S = dict(zip(cells, power([(48.2 / n) ** (1 / 3) for n in cells], 0.25, -4.0, 2.0),
                 strict=True))
    L = {64000: 0.9, 27000: 0.6, 8000: 0.0}
    dirs = [_report_dir(tmp_path, f"n{n}", n, S[n], 1e-5, L[n]) for n in (8000, 64000, 27000)]
    out = tmp_path / "conv"
    assert main(["convergence", *map(str, dirs), "--out", str(out)]) == 0
    res = json.loads((out / "convergence.json").read_text())
    assert [lv["name"] for lv in res["levels"]] == ["n64000", "n27000", "n8000"]
    t = res["measures"]["swirl_number.z0"]["triplets"][0]
    assert t["p"] == pytest.approx(2.0, rel=1e-6) and t["phi_ext"] == pytest.approx(0.25)
    sep = res["measures"]["separation_length_over_R"]["triplets"][0]
    assert sep["status"] == "undefined" and sep["reason"] == "level 3: no separation zone"
    md = (out / "convergence.md").read_text()
    assert "| swirl_number.z0 |" in md and "level 3: no separation zone" in md
    figs = sorted(p.name for p in (out / "figures").iterdir())
    assert figs == ["separation_length_over_R.png", "swirl_number.z0.png"]
    assert all((out / "figures" / f).read_bytes()[:4] == b"\x89PNG" for f in figs)
    # its own output is replaced with --force; a directory of the user's never
    assert main(["convergence", *map(str, dirs), "--out", str(out)]) == 2
    assert main(["convergence", *map(str, dirs), "--out", str(out), "--force"]) == 0
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    assert main(["convergence", *map(str, dirs), "--out", str(mine), "--force"]) == 2
    assert (mine / "notes.txt").read_text() == "keep"
    err = capsys.readouterr().err
    assert "not an analysis report" in err
    assert main(["convergence", *map(str, dirs[:2]), "--out", str(tmp_path / "x")]) == 2
    assert "need at least 3" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.skipif(not all((RUNS / n / "summary.json").exists() for n in LADDER),
                    reason="the coarse ladder is not committed")
def test_committed_coarse_ladder():
    res = analyse([load_level(RUNS / n) for n in LADDER])
    names = [lv["name"] for lv in res["levels"]]
    assert names == ["ladder_n20", "open100_LDOEM", "ladder_n10", "ladder_n7"]
    cells = [json.loads((RUNS / n / "summary.json").read_text())[n]["cells"] for n in names]
    h = [lv["h"] for lv in res["levels"]]
    for i in range(3):  # r from the cell counts alone (one geometry): (N_fine / N_coarse)^(1/3)
        assert h[i + 1] / h[i] == pytest.approx((cells[i] / cells[i + 1]) ** (1 / 3))
    # S at z_1: the finer pair differs by less than its standard error: no order
    s = [json.loads((RUNS / n / "summary.json").read_text())[n] for n in names]
    t = res["measures"]["swirl_number.z1"]["triplets"][0]
    diff = abs(s[0]["swirl_number"][1] - s[1]["swirl_number"][1])
    se = math.hypot(s[0]["swirl_number_sem"]["sem"][1], s[1]["swirl_number_sem"]["sem"][1])
    assert diff < se and t["status"] == "not resolved by sampling"
    # the axial deficit: V_z at the profile point nearest the vortex axis over the profile's
    # maximum, read here straight from each level's committed profile CSV
    vz = res["measures"]["Vz_axis_over_max.z1"]["values"]
    for n, got in zip(names, vz, strict=True):
        c = np.genfromtxt(RUNS / n / f"{n}_profile_z1.csv", delimiter=",", names=True)
        want = c["Vz_over_Vb"][np.argmin(np.abs(c["x_over_R_shifted"]))] / c["Vz_over_Vb"].max()
        assert got == pytest.approx(want, rel=1e-12)
    assert vz[0] < 0.6 * vz[1]  # the deficit deepens from n = 14.5 to n = 20
    # no separation zone on n = 10: undefined
    sep = res["measures"]["separation_length_over_R"]["triplets"][0]
    assert sep["status"] == "undefined" and "level 3: no separation zone" == sep["reason"]


@pytest.mark.skipif(not all((RUNS / n / "summary.json").exists() for n in LADDER),
                    reason="the coarse ladder is not committed")
def test_docs_example_is_what_the_committed_ladder_gives():
    import importlib.util

    path = Path(__file__).resolve().parents[2] / "docs" / "make_convergence.py"
    spec = importlib.util.spec_from_file_location("make_convergence", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--check"]) == 0

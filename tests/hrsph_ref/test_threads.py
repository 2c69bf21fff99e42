"""Threads change the order of sums only: runs with 1 and 2 threads agree to round-off."""

import json

import numba
import numpy as np
import pytest
import scipy.fft

from hrsph_ref import threads
from hrsph_ref.__main__ import main

# the comparisons need 2 threads (CI: 2 cores); with one core they would compare 1 with 1
TWO = 2
needs_two = pytest.mark.skipif(threads.available() < 2, reason="one core: nothing to compare")


def test_use_threads_sets_numba_and_fft_and_restores():
    before = numba.get_num_threads()
    with threads.use_threads(1) as n:
        assert n == 1 and numba.get_num_threads() == 1 and scipy.fft.get_workers() == 1
    assert numba.get_num_threads() == before
    with threads.use_threads(None) as n:
        assert n == threads.available() == numba.get_num_threads()
        assert scipy.fft.get_workers() == n


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, 10_000])
def test_threads_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match=r"threads = .* is out of range: an integer in \[1, "):
        threads.check_threads(bad)


def test_cli_refuses_too_many_threads(tmp_path, capsys):
    assert main(["run", "taylor-green-3d", "--n", "8", "--out", str(tmp_path / "r"),
                 "--threads", str(threads.available() + 1)]) == 2
    assert "threads = " in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def _energy(path):
    return np.genfromtxt(path / "energy.csv", delimiter=",", names=True)


@needs_two
def test_hrsph_and_reference_agree_across_thread_counts(tmp_path):
    """3-D Taylor-Green 32^3 (32 768 particles: above the parallel threshold) for 20 steps,
    and its spectral reference: the energy histories with 1 and TWO threads agree to 1e-12
    of E(0) (measured: no difference in the digits written)."""
    for cmd in ("run", "reference"):
        runs = []
        for nt in (1, TWO):
            out = tmp_path / f"{cmd}{nt}"
            assert main([cmd, "taylor-green-3d", "--n", "32", "--t-end", "0.3", "--quiet",
                         "--threads", str(nt), "--out", str(out)]) == 0
            runs.append(_energy(out))
        a, b = runs
        assert len(a) == len(b) > 3
        np.testing.assert_allclose(b["E_k"], a["E_k"], rtol=0, atol=1e-12 * a["E_k"][0])
        s = json.loads((tmp_path / f"{cmd}1" / "summary.json").read_text())
        assert "threads" not in json.dumps(s["parameters"])  # not a property of the run

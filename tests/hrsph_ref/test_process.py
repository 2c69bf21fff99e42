"""Process settings of a long run: freed memory reused (glibc), SIGTERM as an interrupt (the
latter through the command line in test_cli)."""

import json
import subprocess
import sys

import pytest

PROBE = """
import json, resource, sys
import numpy as np
from hrsph_ref.process import keep_freed_memory
applied = keep_freed_memory() if sys.argv[1] == "keep" else False
x = np.ones(1 << 21)  # 16 MB: one field of a 128^3 mesh
for _ in range(3):  # the heap grows to what a step holds at once
    y = x * 2.0 + x
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    y = x * 2.0 + x  # two temporaries of 16 MB, freed each time, as in a step
print(json.dumps({"applied": applied, "sum": float(y.sum()),
                  "faults": resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before}))
"""


def _probe(mode: str) -> dict:
    out = subprocess.run([sys.executable, "-c", PROBE, mode], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_freed_memory_is_kept_for_reuse():
    # glibc's default hands the temporaries fresh pages that the kernel maps and zeroes (at
    # least one 2 MB huge page, 512 small ones without them, per 2 MB); kept, none.
    plain, keep = _probe("plain"), _probe("keep")
    assert plain["sum"] == keep["sum"] == 3 * (1 << 21)
    assert keep["applied"]
    assert plain["faults"] >= 20 * 8  # 20 steps of at least 8 fresh huge pages
    assert keep["faults"] < 20


def test_the_command_line_restores_the_callers_sigterm_handler(tmp_path):
    # main() turns SIGTERM into an interrupt for its run only: a caller (this test run)
    # keeps its own handler after it
    import signal

    from hrsph_ref.__main__ import main

    def mine(signum, frame):
        pass

    old = signal.signal(signal.SIGTERM, mine)
    try:
        assert main(["run", "taylor-green-2d", "--n", "8", "--t-end", "0.01", "--quiet",
                     "--out", str(tmp_path / "r")]) == 0
        assert signal.getsignal(signal.SIGTERM) is mine
    finally:
        signal.signal(signal.SIGTERM, old)

"""The environment OpenFOAM's binaries and Open MPI get from Python: the runner, the model
build, the tests and the benchmarks take it from here. Allrun, job.slurm and the Makefile set
the same variables in shell."""

from __future__ import annotations

import os
from collections.abc import Mapping

DEBIAN_PROJECT_DIR = "/usr/share/openfoam"  # Debian's binaries need WM_PROJECT_DIR here
FOAM_ENV = {
    "WM_PROJECT_DIR": DEBIAN_PROJECT_DIR,
    # Open MPI refuses root without these (CI runs as root).
    "OMPI_ALLOW_RUN_AS_ROOT": "1",
    "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
    # Two ranks on two cores: do not oversubscribe warnings, do not bind to busy cores.
    "OMPI_MCA_rmaps_base_oversubscribe": "1",
}


def foam_env(base: Mapping[str, str] | None = None, *, debian: bool = False) -> dict[str, str]:
    """A copy of base (os.environ by default) with FOAM_ENV's values where base has none.

    debian=True points WM_PROJECT_DIR at Debian's package even when base names another
    installation (the model build's Debian route, whose base has no wmake environment).
    """
    env = dict(os.environ if base is None else base)
    for k, v in FOAM_ENV.items():
        env.setdefault(k, v)
    if debian:
        env["WM_PROJECT_DIR"] = DEBIAN_PROJECT_DIR
    return env

"""Cost of building libengineLESModels and of a pisoFoam step with each LES model.

    python benchmarks/lesmodels_bench.py [--from-scratch] [--sizes 1,2]

--from-scratch deletes the cached OpenFOAM source tree and the installed library first, so
the build includes apt-get source, wmake's tools, the lnInclude folders and the compile (the
deb-src entry and APT's index, once added, are left in place). Then it times the cached no-op
call, and runs kEqn, dynamicKEqn, dynamicGlobalKEqn and mixedScale on the test case of
tests/foamcases/test_lesmodels.py (size 1: 24 x 12 x 12 = 3456 cells; size 2: twice as many
cells per direction), serial, reporting seconds per step (steps 10.. end, from pisoFoam's
ExecutionTime) and the ratio to kEqn. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # for the test module's case writer

from foamcases import build  # noqa: E402
from tests.foamcases import test_lesmodels as case_def  # noqa: E402


def time_build(from_scratch: bool) -> tuple[float | None, float]:
    scratch = None
    if from_scratch:
        shutil.rmtree(build.cache_dir(), ignore_errors=True)
        lib = build.library_file()
        lib.unlink(missing_ok=True)
        lib.with_name(lib.name + ".stamp").unlink(missing_ok=True)
        t0 = time.perf_counter()
        build.build_models()
        scratch = time.perf_counter() - t0
    else:
        build.build_models()
    t0 = time.perf_counter()
    build.build_models()
    return scratch, time.perf_counter() - t0


def time_models(size: int, workdir: Path, library: Path) -> dict[str, float]:
    nx, ny, nz = case_def.CELLS
    base = workdir / f"base{size}"
    case_def.write_base_case(base, library, (nx * size, ny * size, nz * size))
    root = workdir / f"size{size}"
    root.mkdir()
    return {m: case_def.run_model(base, root, m).seconds_per_step for m in case_def.MODEL_COEFFS}


def main(argv: list[str] | None = None) -> int:
    """0 when every run ended; 1 when the build or a run failed, 128 + the signal when
    interrupted."""
    try:
        return _main(argv)
    except (build.BuildError, AssertionError) as exc:  # the test module asserts a clean run
        print(f"error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}",
              file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"error: interrupted by {signal.Signals(signum).name}", file=sys.stderr)
        return 128 + signum


def _main(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--from-scratch", action="store_true")
    parser.add_argument("--sizes", default="1,2")
    args = parser.parse_args(argv)

    scratch, cached = time_build(args.from_scratch)
    if scratch is not None:
        print(f"build from scratch: {scratch:.1f} s")
    print(f"cached build_models() call: {cached:.2f} s")
    library = build.library_file()
    with tempfile.TemporaryDirectory(prefix="lesbench") as tmp:
        rows = []
        for size in (int(s) for s in args.sizes.split(",")):
            per_step = time_models(size, Path(tmp), library)
            n = 1
            for c in case_def.CELLS:
                n *= c * size
            for model, sec in per_step.items():
                rows.append((n, model, sec, sec / per_step["kEqn"]))
    print("\n| cells | model | s / step | relative to kEqn |\n|---|---|---|---|")
    for n, model, sec, rel in rows:
        print(f"| {n} | {model} | {sec * 1e3:.2f} ms | {rel:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The project's LES models (libengineLESModels) in the real pisoFoam, on a tiny graded box.

Each of kEqn (OEM), dynamicKEqn (LDOEM), dynamicGlobalKEqn (DOEMvw) and mixedScale (MSM) runs
60 pisoFoam steps on the same case. The DOEMvw coefficient and the MSM eddy viscosity are then
recomputed from the written fields by ofreference.py (an independent Python implementation of
the mesh geometry, the simple filter and the Gauss gradient) and compared to 1e-6.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from foamcases import build
from foamcases.build import BuildError, build_models
from foamcases.foamenv import foam_env

from . import ofreference as ofr

pytestmark = pytest.mark.openfoam

# The case: a 2 x 1 x 1 box, inlet at x = 0, outlet at x = 2, walls elsewhere, graded in all
# three directions (so cell volumes differ by a factor 15 and the volume weighting of the
# DOEMvw mean matters), started from a uniform stream plus random divergence-free Fourier modes
# so that the test-filter quantities are far from zero after a few dozen steps.
LX, LY, LZ = 2.0, 1.0, 1.0
CELLS = (24, 12, 12)  # 3456 cells
GRADING = (2.0, 3.0, 0.4)
NU = 1.0e-4
DT = 0.01
N_STEPS = 60
WRITE_EVERY = 30
FINAL_TIME = "0.6"
K_INIT, K_INLET = 1.0e-3, 1.0e-4
RTOL = 1.0e-6

MODEL_COEFFS = {
    "kEqn": "kEqnCoeffs { Ck 0.094; Ce 0.93; }",
    "dynamicKEqn": "dynamicKEqnCoeffs { filter simple; }",
    "dynamicGlobalKEqn": (
        "dynamicGlobalKEqnCoeffs { filter simple; Ck 0.094; Ce 1.048; writeFields true; }"
    ),
    "mixedScale": "mixedScaleCoeffs { Cm 0.06; alpha 0.5; filter simple; writeFields true; }",
}

HEADER = """FoamFile
{{
    version 2.0;
    format ascii;
    class {cls};
    object {obj};
}}
"""


def _write(path: Path, cls: str, obj: str, body: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER.format(cls=cls, obj=obj) + body)


def _foam_env() -> dict[str, str]:
    # Debian's binaries unless a wmake environment is active (as build_models chooses).
    return foam_env(debian=build.wmake_environment() is None)


def _run(app: str, case: Path) -> str:
    res = subprocess.run(
        [app, "-case", str(case)],
        env=_foam_env(),
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    log = res.stdout + res.stderr
    (case / f"log.{app}").write_text(log)
    assert res.returncode == 0 and "FOAM FATAL" not in log, f"{app} failed:\n{log[-3000:]}"
    return log


def write_base_case(case: Path, library: Path, cells: tuple[int, int, int] = CELLS) -> None:
    """Mesh (blockMesh) and initial fields of the test case; constant/turbulenceProperties
    is written per model by :func:`set_model`."""
    nx, ny, nz = cells
    gx, gy, gz = GRADING
    _write(case / "system/blockMeshDict", "dictionary", "blockMeshDict", f"""
convertToMeters 1;
vertices
(
    (0 0 0) ({LX} 0 0) ({LX} {LY} 0) (0 {LY} 0)
    (0 0 {LZ}) ({LX} 0 {LZ}) ({LX} {LY} {LZ}) (0 {LY} {LZ})
);
blocks ( hex (0 1 2 3 4 5 6 7) ({nx} {ny} {nz}) simpleGrading ({gx} {gy} {gz}) );
edges ();
boundary
(
    inlet {{ type patch; faces ((0 4 7 3)); }}
    outlet {{ type patch; faces ((2 6 5 1)); }}
    walls {{ type wall; faces ((1 5 4 0) (3 7 6 2) (0 3 2 1) (4 5 6 7)); }}
);
mergePatchPairs ();
""")
    _write(case / "system/controlDict", "dictionary", "controlDict", f"""
application pisoFoam;
startFrom startTime;
startTime 0;
stopAt endTime;
endTime {N_STEPS * DT:g};
deltaT {DT:g};
writeControl timeStep;
writeInterval {WRITE_EVERY};
purgeWrite 0;
writeFormat ascii;
writePrecision 17;
writeCompression off;
timeFormat general;
timePrecision 6;
runTimeModifiable false;
libs ("{library}");
""")
    _write(case / "system/fvSchemes", "dictionary", "fvSchemes", """
ddtSchemes { default backward; }
gradSchemes { default Gauss linear; }
divSchemes
{
    default none;
    div(phi,U) Gauss linear;
    div(phi,k) Gauss limitedLinear 1;
    div((nuEff*dev2(T(grad(U))))) Gauss linear;
}
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
""")
    _write(case / "system/fvSolution", "dictionary", "fvSolution", """
solvers
{
    p { solver GAMG; smoother GaussSeidel; tolerance 1e-8; relTol 0.01; }
    pFinal { $p; relTol 0; }
    "(U|k)" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-9; relTol 0; }
}
PISO { nCorrectors 2; nNonOrthogonalCorrectors 0; }
""")
    _write(case / "constant/transportProperties", "dictionary", "transportProperties",
           f"transportModel Newtonian;\nnu {NU:g};\n")
    _run("blockMesh", case)

    mesh = ofr.read_mesh(case)
    u0 = initial_velocity(mesh.C)
    vals = "\n".join(f"({u[0]:.17g} {u[1]:.17g} {u[2]:.17g})" for u in u0)
    _write(case / "0/U", "volVectorField", "U", f"""
dimensions [0 1 -1 0 0 0 0];
internalField nonuniform List<vector> {len(u0)}
(
{vals}
);
boundaryField
{{
    inlet {{ type fixedValue; value uniform (1 0 0); }}
    outlet {{ type zeroGradient; }}
    walls {{ type noSlip; }}
}}
""")
    _write(case / "0/p", "volScalarField", "p", """
dimensions [0 2 -2 0 0 0 0];
internalField uniform 0;
boundaryField
{
    inlet { type zeroGradient; }
    outlet { type fixedValue; value uniform 0; }
    walls { type zeroGradient; }
}
""")
    _write(case / "0/k", "volScalarField", "k", f"""
dimensions [0 2 -2 0 0 0 0];
internalField uniform {K_INIT:g};
boundaryField
{{
    inlet {{ type fixedValue; value uniform {K_INLET:g}; }}
    outlet {{ type zeroGradient; }}
    walls {{ type fixedValue; value uniform 0; }}
}}
""")
    _write(case / "0/nut", "volScalarField", "nut", """
dimensions [0 2 -1 0 0 0 0];
internalField uniform 0;
boundaryField
{
    inlet { type calculated; value uniform 0; }
    outlet { type calculated; value uniform 0; }
    walls { type calculated; value uniform 0; }
}
""")


def initial_velocity(centres: np.ndarray, seed: int = 1912) -> np.ndarray:
    """(1, 0, 0) plus 16 random Fourier modes with amplitude normal to the wave vector
    (each divergence-free), wavelengths 0.2 to 0.8, rms 0.3."""
    rng = np.random.default_rng(seed)
    up = np.zeros_like(centres)
    for _ in range(16):
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        kvec = direction * 2.0 * np.pi / rng.uniform(0.2, 0.8)
        amp = rng.normal(size=3)
        amp -= amp.dot(direction) * direction
        up += amp * np.cos(centres @ kvec + rng.uniform(0, 2 * np.pi))[:, None]
    up *= 0.3 / np.sqrt(np.mean(np.sum(up**2, axis=1)))
    return np.array([1.0, 0.0, 0.0]) + up


def set_model(case: Path, model: str) -> None:
    _write(case / "constant/turbulenceProperties", "dictionary", "turbulenceProperties", f"""
simulationType LES;
LES
{{
    LESModel {model};
    turbulence on;
    printCoeffs on;
    delta cubeRootVol;
    cubeRootVolCoeffs {{ deltaCoeff 1; }}
    {MODEL_COEFFS[model]}
}}
""")


@dataclass(frozen=True)
class Run:
    case: Path
    log: str
    steps: int
    seconds_per_step: float


def run_model(base: Path, root: Path, model: str) -> Run:
    case = root / model
    shutil.copytree(base, case)
    set_model(case, model)
    log = _run("pisoFoam", case)
    exec_times = [float(x) for x in re.findall(r"ExecutionTime = (\S+) s", log)]
    steps = len(re.findall(r"^Time = ", log, flags=re.M))
    # skip the first steps (start-up, first-touch allocation) in the cost per step
    per_step = (exec_times[-1] - exec_times[9]) / (len(exec_times) - 10)
    return Run(case=case, log=log, steps=steps, seconds_per_step=per_step)


# ---------------------------------------------------------------------------------------------
# Fixtures


@pytest.fixture(scope="module")
def library() -> Path:
    # A missing prerequisite (no apt-get source, no compiler) must fail here, never skip.
    try:
        return build_models(log=lambda _msg: None)
    except BuildError as exc:
        pytest.fail(f"building libengineLESModels.so failed: {exc}")


@pytest.fixture(scope="module")
def base_case(tmp_path_factory: pytest.TempPathFactory, library: Path) -> Path:
    base = tmp_path_factory.mktemp("lesmodels") / "base"
    write_base_case(base, library)
    return base


@pytest.fixture(scope="module")
def runs(base_case: Path) -> dict[str, Run]:
    return {model: run_model(base_case, base_case.parent, model) for model in MODEL_COEFFS}


@pytest.fixture(scope="module")
def mesh(runs: dict[str, Run]) -> ofr.Mesh:
    return ofr.read_mesh(runs["kEqn"].case)


# ---------------------------------------------------------------------------------------------
# The build


def test_library_installed_where_library_file_says(library: Path) -> None:
    assert library == build.library_file()
    assert library.is_absolute() and library.is_file()
    assert library.name == "libengineLESModels.so"


def test_second_build_is_a_cached_no_op(library: Path) -> None:
    messages: list[str] = []
    t0 = time.monotonic()
    assert build_models(log=messages.append) == library
    assert time.monotonic() - t0 < 5.0
    assert any("nothing to do" in m for m in messages), messages


def test_version_mismatch_is_a_clear_error(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(build, "OPENFOAM_API", "2312")
    assert build.main([]) == 2
    err = capsys.readouterr().err
    assert "OpenFOAM API 1912" in err and "v2312" in err and "Traceback" not in err


def test_missing_openfoam_is_a_clear_error(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setattr(build, "DEBIAN_SOLVER", str(tmp_path / "no-pisoFoam"))
    assert build.main(["build-models"]) == 2
    assert "OpenFOAM is not installed" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# Every model runs and stays finite


@pytest.mark.parametrize("model", list(MODEL_COEFFS))
def test_model_runs_50_steps_with_finite_fields(runs: dict[str, Run], model: str) -> None:
    run = runs[model]
    assert f"Selecting LES turbulence model {model}" in run.log
    assert run.steps >= 50
    written = sorted(p.name for p in run.case.iterdir() if re.fullmatch(r"[0-9.e+-]+", p.name))
    assert FINAL_TIME in written
    mesh = ofr.read_mesh(run.case)
    for tdir in written[1:]:
        for path in (run.case / tdir).iterdir():
            if not path.is_file():
                continue
            text = path.read_text()
            assert not re.search(r"\b-?(nan|inf)\b", text, flags=re.I), f"{path} not finite"
            header = ofr.read_header(path)
            if re.search(r"class\s+vol(Scalar|Vector)Field;", header):
                field = ofr.read_vol(run.case, tdir, path.name, mesh)
                assert np.all(np.isfinite(field.i)) and np.all(np.isfinite(field.b)), path
    nut = ofr.read_vol(run.case, FINAL_TIME, "nut", mesh).i
    assert nut.min() >= 0.0 and nut.max() > 0.0


# ---------------------------------------------------------------------------------------------
# DOEMvw: one coefficient per time step, equal to the least-squares value recomputed in Python
# (OpenFOAM 1.6's DOEM, dynOneEqEddy, is tested in test_doem.py)


def test_doem_coefficient_uniform_and_equal_to_reference(
    runs: dict[str, Run], mesh: ofr.Mesh
) -> None:
    case = runs["dynamicGlobalKEqn"].case
    ck_field = ofr.read_vol(case, FINAL_TIME, "Ck", mesh)
    ck = ck_field.i[0]
    assert np.all(ck_field.i == ck) and np.all(ck_field.b == ck)

    U = ofr.read_vol(case, FINAL_TIME, "U", mesh)
    k = ofr.read_vol(case, FINAL_TIME, "k", mesh)
    ref = ofr.doem_ck(mesh, U, k)
    # a developed enough flow: the least-squares value is positive (not clipped) and not tiny
    assert ref.LM > 0.0 and ref.Ck > 1e-3
    assert ck == pytest.approx(ref.Ck, rel=RTOL)

    # the same value drives nut = Ck sqrt(k) Delta in every cell
    nut = ofr.read_vol(case, FINAL_TIME, "nut", mesh).i
    expected = ck * np.sqrt(k.i) * ofr.cube_root_vol_delta(mesh)
    np.testing.assert_allclose(nut, expected, rtol=RTOL)

    logged = [float(x) for x in re.findall(r"dynamicGlobalKEqn: Ck = (\S+),", runs[
        "dynamicGlobalKEqn"].log)]
    assert len(logged) >= N_STEPS and logged[-1] == pytest.approx(ck, rel=1e-5)


def test_doem_volume_weighting_matters_on_this_mesh(mesh: ofr.Mesh) -> None:
    # guards the test's premise: an arithmetic mean would be a different estimator here
    assert mesh.V.max() / mesh.V.min() > 5.0


def test_doem_global_mean_in_parallel(base_case: Path, mesh: ofr.Mesh) -> None:
    # Two ranks: the filters and gradients cross the processor boundary and the means are
    # gSum over both, so the reconstructed fields still give the serial formula's value.
    case = base_case.parent / "dynamicGlobalKEqn_np2"
    shutil.copytree(base_case, case)
    set_model(case, "dynamicGlobalKEqn")
    control = (case / "system/controlDict").read_text()
    control = re.sub(r"endTime [^;]+;", f"endTime {10 * DT:g};", control)
    control = re.sub(r"writeInterval [^;]+;", "writeInterval 10;", control)
    (case / "system/controlDict").write_text(control)
    _write(case / "system/decomposeParDict", "dictionary", "decomposeParDict",
           "numberOfSubdomains 2;\nmethod simple;\nsimpleCoeffs { n (2 1 1); delta 0.001; }\n")
    _run("decomposePar", case)
    res = subprocess.run(
        ["mpirun", "-np", "2", "pisoFoam", "-parallel", "-case", str(case)],
        env=_foam_env(), stdin=subprocess.DEVNULL, capture_output=True, text=True,
        timeout=600, check=False,
    )
    assert res.returncode == 0 and "FOAM FATAL" not in res.stdout, res.stdout[-3000:]
    _run("reconstructPar", case)
    tname = f"{10 * DT:g}"
    U = ofr.read_vol(case, tname, "U", mesh)
    k = ofr.read_vol(case, tname, "k", mesh)
    ck = ofr.read_vol(case, tname, "Ck", mesh)
    assert np.all(ck.i == ck.i[0])
    ref = ofr.doem_ck(mesh, U, k)
    assert ref.LM > 0.0
    assert ck.i[0] == pytest.approx(ref.Ck, rel=RTOL)


def _short_variant(base: Path, name: str, model: str, coeffs: str, steps: int) -> Path:
    """A copy of the base case with other model coefficients, run for a few steps."""
    case = base.parent / name
    shutil.copytree(base, case)
    set_model(case, model)
    tp = case / "constant/turbulenceProperties"
    tp.write_text(tp.read_text().replace(MODEL_COEFFS[model], coeffs))
    control = (case / "system/controlDict").read_text()
    control = re.sub(r"endTime [^;]+;", f"endTime {steps * DT:g};", control)
    control = re.sub(r"writeInterval [^;]+;", f"writeInterval {steps};", control)
    (case / "system/controlDict").write_text(control)
    return case


def test_doem_keeps_fallback_coefficients_without_resolved_motion(base_case: Path) -> None:
    # Fluid at rest: <M && M> = 0 and no resolved strain, so neither Ck nor Ce can be
    # estimated; both keep the dictionary values instead of dividing 0 by 0.
    case = _short_variant(
        base_case, "doem_rest", "dynamicGlobalKEqn",
        "dynamicGlobalKEqnCoeffs { filter simple; Ck 0.07; Ce 0.9; }", 3,
    )
    u = (case / "0/U").read_text()
    u = re.sub(r"internalField nonuniform List<vector> \d+\s*\(.*?\n\);",
               "internalField uniform (0 0 0);", u, flags=re.S)
    (case / "0/U").write_text(u.replace("uniform (1 0 0)", "uniform (0 0 0)"))
    log = _run("pisoFoam", case)
    pairs = re.findall(r"dynamicGlobalKEqn: Ck = (\S+), Ce = (\S+)", log)
    assert len(pairs) == 3
    for ck, ce in pairs:
        assert float(ck) == pytest.approx(0.07, rel=1e-12)
        assert float(ce) == pytest.approx(0.9, rel=1e-12)


def test_msm_other_coefficients(base_case: Path, mesh: ofr.Mesh) -> None:
    # Cm and alpha are read from the dictionary and used as written in the formula
    cm, alpha = 0.1, 0.25
    case = _short_variant(
        base_case, "msm_alpha", "mixedScale",
        f"mixedScaleCoeffs {{ Cm {cm}; alpha {alpha}; }}", 10,
    )
    _run("pisoFoam", case)
    tname = f"{10 * DT:g}"
    U = ofr.read_vol(case, tname, "U", mesh)
    nut = ofr.read_vol(case, tname, "nut", mesh).i
    ref = ofr.msm_nut(mesh, U, Cm=cm, alpha=alpha)
    np.testing.assert_allclose(nut, ref, rtol=RTOL, atol=RTOL * 1e-6 * ref.max())
    assert not (case / tname / "k").exists()  # writeFields defaults to off


def test_ldoem_coefficient_varies_between_cells(runs: dict[str, Run], mesh: ofr.Mesh) -> None:
    case = runs["dynamicKEqn"].case
    nut = ofr.read_vol(case, FINAL_TIME, "nut", mesh).i
    k = ofr.read_vol(case, FINAL_TIME, "k", mesh).i
    ck_local = nut / (np.sqrt(k) * ofr.cube_root_vol_delta(mesh))
    assert ck_local.max() - ck_local.min() > 0.05
    assert np.std(ck_local) > 0.1 * np.mean(ck_local)


# ---------------------------------------------------------------------------------------------
# MSM: nut = Cm |omega|^(1/2) kt^(1/4) Delta^(3/2) from the written U


def test_msm_nut_equals_reference(runs: dict[str, Run], mesh: ofr.Mesh) -> None:
    case = runs["mixedScale"].case
    U = ofr.read_vol(case, FINAL_TIME, "U", mesh)
    nut = ofr.read_vol(case, FINAL_TIME, "nut", mesh).i
    ref = ofr.msm_nut(mesh, U, Cm=0.06, alpha=0.5)
    assert ref.max() > 0.0
    np.testing.assert_allclose(nut, ref, rtol=RTOL, atol=RTOL * 1e-6 * ref.max())

    kt = ofr.read_vol(case, FINAL_TIME, "k", mesh).i  # kt, registered as k
    kt_ref = 0.5 * np.sum((U.i - ofr.simple_filter(mesh, U).i) ** 2, axis=1)
    np.testing.assert_allclose(kt, kt_ref, rtol=RTOL, atol=RTOL * 1e-6 * kt_ref.max())

"""DOEM in the real pisoFoam: OpenFOAM 1.6 dynOneEqEddy and the volume-weighted variant.

On the graded box of test_lesmodels.py (cell volumes differ 15-fold, so the arithmetic cell
mean and the volume-weighted mean are different estimators) each variant runs 60 steps and
writes its last two steps. ck and ce are recomputed here from the written U, k and nut with
ofreference.py (the tests' own implementation of the mesh geometry, the simple filter and the
Gauss gradient) and compared with the uniform fields Ck and Ce the model wrote:

* Ck of step n from U and k of step n (the ck of nut = Ck sqrt(k) Delta);
* Ce of step n from U of step n and k (and, for the dissipation formula, nut) of step n - 1:
  the model computes it before it solves the k equation.

The formulas (OpenFOAM 1.6/1.7 src/turbulenceModels/incompressible/LES/dynOneEqEddy), with
<.> the domain mean and F the simple filter:

    D  = symm(grad U)                                (dev(symm(grad U)) for DOEMvw)
    KK = (F(|U|^2) - |F(U)|^2) / 2
    L  = dev(F(U U) - F(U) F(U))
    M  = MFactor Delta (F(sqrt(k) D) - 2 sqrt(KK + F(k)) F(D))
    ck = <L && M> / <M && M>
    m  = (KK + F(k))^1.5 / (2 Delta) - F(k^1.5) / Delta
    e  = 2 Delta ck (F(sqrt(k) |D|^2) - 2 sqrt(KK + F(k)) |F(D)|^2)
    ce = <e m> / <m m>
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from foamcases.build import BuildError, build_models

from . import ofreference as ofr
from .test_lesmodels import DT, NU, _foam_env, _run, _write, write_base_case

pytestmark = pytest.mark.openfoam

N_STEPS = 60
LAST, PREV = f"{N_STEPS * DT:g}", f"{(N_STEPS - 1) * DT:g}"
RTOL = 1.0e-6


@dataclass(frozen=True)
class Variant:
    """The choices that distinguish the DOEM variants."""

    average: str = "cells"  # cells: arithmetic mean over cells; volume: volume-weighted
    m_factor: float = 1.0
    ce_formula: str = "leastSquares"  # or "dissipation"
    clip: bool = False
    deviatoric: bool = False  # D = dev(symm(grad U)) instead of symm(grad U)
    kk_floor: bool = False  # KK bounded below by SMALL everywhere (dynamicGlobalKEqn)


SOURCE = Variant()
VOLUME_WEIGHTED = Variant("volume", 2.0, "dissipation", True, True, True)  # dynamicGlobalKEqn

# dynOneEqEddyCoeffs of the runs: the source's model, then one departure at a time
SOURCE_RUNS: dict[str, tuple[str, Variant]] = {
    "source": ("", SOURCE),
    "volume": ("average volume;", Variant(average="volume")),
    "M2": ("MFactor 2;", Variant(m_factor=2.0)),
    "dissipation": ("CeFormula dissipation;", Variant(ce_formula="dissipation")),
    "clip": ("clipCk on;", Variant(clip=True)),
}


# ---------------------------------------------------------------------------------------------
# The coefficients recomputed from written fields


def _mean(mesh: ofr.Mesh, x: np.ndarray, how: str) -> float:
    if how == "cells":
        return float(np.mean(x))
    return ofr.domain_mean(mesh, x)


@dataclass(frozen=True)
class Fields:
    U: ofr.Vol
    k: ofr.Vol
    nut: ofr.Vol


def read_fields(case: Path, time: str, mesh: ofr.Mesh) -> Fields:
    return Fields(*(ofr.read_vol(case, time, n, mesh) for n in ("U", "k", "nut")))


def _strain(mesh: ofr.Mesh, U: ofr.Vol, v: Variant) -> ofr.Vol:
    if v.deviatoric:
        return ofr.apply(lambda g: ofr.dev(ofr.symm(g)), ofr.grad(mesh, U))
    return ofr.apply(ofr.symm, ofr.grad(mesh, U))


def _kk(mesh: ofr.Mesh, U: ofr.Vol) -> np.ndarray:
    FU = ofr.simple_filter(mesh, U).i
    U2 = ofr.apply(lambda u: np.sum(u * u, axis=-1), U)
    return 0.5 * (ofr.simple_filter(mesh, U2).i - np.sum(FU**2, axis=-1))


def ref_ck(mesh: ofr.Mesh, U: ofr.Vol, k: ofr.Vol, v: Variant) -> float:
    def F(f: ofr.Vol) -> ofr.Vol:
        return ofr.simple_filter(mesh, f)

    delta = ofr.cube_root_vol_delta(mesh)
    D = _strain(mesh, U, v)
    FU = F(U).i
    LL = ofr.dev(F(ofr.apply(lambda u: ofr.outer(u, u), U)).i - ofr.outer(FU, FU))
    KK = _kk(mesh, U)
    if v.kk_floor:
        KK = np.maximum(KK, ofr.SMALL)
    sqrtk_D = ofr.apply(lambda kk, d: np.sqrt(kk)[:, None, None] * d, k, D)
    MM = v.m_factor * delta[:, None, None] * (
        F(sqrtk_D).i - 2.0 * np.sqrt(KK + F(k).i)[:, None, None] * F(D).i
    )
    mm = _mean(mesh, ofr.ddot(MM, MM), v.average)
    ck = _mean(mesh, ofr.ddot(LL, MM), v.average) / mm if mm > ofr.VSMALL else 0.0
    return max(ck, 0.0) if v.clip else ck


def ref_ce(mesh: ofr.Mesh, U: ofr.Vol, k_old: ofr.Vol, nut_old: ofr.Vol, v: Variant) -> float:
    """ce of the step whose velocity is U, from the k and nut of the step before."""

    def F(f: ofr.Vol) -> ofr.Vol:
        return ofr.simple_filter(mesh, f)

    delta = ofr.cube_root_vol_delta(mesh)
    D = _strain(mesh, U, v)
    FD = F(D).i
    KK = _kk(mesh, U)
    if v.ce_formula == "dissipation":
        KK = np.maximum(KK, ofr.SMALL)
        den = _mean(mesh, KK**1.5 / (2.0 * delta), v.average)
        magD2 = ofr.apply(ofr.ddot, D, D)
        num = _mean(mesh, (NU + nut_old.i) * (F(magD2).i - ofr.ddot(FD, FD)), v.average)
        return num / den if den > ofr.VSMALL else 0.0
    if v.kk_floor:
        KK = np.maximum(KK, ofr.SMALL)
    ck = ref_ck(mesh, U, k_old, v)  # the ck of the k before the solve
    Fk = F(k_old).i
    mm = (KK + Fk) ** 1.5 / (2.0 * delta) - F(ofr.apply(lambda x: x**1.5, k_old)).i / delta
    sqrtk_magD2 = ofr.apply(lambda kk, d: np.sqrt(kk) * ofr.ddot(d, d), k_old, D)
    ee = 2.0 * delta * ck * (F(sqrtk_magD2).i - 2.0 * np.sqrt(KK + Fk) * ofr.ddot(FD, FD))
    den = _mean(mesh, mm * mm, v.average)
    return _mean(mesh, ee * mm, v.average) / den if den > ofr.VSMALL else 0.0


# ---------------------------------------------------------------------------------------------
# Running the variants


def _turbulence_properties(case: Path, les_model: str, coeffs: str) -> None:
    _write(case / "constant/turbulenceProperties", "dictionary", "turbulenceProperties", f"""
simulationType LES;
LES
{{
    LESModel {les_model};
    turbulence on;
    printCoeffs on;
    delta cubeRootVol;
    cubeRootVolCoeffs {{ deltaCoeff 1; }}
    {les_model}Coeffs {{ filter simple; writeFields true; {coeffs} }}
}}
""")


@dataclass(frozen=True)
class Run:
    case: Path
    log: str


def run_variant(base: Path, name: str, les_model: str, coeffs: str, ranks: int = 1,
                steps: int = N_STEPS) -> Run:
    """A copy of the base case with this model, run for `steps` steps; the last two written."""
    case = base.parent / name
    shutil.copytree(base, case)
    _turbulence_properties(case, les_model, coeffs)
    control = (case / "system/controlDict").read_text()
    control = re.sub(r"endTime [^;]+;", f"endTime {steps * DT:g};", control)
    control = re.sub(r"writeInterval [^;]+;", "writeInterval 1;", control)
    control = re.sub(r"purgeWrite [^;]+;", "purgeWrite 2;", control)
    (case / "system/controlDict").write_text(control)
    if ranks == 1:
        return Run(case, _run("pisoFoam", case))
    _write(case / "system/decomposeParDict", "dictionary", "decomposeParDict",
           f"numberOfSubdomains {ranks};\nmethod simple;\n"
           f"simpleCoeffs {{ n ({ranks} 1 1); delta 0.001; }}\n")
    _run("decomposePar", case)
    res = subprocess.run(
        ["mpirun", "-np", str(ranks), "pisoFoam", "-parallel", "-case", str(case)],
        env=_foam_env(), stdin=subprocess.DEVNULL, capture_output=True, text=True,
        timeout=600, check=False,
    )
    log = res.stdout + res.stderr
    (case / "log.pisoFoam").write_text(log)
    assert res.returncode == 0 and "FOAM FATAL" not in log, log[-3000:]
    _run("reconstructPar", case)
    return Run(case, log)


def logged(run: Run, les_model: str) -> list[tuple[float, float, float | None]]:
    """(Ck, Ce, Ck before the k equation or None) of every step's log line."""
    out = []
    for m in re.finditer(rf"^{les_model}: Ck = (\S+), Ce = ([^\s,]+)"
                         r"(?: \(Ck before the k equation (\S+)\))?", run.log, flags=re.M):
        out.append((float(m.group(1)), float(m.group(2)),
                    float(m.group(3)) if m.group(3) else None))
    return out


@pytest.fixture(scope="module")
def library() -> Path:
    try:
        return build_models(log=lambda _msg: None)
    except BuildError as exc:
        pytest.fail(f"building libengineLESModels.so failed: {exc}")


@pytest.fixture(scope="module")
def base_case(tmp_path_factory: pytest.TempPathFactory, library: Path) -> Path:
    base = tmp_path_factory.mktemp("doem") / "base"
    write_base_case(base, library)
    return base


@pytest.fixture(scope="module")
def mesh(base_case: Path) -> ofr.Mesh:
    return ofr.read_mesh(base_case)


def _uniform(case: Path, time: str, name: str, mesh: ofr.Mesh) -> float:
    f = ofr.read_vol(case, time, name, mesh)
    assert np.all(f.i == f.i[0]) and np.all(f.b == f.i[0]), f"{name} is not uniform"
    return float(f.i[0])


def check_coefficients(run: Run, mesh: ofr.Mesh, v: Variant, les_model: str,
                       steps: int = N_STEPS) -> dict[str, float]:
    """Written Ck and Ce of the last step against the recomputed ones; returns them."""
    t_last, t_prev = f"{steps * DT:g}", f"{(steps - 1) * DT:g}"
    last, prev = read_fields(run.case, t_last, mesh), read_fields(run.case, t_prev, mesh)
    ck, ce = _uniform(run.case, t_last, "Ck", mesh), _uniform(run.case, t_last, "Ce", mesh)
    ck_ref = ref_ck(mesh, last.U, last.k, v)
    ce_ref = ref_ce(mesh, last.U, prev.k, prev.nut, v)
    assert ck == pytest.approx(ck_ref, rel=RTOL)
    assert ce == pytest.approx(ce_ref, rel=RTOL)
    # the order matters and is resolved: ce from this step's k and nut would be another number
    assert abs(ref_ce(mesh, last.U, last.k, last.nut, v) / ce - 1.0) > 10 * RTOL
    # nut = ck sqrt(k) Delta with the written ck, in every cell
    np.testing.assert_allclose(
        last.nut.i, ck * np.sqrt(last.k.i) * ofr.cube_root_vol_delta(mesh), rtol=RTOL
    )
    lines = logged(run, les_model)
    assert len(lines) >= steps
    assert lines[-1][0] == pytest.approx(ck, rel=1e-5)
    assert lines[-1][1] == pytest.approx(ce, rel=1e-5)
    if lines[-1][2] is not None:  # the ck inside ce: from the k before the solve
        assert lines[-1][2] == pytest.approx(ref_ck(mesh, last.U, prev.k, v), rel=1e-5)
    return {"ck": ck, "ce": ce}


# ---------------------------------------------------------------------------------------------
# The tests


def test_the_two_means_differ_on_this_mesh(base_case: Path, mesh: ofr.Mesh) -> None:
    # guards the premise of the tests below: on this mesh the arithmetic and the
    # volume-weighted mean are different estimators of the same fields
    assert mesh.V.max() / mesh.V.min() > 5.0
    run = run_variant(base_case, "means", "dynOneEqEddy", "")
    last = read_fields(run.case, LAST, mesh)
    cells = ref_ck(mesh, last.U, last.k, SOURCE)
    volume = ref_ck(mesh, last.U, last.k, Variant(average="volume"))
    assert abs(cells / volume - 1.0) > 0.05


@pytest.mark.parametrize("name", list(SOURCE_RUNS))
def test_source_model_coefficients(base_case: Path, mesh: ofr.Mesh, name: str) -> None:
    coeffs, variant = SOURCE_RUNS[name]
    run = run_variant(base_case, f"source_{name}", "dynOneEqEddy", coeffs)
    assert "Selecting LES turbulence model dynOneEqEddy" in run.log
    got = check_coefficients(run, mesh, variant, "dynOneEqEddy")
    # a developed enough flow for the comparison to mean something
    assert abs(got["ck"]) > 1e-3 and abs(got["ce"]) > 1e-3
    lines = logged(run, "dynOneEqEddy")
    if name == "source":
        # not clipped: the flow starts with a negative least-squares ck, and it is kept
        assert min(ck for ck, _, _ in lines) < -1e-4
    elif name == "clip":
        # clipped: those steps have ck = 0, so e = 0 and ce = 0 as well
        zeros = [(ck, ce) for ck, ce, _ in lines if ck == 0.0]
        assert min(ck for ck, _, _ in lines) == 0.0 and zeros
        assert all(ce == 0.0 for _, ce in zeros)
    if name not in ("source", "clip"):
        # the option changes the number: the same fields under the source's choices differ
        last, prev = read_fields(run.case, LAST, mesh), read_fields(run.case, PREV, mesh)
        other = (ref_ck(mesh, last.U, last.k, SOURCE),
                 ref_ce(mesh, last.U, prev.k, prev.nut, SOURCE))
        assert any(abs(a / b - 1.0) > 1e3 * RTOL
                   for a, b in zip(other, got.values(), strict=True)), (name, other, got)


def test_volume_weighted_variant_coefficients(base_case: Path, mesh: ofr.Mesh) -> None:
    run = run_variant(base_case, "doemvw", "dynamicGlobalKEqn", "")
    assert "Selecting LES turbulence model dynamicGlobalKEqn" in run.log
    got = check_coefficients(run, mesh, VOLUME_WEIGHTED, "dynamicGlobalKEqn")
    assert got["ck"] > 1e-3 and got["ce"] > 1e-3


@pytest.mark.parametrize(("les_model", "variant"), [("dynOneEqEddy", SOURCE),
                                                     ("dynamicGlobalKEqn", VOLUME_WEIGHTED)])
def test_coefficients_on_two_ranks(base_case: Path, mesh: ofr.Mesh, les_model: str,
                                   variant: Variant) -> None:
    # the filters and gradients cross the processor boundary and the means run over both
    # ranks (gAverage counts the cells of both), so the reconstructed fields still give the
    # serial formulas' values
    # 30 steps: ck has left the start-up's small values (|ck| > 1e-3) by then
    run = run_variant(base_case, f"{les_model}_np2", les_model, "", ranks=2, steps=30)
    got = check_coefficients(run, mesh, variant, les_model, steps=30)
    assert abs(got["ck"]) > 1e-3


def test_source_model_at_rest_has_zero_coefficients(base_case: Path) -> None:
    # Fluid at rest: <M && M> = 0, so ck = 0 (the source's guard) and e = 0, so ce = 0:
    # no eddy viscosity, no dissipation; k only diffuses.
    case = base_case.parent / "rest_base"
    shutil.copytree(base_case, case)
    u = (case / "0/U").read_text()
    u = re.sub(r"internalField nonuniform List<vector> \d+\s*\(.*?\n\);",
               "internalField uniform (0 0 0);", u, flags=re.S)
    (case / "0/U").write_text(u.replace("uniform (1 0 0)", "uniform (0 0 0)"))
    run = run_variant(case, "rest", "dynOneEqEddy", "", steps=3)
    lines = logged(run, "dynOneEqEddy")
    assert len(lines) == 3
    assert all(ck == 0.0 and ce == 0.0 and ck0 == 0.0 for ck, ce, ck0 in lines)


def test_limit_nu_eff_bounds_nut_by_minus_nu(base_case: Path, mesh: ofr.Mesh) -> None:
    # The guard the source lacked: with the start-up's negative ck and a small nu the
    # unguarded nut = ck sqrt(k) Delta falls below -nu in some cells; limitNuEff holds it
    # at -nu there (nu + nut = 0) and leaves the other cells alone.
    nu = 1.0e-6
    case = base_case.parent / "lownu_base"
    shutil.copytree(base_case, case)
    (case / "constant/transportProperties").write_text(
        (case / "constant/transportProperties").read_text().replace(f"nu {NU:g};", f"nu {nu:g};"))
    run = run_variant(case, "lownu", "dynOneEqEddy", "limitNuEff on;", steps=5)
    t_last = f"{5 * DT:g}"
    last = read_fields(run.case, t_last, mesh)
    ck = _uniform(run.case, t_last, "Ck", mesh)
    assert ck == pytest.approx(ref_ck(mesh, last.U, last.k, SOURCE), rel=RTOL) and ck < 0
    free = ck * np.sqrt(last.k.i) * ofr.cube_root_vol_delta(mesh)
    limited = free < -nu
    assert 0 < limited.sum() < len(free)
    np.testing.assert_allclose(last.nut.i, np.maximum(free, -nu), rtol=RTOL, atol=1e-12 * nu)
    counts = [int(c) for c in re.findall(r"nut limited to -nu in (\d+) cells", run.log)]
    assert len(counts) == 5 and counts[-1] == limited.sum()

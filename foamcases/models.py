"""LES model table: short name -> turbulenceProperties entries and the library they need."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LESModel:
    name: str
    foam_type: str
    coeffs: str  # the <type>Coeffs sub-dictionary, OpenFOAM syntax
    own_library: bool  # True: needs the project's libengineLESModels.so
    doc: str


MODELS: dict[str, LESModel] = {
    "OEM": LESModel(
        "OEM",
        "kEqn",
        "kEqnCoeffs\n{\n    Ck              0.094;\n    Ce              0.93;\n}",
        False,
        "OEM: one-equation eddy-viscosity model (Yoshizawa), v1912 kEqn, "
        "Ck = 0.094, Ce = 0.93 as the thesis",
    ),
    "LDOEM": LESModel(
        "LDOEM",
        "dynamicKEqn",
        "dynamicKEqnCoeffs\n{\n    filter          simple;\n}",
        False,
        "LDOEM: localised dynamic one-equation model (Kim & Menon), v1912 dynamicKEqn, "
        "simple filter",
    ),
    "DOEM": LESModel(
        "DOEM",
        "dynOneEqEddy",
        "dynOneEqEddyCoeffs\n{\n    filter          simple;\n"
        "    average         cells;         // arithmetic mean over cells\n"
        "    MFactor         1;             // M = Delta (...)\n"
        "    CeFormula       leastSquares;  // ce = <e m>/<m m>\n"
        "    clipCk          off;\n    writeFields     true;\n}",
        True,
        "DOEM: dynamic one-equation model with coefficients averaged over the whole domain, "
        "OpenFOAM 1.6 dynOneEqEddy (cell average, unclipped), project library",
    ),
    "DOEMvw": LESModel(
        "DOEMvw",
        "dynamicGlobalKEqn",
        "dynamicGlobalKEqnCoeffs\n{\n    filter          simple;\n    filterRatio     2;\n"
        "    Ck              0.094;  // start and fallback only\n"
        "    Ce              1.048;  // start and fallback only\n    writeFields     true;\n}",
        True,
        "DOEMvw: dynamic one-equation model, coefficients from volume-weighted domain means "
        "(M = 2 Delta (...), Ce from the test-scale dissipation, Ck clipped at 0), "
        "project library",
    ),
    "MSM": LESModel(
        "MSM",
        "mixedScale",
        "mixedScaleCoeffs\n{\n    Cm              0.06;\n    alpha           0.5;\n"
        "    filter          simple;\n    writeFields     true;  // k_t, as the field k\n}",
        True,
        "MSM: mixed-scale model (Sagaut; Lenormand, Sagaut & Ta Phuoc 2000), "
        "Cm = 0.06, alpha = 1/2, project library",
    ),
}


def model(name: str) -> LESModel:
    try:
        return MODELS[name]
    except KeyError:
        raise ValueError(f"model must be one of {', '.join(MODELS)}, got {name!r}") from None

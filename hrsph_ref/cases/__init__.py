"""The benchmark cases, by command-line name. A new case is one module and one line here."""

from __future__ import annotations

from .acoustic_scattering import CASE as ACOUSTIC_SCATTERING
from .base import Case
from .cavity import CASE as CAVITY
from .custom import CASE as CUSTOM
from .cylinder import CASE as CYLINDER
from .double_shear_layer import CASE as DOUBLE_SHEAR_LAYER
from .isotropic import CASE as ISOTROPIC
from .pipe import CASE as PIPE
from .poiseuille import CASE as POISEUILLE
from .taylor_green_2d import CASE as TAYLOR_GREEN_2D
from .taylor_green_3d import CASE as TAYLOR_GREEN_3D

CASES: dict[str, Case] = {
    c.name: c for c in (TAYLOR_GREEN_2D, TAYLOR_GREEN_3D, DOUBLE_SHEAR_LAYER, ISOTROPIC)
}
# Brinkman-penalised cases
CASES.update({c.name: c for c in (POISEUILLE, CYLINDER, CAVITY, ACOUSTIC_SCATTERING, CUSTOM,
                                   PIPE)})


def get_case(name: str) -> Case:
    if name not in CASES:
        raise ValueError(f"case = {name!r} is not known; allowed: {', '.join(CASES)}")
    return CASES[name]

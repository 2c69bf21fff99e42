"""Parameters shared by every case: validation, the physical set-up and the numerics.

Every check raises ValueError naming the parameter and its allowed range, so that the command
line can print it as it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .equations import MODELS, SMAGORINSKY_CS, check_model
from .filters import check_order, check_scaling
from .integrators import get_integrator
from .interpolation import check_backend
from .kernels import KERNELS, get_kernel
from .operators import check_fd_order
from .timestep import MAX_LAGRANGIAN_CFL, max_acoustic_number, max_viscous_number

MIN_N = 8
MAX_MA = 0.3


def _finite(name: str, value: float) -> float:
    if not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} must be a finite number")
    return float(value)


def check_n(n: int) -> int:
    if isinstance(n, bool) or not isinstance(n, int) or n < MIN_N:
        raise ValueError(f"n = {n!r} is out of range: n must be an integer >= {MIN_N}")
    return n


def check_re(re: float) -> float:
    if _finite("re", re) <= 0.0:
        raise ValueError(f"re = {re!r} is out of range: the Reynolds number must be > 0")
    return float(re)


def check_ma(ma: float) -> float:
    if not 0.0 < _finite("ma", ma) <= MAX_MA:
        raise ValueError(
            f"ma = {ma!r} is out of range: the Mach number must be in (0, {MAX_MA}] "
            "(weak compressibility)"
        )
    return float(ma)


def check_positive(name: str, value: float | None, allow_none: bool = True) -> float | None:
    if value is None and allow_none:
        return None
    if _finite(name, value) <= 0.0:
        raise ValueError(f"{name} = {value!r} is out of range: it must be > 0")
    return float(value)


def check_range(name: str, value: float, low: float, high: float) -> float:
    """low < value <= high."""
    if not low < _finite(name, value) <= high:
        raise ValueError(f"{name} = {value!r} is out of range: allowed ({low:g}, {high:g}]")
    return float(value)


@dataclass(frozen=True)
class Physics:
    """Dimensionless weakly compressible set-up on a periodic cube of side ``length``."""

    dim: int
    n: int
    length: float
    re: float
    ma: float
    rho0: float = 1.0
    u_ref: float = 1.0
    l_ref: float = 1.0

    def __post_init__(self) -> None:
        if self.dim not in (2, 3):
            raise ValueError(f"dim = {self.dim!r} is out of range: allowed 2 or 3")
        check_n(self.n)
        check_re(self.re)
        check_ma(self.ma)
        check_positive("length", self.length, allow_none=False)

    @property
    def h(self) -> float:
        return self.length / self.n

    @property
    def shape(self) -> tuple[int, ...]:
        return (self.n,) * self.dim

    @property
    def particles(self) -> int:
        return self.n**self.dim

    @property
    def c(self) -> float:
        """Speed of sound, Ma = U / c."""
        return self.u_ref / self.ma

    @property
    def mu(self) -> float:
        """Dynamic viscosity from Re = rho0 U L / mu."""
        return self.rho0 * self.u_ref * self.l_ref / self.re

    @property
    def nu(self) -> float:
        return self.mu / self.rho0

    @property
    def p0(self) -> float:
        return self.rho0 * self.c**2

    @property
    def volume(self) -> float:
        return self.length**self.dim


def _opt(default, help: str, **kw):
    """A dataclass field that carries its command-line help."""
    return field(default=default, metadata={"help": help, **kw})


# Parameters added after runs were stored, with the value those runs had: a stored run that
# lacks one matches only this value (so a checkpoint or summary of before stays usable).
ADDED_LATER: dict[str, dict[str, Any]] = {
    "solver": {"remesh_kernel": "m4", "fd_order": 2, "filter_scaling": "step"},
    "reference": {"symmetry": "none"},
    "case": {"cylinder": "on"},  # acoustic-scattering's
}
# Remeshing needs a smooth kernel that conserves mass and momentum: Lambda_2 is discontinuous.
REMESH_KERNELS = tuple(k.name for k in KERNELS.values() if k.remesh)


@dataclass
class SolverParams:
    """Numerical choices common to every case (command-line options of `run`)."""

    model: str = _opt("dns", f"sub-grid model: {', '.join(MODELS)}")
    cs: float = _opt(SMAGORINSKY_CS, "Smagorinsky constant C_s (Lilly 1967), in (0, 1]")
    dt: float | None = _opt(None, "force a fixed time step (refused above the stable limit)")
    cfl: float = _opt(0.5, f"Lagrangian CFL number dt |grad u|, in (0, {MAX_LAGRANGIAN_CFL}]")
    acoustic_cfl: float = _opt(
        0.8,
        "acoustic number c dt k*_max / h, in (0, sqrt(3/d)] (1.22 in 2-D, 1.0 in 3-D); k*_max h "
        "is the first-derivative stencil's largest modified wavenumber: 1, 1.37, 1.59 at "
        "--fd-order 2, 4, 6",
    )
    viscous_cfl: float = _opt(
        0.15, "viscous number (nu + nu_t) dt / h^2 at --fd-order 2 (higher orders scale dt by "
        "their stencils' spectral radius), in (0, 2.51/(4d+2)] (0.25 in 2-D, 0.18 in 3-D)"
    )
    fd_order: int = _opt(
        2, "order of the central differences on the mesh (gradient, divergence, viscous and "
        "sub-grid terms): 2, 4, 6"
    )
    remesh_every: int = _opt(1, "remesh every this many steps (>= 1)")
    remesh_distortion: float | None = _opt(
        None, "also remesh when the accumulated strain sum(dt |grad u|) since the last remesh "
        "passes this threshold, in (0, 1]"
    )
    filter: float = _opt(
        1.0, "strength in [0, 1] of the conservative high-order filter of the remeshed mass "
        "and impulse (0: no filter; see hrsph_ref/filters.py)"
    )
    filter_order: int = _opt(6, "order of that filter: 4, 6 or 8")
    filter_scaling: str = _opt(
        "time", "time: the strength is per acoustic time 0.8 h / c, so the damping per unit "
        "time does not depend on dt or the remeshing interval; step: the strength is per remesh"
    )
    kernel: str = _opt("m4", f"kernel of the stage interpolation: {', '.join(KERNELS)}")
    remesh_kernel: str = _opt(
        "m4", "kernel of the remeshing: m4 (the method's), m6 (M'6: a higher-order transport; its "
        "3-D scatter costs 2.9 times M'4's)"
    )
    integrator: str = _opt("rk3", "time integrator: rk3 (Williamson low-storage), rk3-ssp")
    backend: str = _opt("numba", "interpolation implementation: numba (fast), numpy (reference)")
    checkpoint_every: float = _opt(60.0, "wall seconds between checkpoints (> 0)")

    def __post_init__(self) -> None:
        check_model(self.model)
        check_range("cs", self.cs, 0.0, 1.0)
        check_positive("dt", self.dt)
        check_range("cfl", self.cfl, 0.0, MAX_LAGRANGIAN_CFL)
        check_range("acoustic_cfl", self.acoustic_cfl, 0.0, max_acoustic_number(2))
        check_range("viscous_cfl", self.viscous_cfl, 0.0, max_viscous_number(2))
        if (
            isinstance(self.remesh_every, bool)
            or not isinstance(self.remesh_every, int)
            or self.remesh_every < 1
        ):
            raise ValueError(
                f"remesh_every = {self.remesh_every!r} is out of range: an integer >= 1"
            )
        if self.remesh_distortion is not None:
            check_range("remesh_distortion", self.remesh_distortion, 0.0, 1.0)
        if not 0.0 <= _finite("filter", self.filter) <= 1.0:
            raise ValueError(f"filter = {self.filter!r} is out of range: allowed [0, 1]")
        check_order(self.filter_order)
        check_scaling(self.filter_scaling)
        check_fd_order(self.fd_order)
        get_kernel(self.kernel)
        if self.remesh_kernel not in REMESH_KERNELS:
            raise ValueError(f"remesh_kernel = {self.remesh_kernel!r} is not known; allowed: "
                             f"{', '.join(REMESH_KERNELS)}")
        get_integrator(self.integrator)
        check_backend(self.backend)
        check_positive("checkpoint_every", self.checkpoint_every, allow_none=False)

    def check_dimension(self, dim: int) -> None:
        """The stability maxima depend on the dimension: check what the constructor could not."""
        check_range("acoustic_cfl", self.acoustic_cfl, 0.0, max_acoustic_number(dim))
        check_range("viscous_cfl", self.viscous_cfl, 0.0, max_viscous_number(dim))

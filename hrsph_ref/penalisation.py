"""Brinkman penalisation in the hrSPH particle-mesh scheme.

    D rho / Dt = -[1 + (1/phi - 1) chi] rho div u
    rho Du/Dt  = -grad p + div tau + div tau_sgs + rho f - (chi / eta)(u - U_o)

How each term is realised:

* **The penalty term is integrated exactly, by Strang splitting.** Per unit mass it is
  du/dt = -(chi / (eta rho))(u - U_o), linear with constant coefficients over a step (it does
  not move particles or change mass), so its exact solution
  u = U_o + (u - U_o) exp(-chi dt / (eta rho)) is used for half a step before and half a step
  after the Runge-Kutta step of the other terms (on the particles, which sit on the nodes
  after remeshing; solver.advance). The factor is in [0, 1] for any dt / eta: the step is
  not limited by eta.
  Treated explicitly in RK3 instead (``scheme="explicit"``), the step must satisfy
  dt chi / (eta rho) <= 2.51 (RK3's real-axis limit), which is a test.
  Splitting error: in the solid the slip u - U_o is set by the force balance with the
  other terms; for dt >> eta the split scheme gives a slip of about F dt / 2 instead of the
  exact F eta / rho (F the other forces per unit mass), still O(dt) and small.
* **The porosity factor acts on the particle masses.** Mass is carried by particles and the
  density is their particle-to-mesh sum, so the -rho div u part of continuity is built in
  (particles that move apart dilute the mesh density). The extra -(1/phi - 1) chi rho div u
  becomes a rate of change of each particle's mass,
  dm_p/dt = -(1/phi - 1) (chi div u)_p m_p, integrated by the same RK3 (div u by central
  differences on the mesh, interpolated to the particles); remeshing then conserves the
  new masses. Mass is therefore not conserved inside a porous solid (as in the continuous
  equations). In the solid this raises the speed of sound to c / sqrt(phi) for motions
  faster than eta, which the explicit pressure term must resolve: with the porosity factor
  on, a time-step limit ``porous`` dt <= acoustic_cfl sqrt(phi) h / c is added.
  It is an option (default on for acoustic scattering, where it sets the wall impedance;
  off for the incompressible benchmarks, where it would cut the step by 1 / sqrt(phi)).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from . import operators as op
from .geometry import MASKS, check_band, check_mask
from .interpolation import m2p
from .params import Physics, SolverParams

Array = NDArray[np.float64]
SCHEMES = ("exact", "explicit")


def check_unit_interval(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
        math.isfinite(value) and 0.0 < value <= 1.0
    ):
        raise ValueError(f"{name} = {value!r} is out of range: allowed (0, 1]")
    return float(value)


def check_on_off(name: str, value: str) -> bool:
    if value not in ("on", "off"):
        raise ValueError(f"{name} = {value!r} is not known; allowed: on, off")
    return value == "on"


def check_scheme(scheme: str) -> str:
    if scheme not in SCHEMES:
        raise ValueError(f"penalty_scheme = {scheme!r} is not known; allowed: "
                         f"{', '.join(SCHEMES)}")
    return scheme


@dataclass
class PenaltyParams:
    """Penalisation options shared by the penalised cases (command-line options)."""

    mask: str = field(default="heaviside", metadata={
        "help": f"mask of the solids: {', '.join(MASKS)} (polynomial step over --band cells)"})
    band: float = field(default=4.0, metadata={
        "help": "width in cells of the smooth mask, centred on the surface, in (0, 20]"})
    phi: float = field(default=1e-2, metadata={"help": "porosity phi of the solids, in (0, 1]"})
    alpha: float = field(default=2e-2, metadata={
        "help": "alpha in the normalised permeability eta = alpha phi, in (0, 1]"})
    porosity: str = field(default="off", metadata={
        "help": "porosity factor (1/phi - 1) chi in continuity: on, off"})
    penalty_scheme: str = field(default="exact", metadata={
        "help": "penalty integration: exact (split, any dt), explicit (in RK3; dt <= 2.5 eta)"})

    def __post_init__(self) -> None:
        check_mask(self.mask)
        check_band(self.band)
        check_unit_interval("phi", self.phi)
        check_unit_interval("alpha", self.alpha)
        check_on_off("porosity", self.porosity)
        check_scheme(self.penalty_scheme)

    @property
    def eta(self) -> float:
        return self.alpha * self.phi


@dataclass
class Penalty:
    """The solids on the mesh, and what the step needs to penalise them."""

    chi: Array  # (*shape), 1 in the solid
    u_o: Array  # (d, *shape), the solids' velocity
    eta: float
    phi: float = 1.0
    porosity: bool = False
    scheme: str = "exact"
    force: Array | None = None  # body force per unit mass (d, *shape)
    # Penalty force on the solids (momentum removed from the particles per unit time) of the
    # last step, (d,): the drag the fluid exerts on the bodies.
    drag: Array = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        if not (math.isfinite(self.eta) and self.eta > 0.0):
            raise ValueError(f"eta = {self.eta!r} is out of range: it must be > 0")
        check_unit_interval("phi", self.phi)
        check_scheme(self.scheme)
        if self.chi.min() < 0.0 or self.chi.max() > 1.0:
            raise ValueError("chi must lie in [0, 1]")
        if self.u_o.shape != (self.chi.ndim, *self.chi.shape):
            raise ValueError(f"u_o has shape {self.u_o.shape}, expected "
                             f"{(self.chi.ndim, *self.chi.shape)}")
        self.drag = np.zeros(self.chi.ndim)

    @classmethod
    def from_params(cls, pp: PenaltyParams, chi: Array, u_o: Array,
                    force: Array | None = None) -> Penalty:
        return cls(chi, u_o, pp.eta, pp.phi, check_on_off("porosity", pp.porosity),
                   pp.penalty_scheme, force)

    def limits(self, phys: Physics, sp: SolverParams) -> dict[str, float]:
        """Extra time-step limits (safe, stable): only the porous-solid sound speed."""
        if not self.porosity or self.phi >= 1.0:
            return {}
        from .timestep import order_scales

        return {"porous": sp.acoustic_cfl * order_scales(phys.dim, sp.fd_order)[0]
                * math.sqrt(self.phi) * phys.h / phys.c}

    def record(self) -> dict[str, float]:
        return {f"drag_{'xyz'[a]}": float(v) for a, v in enumerate(self.drag)}


def relax(u: Array, u_o: Array, rate: Array, dt: float) -> Array:
    """Exact solution after dt of du/dt = -rate (u - u_o), rate >= 0 (per particle)."""
    return u_o + (u - u_o) * np.exp(-rate * dt)


def at_particles(x: Array | None, f: Array, h: float, sp: SolverParams) -> Array:
    """Mesh field(s) at the particles; x None: the particles sit on the nodes."""
    if x is None:
        return f.reshape(f.shape[0], -1)
    return m2p(x, f, h, sp.kernel, sp.backend)


def penalty_fields(pen: Penalty) -> Array:
    """chi and U_o as one mesh array (1 + d, *shape), to interpolate together."""
    return np.concatenate([pen.chi[None], pen.u_o])


def relax_at(f: Array, u: Array, m: Array, pen: Penalty, phys: Physics, dt: float
             ) -> tuple[Array, Array]:
    """The exact penalty update over dt of particles (u, m) at which penalty_fields are f;
    returns (u, momentum removed (d,))."""
    chi_p, uo_p = np.clip(f[0], 0.0, 1.0), f[1:]
    rho_p = m / phys.h**phys.dim  # the particle's density (its nominal volume is h^d)
    new = relax(u, uo_p, chi_p / (pen.eta * rho_p), dt)
    return new, (u - new) @ m


def penalise(x: Array | None, u: Array, m: Array, pen: Penalty, phys: Physics,
              sp: SolverParams, dt: float) -> tuple[Array, Array]:
    """Half a step of the exact penalty update; returns (u, momentum removed (d,))."""
    return relax_at(at_particles(x, penalty_fields(pen), phys.h, sp), u, m, pen, phys, dt)


def mesh_rhs_fields(pen: Penalty, a: Array, um: Array, h: float, sp: SolverParams) -> Array:
    """The mesh fields a stage interpolates to the particles: the acceleration with the body
    force, chi div u (porosity on), chi and U_o (the explicit scheme)."""
    if pen.force is not None:
        a = a + pen.force
    fields = [a]
    if pen.porosity:
        fields.append((pen.chi * op.divergence(um, h, sp.fd_order))[None])
    if pen.scheme == "explicit":
        fields.append(penalty_fields(pen))
    return np.concatenate(fields)


def particle_rhs(f: Array, u: Array, m: Array, pen: Penalty, dim: int, cell: float
                 ) -> tuple[Array, Array]:
    """(du/dt, dm/dt) of the particles from mesh_rhs_fields at them, f."""
    a_p = f[:dim]
    mdot = np.zeros_like(m)
    k = dim
    if pen.porosity:
        mdot = -(1.0 / pen.phi - 1.0) * f[k] * m
        k += 1
    if pen.scheme == "explicit":
        rate = np.clip(f[k], 0.0, 1.0) / (pen.eta * m / cell)
        a_p = a_p - rate * (u - f[k + 1:k + 1 + dim])
    return a_p, mdot


def mesh_drag(u_mesh: Array, rho_mesh: Array, pen: Penalty, h: float) -> Array:
    """The drag integral of (chi / eta)(u - U_o) dV over the mesh (d,), the continuous
    definition (the split scheme's momentum removal, Penalty.drag, is what balances the
    body force exactly)."""
    del rho_mesh  # the penalty term per unit volume carries no density
    return ((pen.chi / pen.eta)[None] * (u_mesh - pen.u_o)).reshape(u_mesh.shape[0], -1).sum(
        axis=1) * h ** u_mesh.shape[0]


Solid = tuple  # (triangles, U_o, name) or, in 3-D, (triangles, U_o, name, side)


def solids_on_mesh(pp: PenaltyParams, phys: Physics, solids: list[Solid]
                   ) -> tuple[Array, Array, Array]:
    """chi, U_o and the signed distance to the nearest solid on the nodes, for solids given as
    (triangles of an STL, U_o, name). 2-D cases take the STL's section z = 0 (periodic
    distances); 3-D ones the closed surface, with a fourth entry ``side`` ("inside", the
    default, or "outside": the STL is the fluid's volume, as a pipe's)."""
    from .geometry import combine, solid_mask_2d, solid_mask_3d
    from .interpolation import node_positions

    if phys.dim not in (2, 3):
        raise ValueError(f"dim = {phys.dim}: penalised cases are 2-D or 3-D")
    nodes = node_positions(phys.shape, phys.h)
    chis, vels, sds = [], [], []
    for tri, u_o, name, *side in solids:
        if phys.dim == 2:
            chi, sd = solid_mask_2d(tri, nodes, phys.length, phys.h, pp.mask, pp.band, name)
        else:
            chi, sd = solid_mask_3d(tri, nodes, phys.h, pp.mask, pp.band, name,
                                    solid=side[0] if side else "inside")
        chis.append(chi.reshape(phys.shape))
        sds.append(sd.reshape(phys.shape))
        vels.append(u_o)
    chi, u_o = combine(chis, vels, phys.dim)
    return chi, u_o, np.min(sds, axis=0)


_SOLIDS: dict[tuple, tuple[Array, Array, Array]] = {}


def cached_solids(
    key: tuple, pp: PenaltyParams, phys: Physics,
    solids: Callable[[], list[Solid]],
) -> tuple[Array, Array, Array]:
    """solids_on_mesh once per (case key, mesh, mask): the signed distance is the costly part,
    and a case's penalty, initial state and diagnostics all ask for it."""
    k = (key, phys.shape, phys.length, pp.mask, pp.band)
    if k not in _SOLIDS:
        _SOLIDS[k] = solids_on_mesh(pp, phys, solids())
    return _SOLIDS[k]


def fluid_force_x(fx: float, chi: Array) -> Array:
    """A uniform body force fx along x acting on the fluid only (zero inside the solids)."""
    force = np.zeros((2, *chi.shape))
    force[0] = fx * (1.0 - chi)
    return force

"""Resolution: the cells along the edges of the block structure (foamcases.geometry). Its own
module below CaseSpec and the mesh modules (geometry, resolved), which all build on it."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .errors import SpecError

if TYPE_CHECKING:
    from .spec import CaseSpec

RESOLUTION_MAX = 100_000  # cells along one block edge


@dataclass(frozen=True)
class Resolution:
    """Cells of the block structure (see geometry.py for the topology).

    n_t: cells along a quarter of the circumference (and along a side of the core square);
    n_ra, n_rb, n_rc: radial cells of the rings core->R_e, R_e->R, R->R_i;
    n_zl, n_zp, n_zc, n_ze: axial cells of the lower inlet annulus (below the piston top, only
    when opening < 1), the port layer, the cylinder and the exhaust pipe.
    """

    n_t: int
    n_ra: int
    n_rb: int
    n_rc: int
    n_zl: int
    n_zp: int
    n_zc: int
    n_ze: int

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise SpecError(f"resolution.{f.name} must be an integer >= 1, got {v!r}")
            if v > RESOLUTION_MAX:
                raise SpecError(f"resolution.{f.name} must be an integer in [1, "
                                f"{RESOLUTION_MAX}], got {v!r}")
        if self.n_t < 2:
            raise SpecError(f"resolution.n_t must be >= 2, got {self.n_t}")

    @classmethod
    def from_scale(cls, n: float, spec: CaseSpec) -> Resolution:
        """A resolution of about n cells per R in the cylinder, the same shape for every preset."""

        def c(x: float) -> int:
            return max(1, round(x))

        return cls(
            n_t=max(2, c(1.0 * n)),
            n_ra=c(0.35 * n),
            n_rb=c(0.5 * n),
            n_rc=c(0.45 * n),
            n_zl=c(0.5 * n * spec.port_height * (1.0 - spec.opening)),
            n_zp=c(0.75 * n * spec.port_height * spec.opening),
            n_zc=c(0.55 * n * spec.L_c),
            n_ze=c(0.45 * n * spec.L_e),
        )

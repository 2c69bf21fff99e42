"""Third-order Runge-Kutta time integrators.

The state is a list of arrays (particle positions and velocities); ``rhs(t, state)`` returns
their time derivatives in the same layout. Both schemes here have the stability polynomial
1 + z + z^2/2 + z^3/6 of every 3-stage third-order method: the imaginary-axis limit is
|z| <= sqrt(3) and the real-axis limit z >= -2.5127.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Rhs = Callable[[float, list[Array]], Sequence[Array]]

RK3_IMAGINARY_LIMIT = float(np.sqrt(3.0))
RK3_REAL_LIMIT = 2.5127453266183286

# Williamson (1980) low-storage scheme: one extra register per variable, which is what keeps
# a 128^3 run small.
_W_A = (0.0, -5.0 / 9.0, -153.0 / 128.0)
_W_B = (1.0 / 3.0, 15.0 / 16.0, 8.0 / 15.0)
_W_C = (0.0, 1.0 / 3.0, 3.0 / 4.0)


def rk3_williamson(state: Sequence[Array], t: float, dt: float, rhs: Rhs) -> list[Array]:
    """One step of Williamson's 2N-storage RK3; returns the new state (inputs untouched)."""
    y = [np.array(s, dtype=np.result_type(s, 1.0), copy=True) for s in state]
    k = [np.zeros_like(s) for s in y]
    for a, b, c in zip(_W_A, _W_B, _W_C, strict=True):
        f = rhs(t + c * dt, y)
        for yi, ki, fi in zip(y, k, f, strict=True):
            ki *= a
            ki += dt * fi
            yi += b * ki
    return y


def rk3_ssp(state: Sequence[Array], t: float, dt: float, rhs: Rhs) -> list[Array]:
    """Shu-Osher strong-stability-preserving RK3 (for comparison and tests)."""
    y0 = [np.asarray(s, dtype=np.result_type(s, 1.0)) for s in state]
    f = rhs(t, y0)
    y1 = [a + dt * b for a, b in zip(y0, f, strict=True)]
    f = rhs(t + dt, y1)
    y2 = [0.75 * a + 0.25 * (b + dt * c) for a, b, c in zip(y0, y1, f, strict=True)]
    f = rhs(t + 0.5 * dt, y2)
    return [a / 3.0 + 2.0 / 3.0 * (b + dt * c) for a, b, c in zip(y0, y2, f, strict=True)]


INTEGRATORS: dict[str, Callable[[Sequence[Array], float, float, Rhs], list[Array]]] = {
    "rk3": rk3_williamson,
    "rk3-ssp": rk3_ssp,
}


def get_integrator(name: str):
    if name not in INTEGRATORS:
        raise ValueError(f"integrator = {name!r} is not known; allowed: {', '.join(INTEGRATORS)}")
    return INTEGRATORS[name]

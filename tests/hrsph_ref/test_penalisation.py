"""Brinkman penalisation: exact penalty update (stable at dt >> eta), U_o held, porosity."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hrsph_ref import penalisation as pz
from hrsph_ref.interpolation import node_positions
from hrsph_ref.params import Physics, SolverParams
from hrsph_ref.solver import advance, choose_dt
from hrsph_ref.state import Instability, State


def _box(n: int = 32, re: float = 100.0) -> tuple[Physics, SolverParams, np.ndarray]:
    phys = Physics(dim=2, n=n, length=1.0, re=re, ma=0.1)
    return phys, SolverParams(), node_positions(phys.shape, phys.h)


def _disc(phys: Physics, x: np.ndarray, r: float = 0.25) -> tuple[np.ndarray, np.ndarray]:
    sd = (np.hypot(x[0] - 0.5, x[1] - 0.5) - r).reshape(phys.shape)
    return (sd < 0).astype(float), sd


def _run(phys, sp, pen, x, u, steps: int) -> State:
    state = State(0.0, 0, x.copy(), u.copy(), np.full(x.shape[1], phys.h**2))
    for _ in range(steps):
        dt, _, g = choose_dt(state, phys, sp, pen.limits(phys, sp))
        state = advance(state, phys, sp, dt, g, pen=pen)
    return state


def test_relax_is_the_exact_solution_and_bounded():
    u0, uo, rate = np.array([2.0, -1.0]), np.array([0.5, 0.5]), np.array([3.0, 1e12])
    u = pz.relax(u0, uo, rate, 0.1)
    assert u[0] == pytest.approx(0.5 + 1.5 * math.exp(-0.3), rel=1e-15)
    assert u[1] == 0.5  # rate dt = 1e11: exactly U_o, no overshoot
    # composing two half steps is one full step (the Strang halves of successive steps)
    assert np.allclose(pz.relax(pz.relax(u0, uo, rate, 0.05), uo, rate, 0.05), u, rtol=1e-14)


def test_uniform_flow_with_a_solid_moving_at_the_same_speed_is_exact():
    phys, sp, x = _box(24)
    chi, _ = _disc(phys, x)
    u_o = np.zeros((2, *phys.shape))
    u_o[0], u_o[1] = 0.7, -0.2
    pen = pz.Penalty(chi, u_o, eta=1e-10)
    u = np.zeros_like(x)
    u[0], u[1] = 0.7, -0.2
    s = _run(phys, sp, pen, x, u, 60)
    assert np.abs(s.u[0] - 0.7).max() < 1e-12 and np.abs(s.u[1] + 0.2).max() < 1e-12


@pytest.mark.parametrize("eta", [2e-4, 1e-8])
def test_solid_at_rest_in_fluid_stays_at_u_o_with_dt_far_above_eta(eta):
    """A disc moving at U_o = (0.5, 0) in fluid at rest (Stokes' impulsive start around it):
    the exact split update is stable at dt / eta of 3 to 1e6, and the solid's interior stays at
    U_o."""
    phys, sp, x = _box(32)
    chi, sd = _disc(phys, x)
    u_o = np.zeros((2, *phys.shape))
    u_o[0] = 0.5
    pen = pz.Penalty(chi, u_o, eta=eta)
    u = (u_o * chi[None]).reshape(2, -1)
    s = _run(phys, sp, pen, x, u, 150)
    dt = 0.8 * phys.h / phys.c  # the acoustic limit binds
    assert dt / eta > 3.0
    deep = (sd < -3 * phys.h).ravel()
    assert np.abs(s.u[0, deep] - 0.5).max() < 2e-3 and np.abs(s.u[1, deep]).max() < 2e-3
    # the fluid is dragged along: momentum moves out of the solid but stays bounded
    assert 0.0 < s.u[0, ~deep].max() <= 0.5 + 1e-2


def test_explicit_penalty_is_unstable_where_the_exact_one_is_not():
    phys, sp, x = _box(24)
    chi, _ = _disc(phys, x)
    u_o = np.zeros((2, *phys.shape))
    u_o[0] = 0.5
    dt = 0.8 * phys.h / phys.c
    eta = dt / 10.0  # RK3 is stable for dt / eta <= 2.51 only
    u = np.zeros_like(x)
    pen = pz.Penalty(chi, u_o, eta=eta, scheme="explicit")
    with pytest.raises(Instability):
        _run(phys, sp, pen, x, u, 40)
    s = _run(phys, sp, pz.Penalty(chi, u_o, eta=eta, scheme="exact"), x, u, 40)
    assert np.isfinite(s.u).all() and np.abs(s.u).max() <= 0.5 + 1e-2
    # and with eta above dt / 2.51 the explicit scheme agrees with the exact one
    pen_e = pz.Penalty(chi, u_o, eta=dt, scheme="explicit")
    pen_x = pz.Penalty(chi, u_o, eta=dt, scheme="exact")
    a, b = _run(phys, sp, pen_e, x, u, 20), _run(phys, sp, pen_x, x, u, 20)
    assert np.abs(a.u - b.u).max() < 0.05 * np.abs(b.u).max()


def test_porosity_factor_speeds_sound_by_one_over_sqrt_phi():
    """Inside a porous medium with weak drag (eta large) and the porosity factor on, linear
    sound travels at c / sqrt(phi): a standing wave's density mode crosses zero at a quarter
    period T / 4 = sqrt(phi) L / (4 c)."""
    phys, sp, x = _box(32, re=1e6)
    phi = 0.25
    pen = pz.Penalty(np.ones(phys.shape), np.zeros((2, *phys.shape)), eta=1e6, phi=phi,
                     porosity=True)
    eps = 1e-4
    m = phys.h**2 * (1.0 + eps * np.cos(2 * math.pi * x[0]))
    state = State(0.0, 0, x.copy(), np.zeros_like(x), m)
    mode = [(0.0, eps)]
    while state.t < 0.4 * math.sqrt(phi) / phys.c:
        dt, name, g = choose_dt(state, phys, sp, pen.limits(phys, sp))
        assert name == "porous"
        state = advance(state, phys, sp, dt, g, pen=pen)
        amp = 2.0 * np.mean(state.m / phys.h**2 * np.cos(2 * math.pi * x[0]))
        mode.append((state.t, amp))
    t, a = np.array(mode).T
    k = np.flatnonzero(np.diff(np.sign(a)))[0]
    t0 = t[k] - a[k] * (t[k + 1] - t[k]) / (a[k + 1] - a[k])
    quarter = math.sqrt(phi) / (4.0 * phys.c)  # L = 1
    assert t0 == pytest.approx(quarter, rel=0.01)
    # without the factor the same wave is twice as slow: still positive at T / 4
    pen.porosity = False
    state = State(0.0, 0, x.copy(), np.zeros_like(x), m)
    while state.t < quarter:
        dt, _, g = choose_dt(state, phys, sp)
        state = advance(state, phys, sp, min(dt, quarter - state.t), g, pen=pen)
    amp = 2.0 * np.mean(state.m / phys.h**2 * np.cos(2 * math.pi * x[0]))
    assert amp == pytest.approx(eps * math.cos(math.pi / 4), rel=0.02)


def test_refused_penalty_parameters():
    for kw, msg in (({"phi": 0.0}, "phi = 0.0"), ({"alpha": 2.0}, "alpha = 2.0"),
                    ({"mask": "box"}, "mask = 'box'"), ({"porosity": "yes"}, "porosity"),
                    ({"penalty_scheme": "rk4"}, "penalty_scheme"), ({"band": -1}, "band")):
        with pytest.raises(ValueError, match=msg):
            pz.PenaltyParams(**kw)
    with pytest.raises(ValueError, match="eta"):
        pz.Penalty(np.zeros((4, 4)), np.zeros((2, 4, 4)), eta=0.0)


def test_solids_on_mesh_3d_takes_the_side_of_the_surface():
    """A 3-D solid is the STL's inside by default and its outside on request: the two
    Heaviside masks add up to 1 on every node, and the inside one covers the nodes within the
    radius (a cylinder along z through the whole box)."""
    from hrsph_ref.geometry import cylinder_triangles

    phys = Physics(dim=3, n=16, length=1.0, re=1.0, ma=0.1)
    tri = cylinder_triangles((0.5, 0.5), 0.3, 128, z0=-1.0, z1=2.0)
    pp = pz.PenaltyParams()
    inside, _, sd_in = pz.solids_on_mesh(pp, phys, [(tri, (0.0, 0.0, 0.0), "rod")])
    outside, _, sd_out = pz.solids_on_mesh(pp, phys, [(tri, (0.0, 0.0, 0.0), "pipe", "outside")])
    np.testing.assert_array_equal(inside + outside, 1.0)
    np.testing.assert_allclose(sd_in, -sd_out, atol=0)
    x = node_positions(phys.shape, phys.h).reshape(3, *phys.shape)
    r = np.hypot(x[0] - 0.5, x[1] - 0.5)
    # away from the facets' chord error (0.3 (1 - cos(pi / 128)) < 1e-4), inside means r < R
    far = np.abs(r - 0.3) > 1e-3
    np.testing.assert_array_equal(inside[far], (r < 0.3)[far].astype(float))


@pytest.mark.parametrize("scheme, remesh_every", [("exact", 1), ("exact", 2), ("explicit", 2)])
def test_a_penalty_without_solids_is_the_plain_step_bit_for_bit(scheme, remesh_every):
    """chi = 0 and U_o = 0: the relaxation factor is exp(0) = 1 and the explicit rate 0, the
    masses' rate is 0 (no porosity), so the penalised step is the plain one exactly, on and
    off the nodes, and it removes no momentum."""
    from hrsph_ref.cases import get_case

    case = get_case("taylor-green-2d")
    cp = case.params(n=16)
    phys = case.physics(cp)
    sp = SolverParams(remesh_every=remesh_every)
    x, u, m = case.initial(cp, phys)
    pen = pz.Penalty(np.zeros(phys.shape), np.zeros((2, *phys.shape)), eta=1e-3,
                     scheme=scheme)
    plain, penalised = State(0.0, 0, x, u, m), State(0.0, 0, x, u, m)
    for _ in range(5):
        dt, _, g = choose_dt(plain, phys, sp)
        plain = advance(plain, phys, sp, dt, g)
        penalised = advance(penalised, phys, sp, dt, g, pen=pen)
        for k in ("x", "u", "m"):
            np.testing.assert_array_equal(getattr(penalised, k), getattr(plain, k))
        assert (penalised.strain, penalised.since_remesh) == (plain.strain, plain.since_remesh)
        np.testing.assert_array_equal(pen.drag, 0.0)
    assert plain.since_remesh == 5 % remesh_every  # (the off-node steps were taken)


def test_a_run_with_a_penalty_without_solids_records_the_plain_history(tmp_path):
    """solver.run of a case with a Penalty of no solids records, besides zero drag columns,
    the plain run's history to the last bit."""
    import dataclasses

    from hrsph_ref import solver
    from hrsph_ref.cases import get_case

    case = get_case("taylor-green-2d")
    cp = case.params(n=16, t_end=0.05)

    def no_solids(cp, phys):
        return pz.Penalty(np.zeros(phys.shape), np.zeros((2, *phys.shape)), eta=1e-3)

    sp = SolverParams(remesh_every=2)
    solver.run(case, cp, sp, tmp_path / "plain", progress=False)
    solver.run(dataclasses.replace(case, penalty=no_solids), cp, sp, tmp_path / "pen",
               progress=False)
    a, b = np.load(tmp_path / "plain/checkpoint.npz"), np.load(tmp_path / "pen/checkpoint.npz")
    assert sorted(set(b.files) - set(a.files)) == ["history/drag_x", "history/drag_y"]
    assert (b["history/drag_x"][1:] == 0.0).all() and (b["history/drag_y"][1:] == 0.0).all()
    assert a["history/step"][-1] > 4
    for k in a.files:
        if k != "__meta__":  # (the header: below, without the wall time)
            np.testing.assert_array_equal(b[k], a[k], err_msg=k)
    meta_a, meta_b = (json.loads(str(c["__meta__"])) for c in (a, b))
    meta_a.pop("wall_seconds"), meta_b.pop("wall_seconds")
    assert meta_b == meta_a

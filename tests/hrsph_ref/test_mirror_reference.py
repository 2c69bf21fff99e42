"""The octant (mirror-symmetric) spectral reference against independent computations: its
sine/cosine transforms against the series summed directly, its energy against the mean over
the unfolded box, and its time steps against the periodic solver's on the full box."""

import math

import numpy as np
import pytest

from hrsph_ref.cases import get_case
from hrsph_ref.cases.taylor_green_3d import initial_velocity
from hrsph_ref.reference import mirror as mr
from hrsph_ref.reference import spectral as sp
from hrsph_ref.reference.run import ReferenceParams, run_reference

L = 2 * math.pi


def _half_cell(u: np.ndarray, n: int) -> np.ndarray:
    """A periodic field on the nodes j h moved to the points (j + 1/2) h (Fourier shift)."""
    kf, kh = np.fft.fftfreq(n, 1.0 / n), np.fft.rfftfreq(n, 1.0 / n)
    s = [np.exp(1j * math.pi * kk / n) for kk in (kf, kf, kh)]
    ph = s[0][:, None, None] * s[1][None, :, None] * s[2][None, None, :]
    return np.stack([np.fft.irfftn(np.fft.rfftn(ui) * ph, s=(n, n, n), axes=(0, 1, 2))
                     for ui in u])


def test_transforms_sum_the_sine_cosine_series():
    g = mr.MirrorGrid(16, L)
    rng = np.random.default_rng(3)
    x = g.points()
    for parity in (mr.VELOCITY[0], mr.VORTICITY[2], mr.SCALAR):
        a = rng.standard_normal((g.kept,) * 3)
        for ax, odd in enumerate(parity):  # a sine has no wavenumber 0
            if odd:
                a[tuple(0 if i == ax else slice(None) for i in range(3))] = 0.0
        direct = np.zeros_like(x[0])
        for k in np.ndindex(a.shape):
            f = a[k]
            for ax in range(3):
                f = f * (np.sin if parity[ax] else np.cos)(k[ax] * x[ax])
            direct += f
        assert np.abs(mr.to_physical(a, parity, g) - direct).max() < 1e-12 * np.abs(direct).max()
        assert np.abs(mr.to_amplitudes(direct, parity, g) - a).max() < 1e-12


def test_mean_square_is_the_unfolded_boxs_mean():
    g = mr.MirrorGrid(16, L)
    rng = np.random.default_rng(5)
    c = mr.project(rng.standard_normal((3,) + (g.kept,) * 3) * (g.k2 < 20), g)
    for i, parity in enumerate(mr.VELOCITY):  # a sine's wavenumber 0 is no mode
        for ax, odd in enumerate(parity):
            if odd:
                c[(i,) + tuple(0 if j == ax else slice(None) for j in range(3))] = 0.0
    c = mr.project(c, g)
    box = mr.to_periodic(c, g)
    assert box.shape == (3, 16, 16, 16)
    assert mr.kinetic_energy_mean(c, g) == pytest.approx(0.5 * np.mean(np.sum(box**2, 0)),
                                                         rel=1e-12)
    assert mr.divergence_max(c, g) < 1e-12 * np.abs(box).max()
    # the unfolded field is the periodic solver's: same energy and enstrophy from its spectrum
    pg = sp.Grid(3, 16, L)
    uh = sp.forward(box, 3)
    assert sp.kinetic_energy_mean(uh, pg) == pytest.approx(mr.kinetic_energy_mean(c, g),
                                                           rel=1e-12)
    assert sp.enstrophy_mean(uh, pg) == pytest.approx(mr.enstrophy_mean(c, g), rel=1e-12)


def test_octant_steps_are_the_periodic_solvers_on_the_full_box():
    # Re 1600 Taylor-Green, 24^3 (coarse: the nonlinear transfer reaches the 2/3 cut-off)
    n, nu, dt, steps = 24, 1 / 1600, 0.05, 30
    pg, g = sp.Grid(3, n, L), mr.MirrorGrid(n, L)
    x = np.meshgrid(*[np.arange(n) * pg.h] * 3, indexing="ij")
    u0 = initial_velocity(np.stack(x))
    k, k2, mask = pg.k(), pg.k2(), pg.dealias_mask()
    uh = sp.project(sp.forward(u0, 3) * mask, k, k2)
    c, off = mr.from_periodic(u0, g)
    assert off < 1e-14
    for _ in range(steps):
        uh = sp.ifrk4_step(uh, dt, nu, pg, k, k2, mask)
        c = mr.ifrk4_step(c, dt, nu, g)
    full = _half_cell(sp.inverse(uh, pg), n)
    assert np.abs(full).max() > 0.5
    assert np.abs(mr.to_periodic(c, g) - full).max() < 1e-12
    assert mr.kinetic_energy_mean(c, g) == pytest.approx(sp.kinetic_energy_mean(uh, pg),
                                                         rel=1e-12)
    assert mr.enstrophy_mean(c, g) == pytest.approx(sp.enstrophy_mean(uh, pg), rel=1e-12)
    # and it is not trivially so: the flow has left its initial modes
    assert mr.enstrophy_mean(c, g) > 1.1 * 0.375


def test_mirror_run_writes_the_periodic_runs_numbers(tmp_path):
    case = get_case("taylor-green-3d")
    cp = case.params(n=16, re=1600.0, t_end=1.0)
    a = run_reference(case, cp, ReferenceParams(dt=0.05), tmp_path / "a", progress=False)
    b = run_reference(case, cp, ReferenceParams(dt=0.05, symmetry="mirror"), tmp_path / "b",
                      progress=False)
    assert a["status"] == b["status"] == "completed" and a["steps"] == b["steps"] == 20
    ea = np.genfromtxt(tmp_path / "a/energy.csv", delimiter=",", names=True)
    eb = np.genfromtxt(tmp_path / "b/energy.csv", delimiter=",", names=True)
    for col in ("E_k", "enstrophy", "dissipation"):
        assert eb[col] == pytest.approx(ea[col], rel=1e-11, nan_ok=True)
    assert b["divergence_max_end"] < 1e-13
    assert "octant" in b["solver"]


def test_mirror_refuses_an_asymmetric_case_or_field(tmp_path):
    iso = get_case("isotropic")
    with pytest.raises(ValueError, match="symmetry = 'mirror' is out of range"):
        run_reference(iso, iso.params(n=16), ReferenceParams(symmetry="mirror"), tmp_path / "a",
                      progress=False)
    g = mr.MirrorGrid(16, L)
    x = np.stack(np.meshgrid(*[np.arange(16) * L / 16] * 3, indexing="ij"))
    u = initial_velocity(x)
    assert mr.from_periodic(u, g)[1] < 1e-14
    u[0] += 0.01 * np.cos(x[0])  # even in x: breaks u_x's symmetry
    # the truncated sine series misses it by a part of 0.01 (the 1e-10 threshold of the run)
    assert mr.from_periodic(u, g)[1] > 1e-3
    with pytest.raises(ValueError, match="symmetry = 'foo' is out of range"):
        ReferenceParams(symmetry="foo")


def test_symmetry_check_sees_an_asymmetric_part_that_vanishes_on_the_octants_points():
    # A kept-mode f(x) with f = 0 on the m octant points exists (2 kept - 1 coefficients
    # against m conditions): 0.3 f(x) cos(y) added to u_y (odd in y) breaks the symmetry
    # where the octant's values cannot show it; the check over the whole box must.
    n = 24
    g = mr.MirrorGrid(n, L)
    xo = (np.arange(g.m) + 0.5) * g.h
    ks = np.arange(g.kept)
    basis = np.hstack([np.cos(np.outer(xo, ks)), np.sin(np.outer(xo, ks[1:]))])
    coef = np.linalg.svd(basis)[2][-1]  # a null vector: the last right-singular vector
    assert np.abs(basis @ coef).max() < 1e-12
    x = np.stack(np.meshgrid(*[np.arange(n) * g.h] * 3, indexing="ij"))

    def f(t):
        return (np.cos(np.multiply.outer(t, ks)) @ coef[:g.kept]
                + np.sin(np.multiply.outer(t, ks[1:])) @ coef[g.kept:])

    u = initial_velocity(x)
    bump = f(x[0]) * np.cos(x[1])
    assert np.abs(bump).max() > 0.1
    u[1] += 0.3 * bump
    assert mr.from_periodic(u, g)[1] > 0.01


def test_resume_refuses_the_other_kinds_checkpoint(tmp_path):
    case = get_case("taylor-green-3d")
    cp = case.params(n=16, re=1600.0, t_end=0.5)
    a = run_reference(case, cp, ReferenceParams(dt=0.05, symmetry="mirror"), tmp_path / "a",
                      progress=False)
    # an octant checkpoint is not resumed by the periodic solver, nor the other way round
    # (their states differ in kind); a run stored before the option existed counts as none
    with pytest.raises(ValueError, match="parameter symmetry = 'none' differs"):
        run_reference(case, cp, ReferenceParams(dt=0.05), tmp_path / "a", progress=False,
                      resume=True)
    run_reference(case, cp, ReferenceParams(dt=0.05), tmp_path / "b", progress=False)
    with pytest.raises(ValueError, match="parameter symmetry = 'mirror' differs"):
        run_reference(case, cp, ReferenceParams(dt=0.05, symmetry="mirror"), tmp_path / "b",
                      progress=False, resume=True)
    assert a["status"] == "completed"

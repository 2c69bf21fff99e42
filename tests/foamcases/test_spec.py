"""CaseSpec: validation, derived numbers and cell counts (no solver)."""

from __future__ import annotations

import math

import pytest

from foamcases.geometry import Grading, topology
from foamcases.spec import CaseSpec, Resolution, SpecError


def test_defaults_match_the_thesis_numbers():
    s = CaseSpec()
    # The default geometry: S_d = 0.22 gives h = 1.087 R, continuity gives R_i = 2.0 R.
    assert s.S_d == pytest.approx(0.22, rel=1e-12)
    assert s.port_height == pytest.approx(0.11 / 0.23 * 2 / (4 * 0.22), rel=1e-12)
    assert s.port_height == pytest.approx(1.087, abs=5e-4)
    assert s.inlet_radius == pytest.approx(2.0, abs=1e-12)
    assert s.flow_rate == pytest.approx(math.pi, rel=1e-12)
    assert s.nu == pytest.approx(2e-5, rel=1e-12)
    # The inlet rotation reproduces V_theta_i at r = R_i.
    assert s.rpm * 2 * math.pi / 60 * s.inlet_radius == pytest.approx(0.11, rel=1e-12)
    assert s.end_time == pytest.approx(300.0)
    assert s.start_average == pytest.approx(250.0)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"opening": 0.0}, "opening must be in (0, 1]"),
        ({"opening": 1.5}, "opening must be in (0, 1]"),
        ({"opening": -0.5}, "opening"),
        ({"R_e": 1.0}, "R_e must be in (0, R)"),
        ({"R_e": 1.2}, "R_e must be in (0, R)"),
        ({"L_c": -10.0}, "L_c must be a positive"),
        ({"L_e": 0.0}, "L_e must be a positive"),
        ({"h": -1.0}, "h must be a positive"),
        ({"L_c": 6.0}, "L_c must be >"),
        ({"model": "Smagorinsky"}, "model must be one of OEM, DOEM, LDOEM, MSM"),
        ({"mesh": "huge"}, "mesh must be one of tiny, coarse, medium, paper"),
        ({"h": 0.01}, "design swirl number S_d"),
        ({"h": 50.0}, "h must be in (0, 10 R]"),
        ({"V_theta_i": 3.0, "h": 1.087}, "design swirl number S_d"),
        ({"Re": 10.0}, "Re must be in [1e2, 1e7]"),
        ({"Re": float("nan")}, "Re must be a positive finite"),
        ({"T_1": 30.0, "T_2": 25.0}, "T_1 must be in [0, T_2)"),
        ({"np": 0}, "np (MPI ranks)"),
        ({"max_co": 0.0}, "max_co must be a positive"),
        ({"max_co": 10.0}, "max_co must be in (0, 5]"),
        ({"inlet_intensity": 0.5}, "inlet_intensity must be in [0, 0.3]"),
        ({"V_r_i": 2.0, "h": 1.087}, "R_i must be > 1.05 R"),
        ({"dt": 100.0}, "dt must be <= the write interval"),
    ],
)
def test_refused_inputs_name_the_parameter_and_range(kwargs, words):
    with pytest.raises(SpecError) as err:
        CaseSpec(**kwargs)
    assert words in str(err.value)


def test_resolution_refuses_non_positive_counts():
    with pytest.raises(SpecError, match="resolution.n_zc must be an integer >= 1"):
        Resolution(8, 3, 4, 3, 1, 4, 0, 10)


@pytest.mark.parametrize(
    "mesh, lo, hi",
    [("tiny", 5_000, 20_000), ("coarse", 85_000, 200_000), ("medium", 800_000, 1_200_000),
     ("paper", 6_500_000, 9_500_000)],
)
def test_preset_cell_counts(mesh, lo, hi):
    for opening in (1.0, 0.5):
        n = CaseSpec(mesh=mesh, opening=opening).cells
        assert lo <= n <= hi, (mesh, opening, n)


def test_cell_count_is_the_sum_over_the_layers():
    # Independent of the block list: cross-section cells times axial cells, layer by layer.
    r = Resolution(6, 2, 3, 4, 2, 5, 30, 9)
    s = CaseSpec(resolution=r, opening=0.5)
    core = r.n_t**2
    ring = {k: 4 * r.n_t * n for k, n in (("A", r.n_ra), ("B", r.n_rb), ("C", r.n_rc))}
    expect = (r.n_zl * ring["C"] + r.n_zp * (core + ring["A"] + ring["B"] + ring["C"])
              + r.n_zc * (core + ring["A"] + ring["B"]) + r.n_ze * (core + ring["A"]))
    assert s.cells == expect
    s1 = CaseSpec(resolution=r, opening=1.0)  # no lower annulus layer
    assert s1.cells == expect - r.n_zl * ring["C"]


def test_piston_level_and_layers():
    for opening in (1.0, 0.5, 0.25):
        s = CaseSpec(mesh="tiny", opening=opening)
        topo = topology(s)
        assert topo.levels["zp"] == pytest.approx(-s.port_height * opening)
        assert ("zl" in topo.levels) == (opening < 1.0)


def test_grading_spacings_sum_to_length_and_follow_the_ratio():
    g = Grading(((0.5, 0.5, 4.0), (0.5, 0.5, 0.25)))
    sizes = g.spacings(2.0, 20)
    assert sum(sizes) == pytest.approx(2.0, rel=1e-12)
    assert sizes[9] / sizes[0] == pytest.approx(4.0, rel=1e-12)
    assert sizes[-1] / sizes[10] == pytest.approx(0.25, rel=1e-12)


def test_steps_from_a_mapped_start_count_only_the_remaining_time():
    spec = CaseSpec(mesh="tiny", T_1=20.0, T_2=25.0)
    dt = spec.dt_initial
    assert spec.steps_from(0.0) == spec.steps_estimate == math.ceil(spec.end_time / dt - 1e-9)
    assert spec.steps_from(spec.end_time - 10 * dt) == 10
    # the study's mapped runs start at T = 15 of 25: 2/5 of the steps
    t15 = 15.0 * spec.t_scale
    assert spec.steps_from(t15) == pytest.approx(0.4 * spec.steps_estimate, abs=1)
    assert spec.steps_from(spec.end_time + 1.0) == 0

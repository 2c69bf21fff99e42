"""Solver-log parsing on log excerpts in OpenFOAM v1912's format."""

from __future__ import annotations

from foamcases.logs import parse_log

STEP = """Time = {t}

Courant Number mean: 0.0402 max: {co}
smoothSolver:  Solving for Ux, Initial residual = {res}, Final residual = 2.3e-07, No Iterations 2
GAMG:  Solving for p, Initial residual = 0.0224, Final residual = 0.00031, No Iterations 2
ExecutionTime = {ex} s  ClockTime = {ck} s
"""


def test_time_steps_courant_and_cost():
    text = "".join(STEP.format(t=0.01 * i, co=0.5 + 0.01 * i, res=1e-3, ex=0.5 * i, ck=i)
                   for i in range(1, 6)) + "\nEnd\n"
    st = parse_log(text)
    assert st.steps == 5 and st.time == 0.05
    assert abs(st.dt - 0.01) < 1e-12
    assert st.co_max == 0.55 and st.co_max_seen == 0.55
    assert st.execution_s == 2.5 and st.clock_s == 5.0
    assert st.ended and st.fatal is None and st.nan_line is None


def test_nan_residual_is_found_with_its_line():
    text = STEP.format(t=0.1, co=0.5, res=1e-3, ex=1, ck=1) + STEP.format(
        t=0.2, co=0.5, res="nan", ex=2, ck=2)
    st = parse_log(text)
    assert st.nan_line is not None and "nan" in st.nan_text
    assert text.splitlines()[st.nan_line - 1].startswith("smoothSolver")


def test_fatal_error_collects_its_message():
    text = STEP.format(t=0.1, co=0.5, res=1e-3, ex=1, ck=1) + """
--> FOAM FATAL ERROR:
Unknown LESModel type fooEqn

Valid LESModel types :
    kEqn
"""
    st = parse_log(text)
    assert st.fatal.startswith("--> FOAM FATAL ERROR") and "fooEqn" in st.fatal
    assert not st.ended

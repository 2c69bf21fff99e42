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


def test_diverged_linear_solver_is_found_at_its_first_line():
    # The first step of the coarse 50 % case at a Courant target of 3 (its log, lines
    # 98-103): the momentum smoother diverges, and only later does GAMG trap an FPE.
    text = STEP.format(t=0.1, co=0.5, res=1e-3, ex=1, ck=1) + """Time = 210.014928340153546

Courant Number mean: 0.238066370805 max: 3.07545863416
smoothSolver:  Solving for Ux, Initial residual = 0.0411870866478, Final residual = 4.51072309025e+239, No Iterations 1000
smoothSolver:  Solving for Uy, Initial residual = 0.0409625645411, Final residual = 5.61737019801e+239, No Iterations 1000
"""  # noqa: E501
    st = parse_log(text)
    assert "Solving for Ux" in st.nan_text and "4.51072309025e+239" in st.nan_text
    assert text.splitlines()[st.nan_line - 1].startswith("smoothSolver:  Solving for Ux")
    # a residual that ends above its start but small is not a divergence
    ok = parse_log(STEP.format(t=0.1, co=0.5, res=1e-9, ex=1, ck=1))
    assert ok.nan_line is None


def test_floating_point_exception_names_the_function_it_hit():
    # The coarse 50 % case at a Courant target of 4: the FPE trap's stack (log lines 100-104).
    text = """Courant Number mean: 0.317421297647 max: 4.10060466421
[1] #0  Foam::error::printStack(Foam::Ostream&) at ??:?
[1] #1  Foam::sigFpe::sigHandler(int) at ??:?
[1] #2  ? in /lib/x86_64-linux-gnu/libc.so.6
[1] #3  Foam::symGaussSeidelSmoother::smooth(Foam::word const&, Foam::Field<double>&) at ??:?
[1] #4  Foam::smoothSolver::solve(Foam::Field<double>&) const at ??:?
"""
    st = parse_log(text)
    assert st.fpe_frame == "Foam::symGaussSeidelSmoother::smooth" and st.fpe_line == 3
    assert parse_log(STEP.format(t=0.1, co=0.5, res=1e-3, ex=1, ck=1)).fpe_frame is None

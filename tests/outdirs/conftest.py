"""Each test here starts with Python's own SIGINT and SIGTERM handlers: a command's main run
in-process by an earlier test (``foamcases run`` installs outdirs.interrupts for the rest of
its process) must not make these tests' handling() blocks nested in its own."""

import signal

import pytest


@pytest.fixture(autouse=True)
def default_signal_handlers():
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    for s, h in old.items():
        signal.signal(s, h)

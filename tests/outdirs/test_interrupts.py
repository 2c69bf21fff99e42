"""The shared SIGINT/SIGTERM rules (outdirs.interrupts), with real signals sent to the
process itself."""

import os
import signal

import pytest

from outdirs import interrupts as it


def _kill(sig=signal.SIGTERM):
    os.kill(os.getpid(), sig)


def test_a_signal_raises_interrupted_with_its_exit_code():
    with pytest.raises(it.Interrupted) as exc, it.handling():
        _kill()
        for _ in range(1000):  # the handler runs at the next bytecode
            pass
    assert exc.value.signum == signal.SIGTERM and exc.value.exit_code == 143
    assert it.exit_code() == 143 and it.signal_of(exc.value) == signal.SIGTERM


def test_a_deferred_signal_is_raised_when_the_outermost_block_ends():
    done = []
    with pytest.raises(it.Interrupted), it.handling():
        with it.deferred():
            with it.deferred():
                _kill(signal.SIGINT)
                done.append("inner")
            done.append("outer")  # the inner block's end does not raise
        done.append("after")  # never: the outer block's end raised
    assert done == ["inner", "outer"]
    assert it.exit_code() == 130


def test_a_deferring_command_raises_only_where_it_may():
    reached = []
    with pytest.raises(it.Interrupted), it.handling(deferred=True):
        _kill()
        reached.append("bookkeeping")  # kept while the command defers
        with it.deferred():
            pass  # the command defers as a whole: the end of a block does not raise
        reached.append("still")
        with it.interruptible():
            reached.append("never")
    assert reached == ["bookkeeping", "still"]


def test_a_second_signal_is_counted_never_raised():
    seen = []
    with pytest.raises(it.Interrupted), it.handling(on_repeat=seen.append):
        try:
            _kill()
            for _ in range(1000):
                pass
        except it.Interrupted:
            _kill(signal.SIGINT)  # during the clean-up
            for _ in range(1000):
                pass
            raise
    assert it.repeated() == 1 and seen == [signal.SIGINT]
    assert it.exit_code() == 143  # the first signal's


def test_the_callers_handlers_come_back():
    before = signal.getsignal(signal.SIGTERM)
    with it.handling():
        assert signal.getsignal(signal.SIGTERM) is not before
    assert signal.getsignal(signal.SIGTERM) is before

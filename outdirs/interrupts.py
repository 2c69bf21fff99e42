"""SIGINT and SIGTERM as a clean stop: the rules every command of the project shares.

Under ``handling()`` the first SIGINT (Ctrl-C) or SIGTERM (``kill``, a batch system's time
limit) raises ``Interrupted``, a KeyboardInterrupt that keeps the signal, so that the command
can keep what it wrote and exit 128 + signum (130, 143): a batch system or an ``&&`` chain
sees that it did not finish.

Where an exception must not appear, the signal is kept instead and raised later:

- inside ``deferred()``: bookkeeping that must be written whole, and every call into native
  code that runs Python callbacks (VTK's readers call observers; an exception raised in one
  leaves VTK's state broken and the process can die of SIGSEGV instead of exiting 143);
- when ``handling(deferred=True)``: everywhere except inside ``interruptible()`` (a runner
  that waits on a child process most of its time).

A kept signal is raised at the end of the outermost ``deferred()`` (unless it is told to keep
it), at the entry of ``interruptible()`` or by ``raise_pending()``. A second signal never
raises (it would cut the clean-up short); it is counted (``repeated()``) and, if given,
``on_repeat`` is called.
"""

from __future__ import annotations

import atexit
import contextlib
import signal
import threading
from collections.abc import Callable, Iterator

__all__ = ["SIGNALS", "Interrupted", "handling", "deferred", "interruptible", "raise_pending",
           "stop_signal", "signal_of", "exit_code", "repeated"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped the command; a KeyboardInterrupt, so that code that handles
    Ctrl-C handles a SIGTERM alike."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"interrupted by {signal.Signals(signum).name}")
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class _State:
    def __init__(self, deferred: bool = False,
                 on_repeat: Callable[[int], None] | None = None) -> None:
        self.signum: int | None = None  # the first stop signal
        self.raised = False  # Interrupted was raised for it
        self.deferred = deferred
        self.repeats = 0
        self.on_repeat = on_repeat


_state = _State()


def _handler(signum: int, frame: object) -> None:
    if _state.signum is None:
        _state.signum = signum
        if not _state.deferred:
            _state.raised = True
            raise Interrupted(signum)
        return
    _state.repeats += 1
    if _state.on_repeat is not None:
        _state.on_repeat(signum)


def _ours() -> bool:
    return all(signal.getsignal(s) is _handler for s in SIGNALS)


@contextlib.contextmanager
def handling(deferred: bool = False,
             on_repeat: Callable[[int], None] | None = None) -> Iterator[None]:
    """SIGINT and SIGTERM handled as above while the body runs; the caller's handlers are
    restored after, so that a caller (a test run, say) keeps its own. Nested inside another
    handling(), the outer one's state is kept. Outside the main thread signals cannot be
    set: the body runs with the defaults."""
    if threading.current_thread() is not threading.main_thread() or _ours():
        yield
        return
    old = {s: signal.getsignal(s) for s in SIGNALS}
    _state.__init__(deferred, on_repeat)
    for s in SIGNALS:
        signal.signal(s, _handler)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _at_exit() -> None:
    # As it shuts down, CPython sets SIG_DFL where a Python handler was: a signal after the
    # first, landing then, would kill the process instead of being counted.
    if _ours() and _state.signum is not None:
        for s in SIGNALS:
            signal.signal(s, signal.SIG_IGN)


def install(deferred: bool = False, on_repeat: Callable[[int], None] | None = None) -> None:
    """handling() for the rest of the process (a command line's main), its shutdown too:
    after a stop signal, later ones are ignored while the interpreter exits."""
    if threading.current_thread() is threading.main_thread() and not _ours():
        _state.__init__(deferred, on_repeat)
        for s in SIGNALS:
            signal.signal(s, _handler)
        atexit.unregister(_at_exit)
        atexit.register(_at_exit)


def raise_pending() -> None:
    """Raise Interrupted for a signal that was kept and not raised yet."""
    if _state.signum is not None and not _state.raised:
        _state.raised = True
        raise Interrupted(_state.signum)


@contextlib.contextmanager
def deferred(raise_at_end: bool = True) -> Iterator[None]:
    """A signal in the body is kept, not raised; it is raised when the outermost deferred()
    ends, unless the command as a whole defers (handling(deferred=True)). With
    raise_at_end=False it stays kept after the block, for a later interruptible() or
    raise_pending() and for exit_code(): a run whose set-up and final writes are one such
    block ends with its summary, not with an exception, when the signal comes in its final
    writes (hrsph_ref's runs)."""
    old, _state.deferred = _state.deferred, True
    try:
        yield
    finally:
        _state.deferred = old
    if not old and raise_at_end:
        raise_pending()


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """A signal in the body raises Interrupted; one kept before is raised at the entry."""
    old, _state.deferred = _state.deferred, False
    try:
        raise_pending()
        yield
    finally:
        _state.deferred = old


def stop_signal() -> int | None:
    """The first SIGINT or SIGTERM, or None."""
    return _state.signum


def signal_of(exc: BaseException) -> int:
    """The signal of an interrupt (a plain KeyboardInterrupt is Ctrl-C's SIGINT)."""
    return getattr(exc, "signum", None) or _state.signum or signal.SIGINT


def exit_code(code: int = 0) -> int:
    """128 + the stop signal if one came (130 for SIGINT, 143 for SIGTERM), else code."""
    return 128 + _state.signum if _state.signum is not None else code


def repeated() -> int:
    """How many signals came after the first."""
    return _state.repeats

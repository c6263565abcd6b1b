"""Stop signals of a command: Ctrl-C (SIGINT), SIGTERM and SIGHUP.

The first signal raises ``KeyboardInterrupt`` (:class:`Stopped` for SIGTERM and
SIGHUP) where the command is, so a run saves its partial result. While a result
is being saved (:func:`holding_signals`), and after the first signal, further
signals are only recorded: saving the result survives them. The third signal
aborts anyway (a command that hangs can always be stopped).

A signal whose ``KeyboardInterrupt`` was swallowed (raised inside a C callback)
is still recorded: :func:`raise_if_stopped` raises it at the next check, and
:func:`stop_requested` tells a command it came. While numba compiles a kernel
(in the main thread) the first signal is held back as well: an interrupt inside
the compiler can leave numba unable to compile again, so the command stops at its
next check after the compile (a run at its first progress report, with its
partial result).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator

#: Signals that stop a command as Ctrl-C does (exit 128 + the signal).
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP")
                     if hasattr(signal, name))
#: The signal that aborts even while a result is being saved.
ABORT_AT = 3


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Ctrl-C would be (so a run saves its partial result)."""

    def __init__(self, signum: int):
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.signum = signum


class _State:
    """The signals received during the current command and whether a result is
    being saved (``holding``)."""

    def __init__(self):
        self.received: list[int] = []
        self.holding = 0
        self.compiling = 0


_state = _State()


def stop_signal() -> int:
    """The signal that stopped the command (the first one received; SIGINT when none)."""
    return _state.received[0] if _state.received else signal.SIGINT


def stop_requested() -> bool:
    """Whether a stop signal came during the current command."""
    return bool(_state.received)


def interrupted_code() -> int:
    """The exit code of an interrupted command: 128 + the signal."""
    return 128 + stop_signal()


def _interrupt(signum: int) -> KeyboardInterrupt:
    return KeyboardInterrupt() if signum == signal.SIGINT else Stopped(signum)


def raise_if_stopped(*, holding_too: bool = False) -> None:
    """Raise the interrupt of a signal that came (its own raise may have been
    swallowed, or held back); nothing while a result is being saved, unless
    ``holding_too`` (a point where the command can stop cleanly)."""
    if _state.received and (holding_too or not _state.holding):
        raise _interrupt(_state.received[0])


def _handler(signum, frame) -> None:
    _state.received.append(signum)
    count = len(_state.received)
    if count >= ABORT_AT or (count == 1 and not _state.holding):
        raise _interrupt(signum)
    if count >= 2 or _state.compiling:
        text = (b"adaptive-rfpt: stopping once the kernels are compiled (a third signal "
                b"aborts)\n" if _state.compiling else
                b"adaptive-rfpt: saving the result first (a third signal aborts)\n")
        with contextlib.suppress(OSError):  # os.write: print() is not safe in a handler
            os.write(2, text)


@contextlib.contextmanager
def holding_signals() -> Iterator[None]:
    """During the block a stop signal is recorded, not raised (the third aborts):
    a result being saved survives a second Ctrl-C or SIGTERM."""
    _state.holding += 1
    try:
        yield
    finally:
        _state.holding -= 1


def _hold_while_compiling(event) -> None:
    """Stop signals are held back while the main thread compiles (module docstring)."""
    if threading.current_thread() is not threading.main_thread():
        return
    step = 1 if event.is_start else -1
    _state.compiling += step
    _state.holding += step


def _compile_listener():
    """``(numba's event module, a listener of its compile events)``, or None (numba
    missing or without events)."""
    try:
        from numba.core import event
    except ImportError:
        return None
    if not hasattr(event, "Listener"):
        return None

    class CompileHold(event.Listener):
        def on_start(self, e) -> None:
            _hold_while_compiling(e)

        def on_end(self, e) -> None:
            _hold_while_compiling(e)

    return event, CompileHold()


@contextlib.contextmanager
def stop_signals_raise() -> Iterator[None]:
    """During the block Ctrl-C, SIGTERM and SIGHUP follow the rules of this module."""
    _state.received.clear()
    _state.holding = 0
    _state.compiling = 0
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {sig: signal.signal(sig, _handler) for sig in (signal.SIGINT, *STOP_SIGNALS)}
    listening = _compile_listener()
    if listening is not None:
        listening[0].register("numba:compile", listening[1])
    try:
        yield
    finally:
        if listening is not None:
            listening[0].unregister("numba:compile", listening[1])
        for sig, previous in old.items():
            signal.signal(sig, previous)


__all__ = ["ABORT_AT", "STOP_SIGNALS", "Stopped", "holding_signals", "interrupted_code",
           "raise_if_stopped", "stop_requested", "stop_signal", "stop_signals_raise"]

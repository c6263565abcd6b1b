"""The stop-signal rules of a command (adaptive_rfpt.cli.signals)."""

import os
import signal

import numba
import pytest
from numba.core import event

from adaptive_rfpt.cli.signals import raise_if_stopped, stop_requested, stop_signals_raise

posix = pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")


class _SignalOnCompile(event.Listener):
    """Sends SIGINT to this process when a compile starts (once)."""

    def __init__(self):
        self.sent = False

    def on_start(self, e):
        if not self.sent:
            self.sent = True
            os.kill(os.getpid(), signal.SIGINT)

    def on_end(self, e):
        pass


@posix
def test_a_signal_while_numba_compiles_is_held_until_the_compile_ends():
    """An interrupt raised inside numba's compiler can leave numba unable to compile
    again: the signal is recorded, the compile completes, the next check stops."""

    @numba.njit(cache=False)
    def twice(x):
        return 2.0 * x

    sender = _SignalOnCompile()
    with stop_signals_raise():
        event.register("numba:compile", sender)
        try:
            assert twice(3.0) == 6.0  # compiled to the end despite the signal
        finally:
            event.unregister("numba:compile", sender)
        assert sender.sent and stop_requested()
        with pytest.raises(KeyboardInterrupt):
            raise_if_stopped()

    @numba.njit(cache=False)
    def thrice(x):
        return 3.0 * x

    assert thrice(2.0) == 6.0  # numba still compiles


@posix
def test_outside_a_compile_the_first_signal_raises_at_once():
    with stop_signals_raise(), pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10**6):  # the handler runs at the next bytecode
            pass

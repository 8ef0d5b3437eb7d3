"""Ctrl-C during a solve: stop IPOPT at its next iteration and raise ``KeyboardInterrupt``.

CasADi checks for Ctrl-C inside its own calls and consumes the signal: a long
solve then ended as "did not converge", the command went on to the next
case, and a second Ctrl-C was swallowed too. Here, while a solve runs in the
main thread, SIGINT only sets a flag; an iteration callback of the solver
(``casadi.Callback``, called by IPOPT once per iteration) returns non-zero
once the flag is set, which stops IPOPT, and the solve then raises
``KeyboardInterrupt`` for the caller (the command line exits 130).
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

import casadi as ca

__all__ = ["StopOnInterrupt", "interruptible"]


class StopOnInterrupt(ca.Callback):
    """An IPOPT iteration callback that asks the solver to stop once ``stop`` is set.

    It reads nothing of the iterate: its inputs are empty, which spares CasADi
    the conversion of every vector at every iteration (half the callback's cost)."""

    def __init__(self):
        ca.Callback.__init__(self)
        self.stop = False
        self.construct("stop_on_interrupt", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        return [1 if self.stop else 0]


@contextmanager
def interruptible(callback: StopOnInterrupt):
    """While inside, SIGINT sets ``callback.stop`` (main thread only;
    elsewhere the signal is left as it is); on leaving, the handler that was
    there is restored, and a stop that happened raises ``KeyboardInterrupt``."""
    callback.stop = False
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_sigint(signum, frame):
        callback.stop = True

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if callback.stop:
        raise KeyboardInterrupt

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
import numpy as np

__all__ = ["StopOnInterrupt", "interruptible", "STALL_AFTER", "STALL_WINDOW", "STALL_TURNS", "STALL_NET"]


# A solve that cycles: after STALL_AFTER iterations, the objective over the last
# STALL_WINDOW went up and down in turn at least STALL_TURNS of the time, by more than
# rounding, and ended within STALL_NET of its total variation of where it began. IPOPT's
# adaptive barrier rule cycled so on a time-energy problem with a drive (a two-step cycle,
# full steps accepted, the dual infeasibility stuck at 0.25) until its iteration limit;
# another rule solves it in 25 iterations.
STALL_AFTER, STALL_WINDOW, STALL_TURNS, STALL_NET = 60, 30, 0.8, 0.1
_F = ca.nlpsol_out().index("f")  # the objective among the solver's outputs, the callback's inputs


class StopOnInterrupt(ca.Callback):
    """An IPOPT iteration callback that asks the solver to stop once ``stop`` is set,
    or, while ``watch`` is set, once the solve cycles (``stalled``, ``STALL_AFTER``).

    It reads only the objective of the iterate (its other inputs are empty) through
    CasADi's buffer interface: no vector is converted at any iteration."""

    def __init__(self):
        ca.Callback.__init__(self)
        self.stop = False
        self.watch(False)
        self.construct("stop_on_interrupt", {})

    def watch(self, enabled: bool) -> None:
        """Look for a cycle in the next solve (or not); forget the last one's."""
        self.watching, self.stalled, self.objectives = bool(enabled), False, []

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(1, 1) if i == _F else ca.Sparsity(0, 0)

    def has_eval_buffer(self):
        return True

    def eval_buffer(self, arg, res):
        if not self.stop and self.watching:
            self.objectives.append(float(np.frombuffer(arg[_F], dtype=float)[0]))
            self.stalled = _cycles(self.objectives)
        np.frombuffer(res[0], dtype=float)[0] = 1.0 if self.stop or self.stalled else 0.0
        return 0


def _cycles(objectives: list[float]) -> bool:
    """Whether the objective history shows a cycle (``STALL_AFTER``)."""
    if len(objectives) < STALL_AFTER:
        return False
    f = np.asarray(objectives[-STALL_WINDOW - 1:])
    steps = np.diff(f)
    moving = np.abs(steps) > 1e-9 * max(1.0, float(np.max(np.abs(f))))
    turns = np.sum((steps[1:] * steps[:-1] < 0) & moving[1:] & moving[:-1])
    going_nowhere = abs(f[-1] - f[0]) < STALL_NET * np.sum(np.abs(steps))  # a zig-zag descent goes on
    return bool(turns >= STALL_TURNS * (steps.size - 1) and going_nowhere)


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

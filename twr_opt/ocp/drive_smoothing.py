"""The width of the drive model's smoothing: narrowed where it misses the battery energy, wider to start.

The NLP smooths the gearbox's direction switch and the battery's ``max(P, 0)``
``DRIVE_EPS`` wide (``transcription.py``): a stiffer model stalled IPOPT from a
cold start. On a motion that runs near zero wheel power (downhill, coasting,
gentle braking) that smoothing alone puts the battery energy 2-8 % off the
exact model (12 V drives, N = 100, hermite-simpson, the paper's slope downhill,
T = 12-20 s), and the result is rightly invalid. The dense check measures it
(``OptimalProfile.battery_energy_smoothed`` against ``battery_energy``); where
it exceeds ``SHARPEN_TARGET`` of the battery tolerance, the problem is solved
again warm from its optimum with the width halved, round after round, until
the smoothing meets that target or ``SHARPEN_ROUNDS`` are spent. Halving,
because the width cut tenfold at once left 10 of 22 such runs at IPOPT's
iteration limit, and halving took 4-9 iterations a round on most of them.
A round that does not converge within ``SHARPEN_MAX_ITER`` is tried once more
with a gentler cut (``STEPS``); should that fail too, the loop ends and the
result is the last that converged (its verdict says what it misses, its
message that the narrowing stopped). Its iterations and time count every
round; ``start`` ends ``"then sharpened"``, ``drive_eps`` is the width.

The other way, a cold solve with a drive that does not converge is started
again on a model ``WIDER`` times as smooth and brought back to the problem's
width by halving it, warm (``from_wider``), before the barrier rules and the
easier problems of ``fallbacks.py``. Min-energy with the 12 V 20:1 drive
downhill (T = 8 s, hermite-simpson, N = 100, dragging), which fails cold at
0.2 W: from 1.6 W back to 0.2 W in 3 rounds, 334 iterations in all, where the
fallbacks took 661 to the same energy. (The propelling layout failed there too until the
NLP built the drive's terms once; it now solves cold, in 70 iterations.)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from .judge import BATTERY_TOL
from .result import OptimalProfile

__all__ = ["SHARPEN_ROUNDS", "SHARPEN_MAX_ITER", "SHARPEN_TARGET", "WIDER", "needs_sharpening", "sharpened",
           "from_wider"]

SHARPEN_ROUNDS = 6  # 0.2 W down to 3 mW at most
SHARPEN_MAX_ITER = 80
SHARPEN_TARGET = 0.5  # of BATTERY_TOL: room left for the quadrature's own miss
WIDER = 8  # the restart's width, times the problem's: 1.6 W from 0.2, three halvings back
STEPS = (0.5, 0.75)  # the width's cut a round, and a gentler one should that not converge


def smoothing_share(result: OptimalProfile) -> float:
    """How far the smoothed drive model's battery energy is from the exact one's on the
    dense grid, relative (to at least 1 J); NaN without a drive."""
    exact = result.battery_energy
    return abs(result.battery_energy_smoothed - exact) / max(abs(exact), 1.0)


def needs_sharpening(result: OptimalProfile) -> bool:
    """A solved profile whose smoothing alone uses more than ``SHARPEN_TARGET`` of the tolerance."""
    share = smoothing_share(result) if result.success else math.nan
    return bool(share > SHARPEN_TARGET * BATTERY_TOL)  # NaN (no drive): False


def sharpened(result: OptimalProfile,
              solve_warm: Callable[[float, str, tuple[int, float]], OptimalProfile]) -> OptimalProfile:
    """``result``, or its re-solves at narrower smoothing (module notes).

    ``solve_warm(eps, start, spent)`` solves warm from the last optimum with the width
    ``eps`` (W), reporting ``start`` and counting ``spent`` (iterations, seconds) as its own.
    """
    start = result.start
    for _ in range(SHARPEN_ROUNDS):
        if not needs_sharpening(result):
            break
        for step in STEPS:
            eps = result.drive_eps * step
            spent = (result.iterations, result.solve_time)
            trial = solve_warm(eps, f"{start} then sharpened", spent)
            if trial.success:
                break
            result = _charged(result, trial)  # this round's cost counts, whatever comes of it
        if not trial.success:  # the last that converged
            return dataclasses.replace(result, message=f"{result.message}; narrowing the drive's smoothing "
                                       f"below {result.drive_eps:.3g} W did not converge ({trial.status})")
        result = trial
    return result


def _charged(result: OptimalProfile, failed: OptimalProfile) -> OptimalProfile:
    """``result`` with the iterations and time of ``failed``, an attempt after it (they include its own)."""
    return dataclasses.replace(result, iterations=failed.iterations, solve_time=failed.solve_time)


def from_wider(failed: OptimalProfile, solve: Callable[[float, bool, str, tuple[int, float]], OptimalProfile],
               eps: float) -> OptimalProfile:
    """A cold solve that did not converge (``failed``), again from ``WIDER`` times the width
    ``eps`` (W), halved back to it warm. ``solve(width, warm, start, spent)`` solves at
    ``width``, cold from the problem's start or warm from the last optimum. Returns the
    solve at ``eps``, or ``failed`` with the cost of every attempt and their ``start``."""
    width = WIDER * eps
    spent = (failed.iterations, failed.solve_time)
    trial = solve(width, False, f"{failed.start} then from {width:g} W", spent)
    while trial.success and trial.drive_eps > eps:
        trial = solve(max(trial.drive_eps / 2, eps), True, trial.start, (trial.iterations, trial.solve_time))
    if trial.success:
        return trial
    return dataclasses.replace(failed, iterations=trial.iterations, solve_time=trial.solve_time,
                               start=trial.start)

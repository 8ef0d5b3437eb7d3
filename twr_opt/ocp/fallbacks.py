"""What a cold solve that does not converge tries next (``VelocityProfileProblem.solve``).

No one rule for IPOPT's barrier parameter converges everywhere. Time-energy
with a drive on the paper's path (4 drives, w = 0.001..1, both layouts,
gamma = 0 and pi/24, radau-3, N = 100): the adaptive quality-function rule
(IPOPT's default here) cycled to its 300-iteration limit on 2 of 64 cases,
LOQO's rule on 1 other, probing on 2; the monotone rule solved the first in
43. Min-energy with the 12 V 20:1 drive downhill (gamma = -pi/24, T = 8 s,
Hermite-Simpson, N = 100) failed under every rule, and on the trapezoidal
scheme too (but for rounding-level luck: the first solve in a process once
took 106 iterations); from the min-torque solution of the same duration (11
iterations) it took 72-109 (LOQO's rule after the default cycled), on the
trapezoidal scheme 105. So, in turn: LOQO's rule; a start from an easier
problem (``EasierStart``) with the default rule, then LOQO's; the monotone
rule (from it too, where there is one); each attempt with another after it is
stopped where it cycles (``interrupt.STALL_AFTER``). With a drive, a smoother
drive model comes before all of these (``drive_smoothing.from_wider``): that
min-energy case then takes 126-314 iterations in all, the failed cold attempt
included.
"""

from __future__ import annotations

import dataclasses

__all__ = ["FALLBACKS", "RETRIED", "STALLED", "EasierStart", "with_cost"]

# (name, IPOPT options, whether it starts from the easier problem's solution, where there is one)
FALLBACKS = (("loqo", {"mu_oracle": "loqo"}, False), ("", {}, True), ("loqo", {"mu_oracle": "loqo"}, True),
             ("monotone", {"mu_strategy": "monotone"}, True))
STALLED = "Stopped_Cycling"  # an attempt stopped where it cycled
# Failures another attempt may mend (a local infeasibility is left as it is, diagnosed).
RETRIED = frozenset({"Maximum_Iterations_Exceeded", "Restoration_Failed", "Error_In_Step_Computation",
                     "Invalid_Number_Detected", STALLED})


class EasierStart:
    """A start from an easier problem on the same nodes, limits and design freedom (``nlp``:
    ``VelocityProfileProblem``, built at a first need): for a fixed duration other than
    min-torque, min-torque of the same scheme (convex but for the path's geometry, and
    near in shape); else, on another scheme, the same objective on the trapezoidal one;
    ``name`` None where there is none (min-torque, or the trapezoidal scheme already)."""

    def __init__(self, nlp: type, dynamics, spec, scheme: str, nodes, limits, vary_design: bool):
        if spec.fixed_duration and spec.name != "min-torque":
            self.name, objective = "from min-torque", "min-torque"
        elif scheme != "trapezoidal" and spec.name != "min-torque":
            self.name, objective, scheme = "from trapezoidal", spec.name, "trapezoidal"
        else:
            self.name = objective = None
        self._build = lambda: nlp(dynamics, objective, scheme, nodes=nodes, limits=limits,
                                  vary_design=vary_design)
        self._problem = None

    def solve(self, given: dict):
        """The easier problem's ``solve(**given)`` (what it does not take left out; its
        success to be checked), or None where there is none."""
        if self.name is None:
            return None
        if self._problem is None:
            self._problem = self._build()
        if not self._problem.spec.weighted:
            given = {k: v for k, v in given.items() if k != "weight"}
        return self._problem.solve(**given)


def with_cost(result, other):
    """``result`` with ``other``'s iterations and solve time added (``other`` None: as it is)."""
    if other is None:
        return result
    return dataclasses.replace(result, iterations=result.iterations + other.iterations,
                               solve_time=result.solve_time + other.solve_time)

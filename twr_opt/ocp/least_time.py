"""Whether a fixed duration is below the least time the same limits allow: the diagnosis of a failed solve.

A min-torque or min-energy solve that fails may simply have been given too
short a ``T``. The least time of the same limits on the same nodes says so in
a sentence, and the solve is then not repeated with other barrier rules (none
would help). It comes from the cone program where that applies
(``conic_program.conic_applies``: torque and wheel-speed limits, traction
optional, no drive, no route conditions) and the problem is on the
trapezoidal scheme (the cone program's: the same least time, to 1e-9); else
from the min-time NLP of the problem's own scheme and nodes (a drive, a route,
another scheme), whose failure says nothing (it may not have converged). The
least-time problem is built at the first failure only (a successful solve
pays nothing); a design other than the problem's own gets no note.
"""

from __future__ import annotations

import numpy as np

from .conic_program import conic_applies
from .path_dynamics import PathDynamics

__all__ = ["LeastTime", "MARGIN"]

MARGIN = 1e-3  # T within this (relative) above the least time counts as at it
_LIMITS = ("torque_limit", "wheel_speed_limit", "friction", "lift_off")


class LeastTime:
    """The least time of a fixed-duration problem's limits on its nodes, for ``note``.

    ``nlp`` is ``VelocityProfileProblem``, of which the min-time of the same scheme,
    nodes and limits is built where the cone program does not apply.
    """

    def __init__(self, dynamics: PathDynamics, nodes: np.ndarray, limits, scheme: str, vary_design: bool,
                 nlp: type):
        self.dynamics, self.nodes, self.limits = dynamics, np.asarray(nodes, dtype=float), tuple(limits)
        self.vary_design = vary_design
        self.cone = (scheme == "trapezoidal" and {"torque_limit", "wheel_speed_limit"} <= set(self.limits)
                     and conic_applies(dynamics.tracking.path, "min-time", self.limits, None))
        self._nlp, self.scheme = nlp, scheme
        self._problem = None

    def note(self, values: dict) -> str:
        """'' where no least time is known or ``values["duration"]`` is above it; else why the
        duration cannot be met, as a sentence."""
        if self.vary_design:
            return ""
        if self._problem is None:
            try:
                self._problem = self._build()
            except ValueError:  # no min-time of these limits (none bounds the speed)
                self._problem = False
        if self._problem is False:
            return ""
        given = {k: values[k] for k in _LIMITS if k in values}
        if "drive_params" in values:
            given["drive"] = values["drive_params"]
        graded = np.all(np.isfinite(self.dynamics.conditions.grades))  # the route's own grades
        least = self._problem.solve(gamma=None if graded else values["gamma"], **given,
                                    **({"smoothing": 0.0} if self.cone else {}))
        if not least.success:  # the cone program's failure is an infeasibility, the NLP's need not be
            return f"no motion holds these limits ({least.message})" if self.cone else ""
        T = float(values["duration"])
        if T >= least.duration * (1 + MARGIN):
            return ""
        return (f"T = {T:.4g} s is below the least time these limits allow on this grid, "
                f"{least.duration:.4g} s (min-time)")

    def _build(self):
        if self.cone:
            from .conic_min_time import ConicMinTime  # it builds on the NLP's modules

            box_and_traction = [k for k in self.limits if k in _LIMITS]
            return ConicMinTime(self.dynamics, nodes=self.nodes, limits=box_and_traction)
        return self._nlp(self.dynamics, "min-time", self.scheme, nodes=self.nodes, limits=self.limits)

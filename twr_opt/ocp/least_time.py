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

Each case's least time is kept (its limits, grade and design: all but the
duration). With the cone program's, exact on the grid, a later duration below it
is refused before any solve (``refusal``): a sweep of ``T`` pays one failed
solve, not one a point. The NLP's least time is a local optimum: it only
explains a failure.
"""

from __future__ import annotations

import numpy as np

from .conic_program import conic_applies
from .path_dynamics import PathDynamics

__all__ = ["LeastTime", "MARGIN", "EXACT"]

MARGIN = 1e-3  # T within this (relative) above the least time counts as at it
EXACT = 1e-6  # the cone program's least time, to this (relative): a T further below it has no motion
_KEPT = 256  # cases whose least time is kept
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
        self._found: dict[bytes, tuple[float, str]] = {}  # each case's (least time, why none), as _least

    def note(self, values: dict) -> str:
        """'' where no least time is known or ``values["duration"]`` is above it; else why the
        duration cannot be met, as a sentence."""
        found = self._least(values)
        if found is None:
            return ""
        least, why = found
        if why:
            return why
        return _below(values, least) if values["duration"] < least * (1 + MARGIN) else ""

    def refusal(self, values: dict) -> str:
        """Why ``values["duration"]`` cannot be met, before a solve: where the cone program
        has found the least time of the same case already and the duration is below it; else ''."""
        if not self.cone or self.vary_design:
            return ""
        found = self._found.get(self._key(values))
        if found is None or found[1] or values["duration"] >= found[0] * (1 - EXACT):
            return ""
        return _below(values, found[0])

    def _least(self, values: dict) -> tuple[float, str] | None:
        """(the least time of ``values``' case (s), ''), or (NaN, why there is none) where the
        cone program finds no motion; None where nothing is known. Solved once a case."""
        if self.vary_design:
            return None
        if self._problem is None:
            try:
                self._problem = self._build()
            except ValueError:  # no min-time of these limits (none bounds the speed)
                self._problem = False
        if self._problem is False:
            return None
        key = self._key(values)
        if key in self._found:
            return self._found[key]
        given = {k: values[k] for k in _LIMITS if k in values}
        if "drive_params" in values:
            given["drive"] = values["drive_params"]
        graded = np.all(np.isfinite(self.dynamics.conditions.grades))  # the route's own grades
        least = self._problem.solve(gamma=None if graded else values["gamma"], **given,
                                    **({"smoothing": 0.0} if self.cone else {}))
        if least.success:
            found = (least.duration, "")
        elif self.cone:  # the cone program's failure is an infeasibility, the NLP's need not be
            found = (np.nan, f"no motion holds these limits ({least.message})")
        else:
            return None
        if len(self._found) >= _KEPT:
            self._found.pop(next(iter(self._found)))
        self._found[key] = found
        return found

    @staticmethod
    def _key(values: dict) -> bytes:
        """The case of ``values``: everything but the duration that sets the least time."""
        numbers = [values["gamma"], *(values.get(k, np.nan) for k in _LIMITS)]
        arrays = (numbers, values["params"], values.get("drive", ()))
        return b"|".join(np.asarray(a, dtype=float).tobytes() for a in arrays)

    def _build(self):
        if self.cone:
            from .conic_min_time import ConicMinTime  # it builds on the NLP's modules

            box_and_traction = [k for k in self.limits if k in _LIMITS]
            return ConicMinTime(self.dynamics, nodes=self.nodes, limits=box_and_traction)
        return self._nlp(self.dynamics, "min-time", self.scheme, nodes=self.nodes, limits=self.limits)


_NAMED = {"torque_limit": "torque limit {:g} N m", "wheel_speed_limit": "wheel speed limit {:g} rad/s",
          "friction": "friction {:g}", "lift_off": "lift-off margin {:g} N"}


def _below(values: dict, least: float) -> str:
    limits = [text.format(values[k]) for k, text in _NAMED.items() if k in values]
    limits += [f"the drive ({values['drive_params'].voltage:g} V)"] if "drive_params" in values else []
    return (f"T = {float(values['duration']):.4g} s is below the least time these limits allow on this grid, "
            f"{least:.4g} s (min-time; {', '.join(limits)})")

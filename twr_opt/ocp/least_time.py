"""Whether a fixed duration is below the least time the same limits allow: the diagnosis of a failed solve.

A min-torque (or any fixed-duration) solve that fails may simply have been
given too short a ``T``. Where the cone program applies (``conic_program.
conic_applies``: torque and wheel-speed limits, traction optional, no drive,
no route conditions, the problem's own design) and the problem is on the
trapezoidal scheme (the cone program's: the same least time, to 1e-9; another
scheme's differs by a little, which would blame a duration it can meet), its
least time on the same nodes says so in a sentence, and the solve is not repeated with other barrier
rules (none would help). The cone program is built at the first failure only
(a successful solve pays nothing).
"""

from __future__ import annotations

import numpy as np

from .conic_program import conic_applies
from .path_dynamics import PathDynamics

__all__ = ["LeastTime", "MARGIN"]

MARGIN = 1e-3  # T within this (relative) above the least time counts as at it


class LeastTime:
    """The least time of a fixed-duration problem's limits on its nodes, for ``note``."""

    def __init__(self, dynamics: PathDynamics, nodes: np.ndarray, limits, scheme: str, vary_design: bool):
        self.dynamics, self.nodes, self.limits = dynamics, np.asarray(nodes, dtype=float), tuple(limits)
        self.applies = (scheme == "trapezoidal" and not vary_design
                        and {"torque_limit", "wheel_speed_limit"} <= set(self.limits)
                        and conic_applies(dynamics.tracking.path, "min-time", self.limits, None))
        self._conic = None

    def note(self, values: dict) -> str:
        """'' where the cone program does not apply or ``values["duration"]`` is above the least
        time; else why the duration cannot be met, as a sentence."""
        if not self.applies:
            return ""
        if self._conic is None:
            from .conic_min_time import ConicMinTime  # it builds on the NLP's modules

            self._conic = ConicMinTime(self.dynamics, nodes=self.nodes, limits=self.limits)
        given = {k: values[k] for k in self._conic.limits if k in values}
        least = self._conic.solve(gamma=values["gamma"], **given, smoothing=0.0)
        if not least.success:
            return f"no motion holds these limits ({least.message})"
        T = float(values["duration"])
        if T >= least.duration * (1 + MARGIN):
            return ""
        return (f"T = {T:.4g} s is below the least time these limits allow on this grid, "
                f"{least.duration:.4g} s (min-time)")

"""A time-energy Pareto front: ``T + w int (M1^2 + M2^2) dt`` over a range of weights ``w``.

``pareto_front`` solves the time-energy objective of one layout and
inclination for each weight, warm from one weight to the next, under the
torque and wheel-speed limits; the figures of merit of every point come from
``metrics.figures_of``, as in the comparison.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..model.layout import Layout
from ..model.params import RobotParams
from ..ocp import DEFAULT_LIMITS, DEFAULT_SCHEME, PathDynamics, VelocityProfileProblem
from ..path.geometry import Path, paper_path
from ..path.tracking import PathTracking
from ..util.checks import check_number
from ..util.progress import Progress, quiet
from .metrics import figures_of, optimal_samples

__all__ = ["ParetoFront", "pareto_front"]


@dataclass(frozen=True)
class ParetoFront:
    """Time-energy solves of one layout and inclination over the weights ``w``.

    Arrays of shape (n,), in the order of ``weights`` (1/(N^2 m^2)), NaN
    where a solve failed: ``duration`` (s), ``effort`` (N^2 m^2 s),
    ``energy`` (J), ``peak_torque`` (N m); ``success`` (bool), ``statuses``.
    """

    layout: str
    gamma: float
    weights: np.ndarray
    success: np.ndarray
    duration: np.ndarray
    effort: np.ndarray
    energy: np.ndarray
    peak_torque: np.ndarray
    statuses: tuple[str, ...]

    def rows(self) -> list[dict]:
        return [{"layout": self.layout, "gamma": self.gamma, "weight": float(w), "success": bool(s),
                 "status": st, "duration": float(t), "effort": float(e), "energy": float(j),
                 "peak_torque": float(m)}
                for w, s, st, t, e, j, m in zip(self.weights, self.success, self.statuses, self.duration,
                                                self.effort, self.energy, self.peak_torque, strict=True)]

    def table(self) -> str:
        """One line per weight."""
        lines = [f"{'layout':<11} {'gamma[deg]':>10} {'w':>9} {'T[s]':>7} {'int M^2':>8} {'energy[J]':>10} "
                 f"{'|M|max':>7}  status"]
        for r in self.rows():
            lines.append(f"{r['layout']:<11} {math.degrees(r['gamma']):>10.4g} {r['weight']:>9.3g} "
                         f"{r['duration']:>7.3f} {r['effort']:>8.4f} {r['energy']:>10.3f} "
                         f"{r['peak_torque']:>7.3f}  {r['status']}")
        return "\n".join(lines)


def pareto_front(layout: Layout | str, gamma: float, weights: Sequence[float],
                 params: RobotParams | None = None, path: Path | None = None, intervals: int = 40,
                 scheme: str = DEFAULT_SCHEME, torque_limit: float = DEFAULT_LIMITS["torque_limit"],
                 wheel_speed_limit: float = DEFAULT_LIMITS["wheel_speed_limit"],
                 progress: Progress = quiet) -> ParetoFront:
    """Minimise ``T + w int (M1^2 + M2^2) dt`` for each weight (1/(N^2 m^2)), warm in
    the order given, under the limits (N m, rad/s)."""
    layout = Layout.parse(layout)
    weights = np.asarray([check_number("weights", w, positive=True) for w in np.atleast_1d(weights)])
    if weights.size == 0:
        raise ValueError("weights must be a non-empty sequence of positive numbers")
    params = params or RobotParams.paper()
    dynamics = PathDynamics(PathTracking(path or paper_path(), params, layout))
    problem = VelocityProfileProblem(dynamics, "time-energy", scheme=scheme, intervals=intervals)
    progress(f"{layout.value}: time-energy problem built ({problem.build_time:.2f} s)")
    n = weights.size
    out = {k: np.full(n, np.nan) for k in ("duration", "effort", "energy", "peak_torque")}
    success, statuses = np.zeros(n, dtype=bool), []
    for i, w in enumerate(weights):
        result = problem.solve(gamma=gamma, weight=float(w), torque_limit=torque_limit,
                               wheel_speed_limit=wheel_speed_limit, warm=True)
        statuses.append(result.status)
        progress(f"{layout.value}, gamma = {gamma:.4g}, w = {w:.3g} ({result.start}): "
                 f"{result.message if result.success else 'FAILED: ' + result.message}")
        if not result.success:
            continue
        f = figures_of(optimal_samples(result))
        success[i] = True
        out["duration"][i], out["effort"][i], out["energy"][i] = f.duration, f.effort, f.energy
        out["peak_torque"][i] = f.peak_torque
    return ParetoFront(layout.value, float(gamma), weights, success, out["duration"], out["effort"],
                       out["energy"], out["peak_torque"], tuple(statuses))

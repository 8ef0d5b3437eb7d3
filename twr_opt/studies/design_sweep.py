"""A serial design sweep: the optimal profiles over the centre-of-mass position ``l2`` and ``gamma``.

``l2_gamma_sweep`` builds one problem per layout with the robot parameters as
an NLP parameter (``VelocityProfileProblem(..., vary_design=True)``) and
re-solves it warm from point to point, in one process (``twr-opt sweep``
does the same on Dask, for any field). The figures of merit of every point
come from ``metrics.figures_of``, as in the comparison.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..model.layout import Layout
from ..model.params import RobotParams
from ..ocp import DEFAULT_LIMITS, DEFAULT_SCHEME, OptimalProfile, PathDynamics, VelocityProfileProblem
from ..path.geometry import Path, paper_path
from ..path.tracking import PathTracking
from ..util.progress import Progress, quiet
from .metrics import figures_of, optimal_samples

__all__ = ["DesignPoint", "DesignSweep", "l2_gamma_sweep"]


@dataclass(frozen=True)
class DesignPoint:
    """One design and inclination of a sweep; the numbers are NaN where the solve failed.

    ``objective`` is the solver's (N^2 m^2 s or s), ``duration`` (s),
    ``effort`` ``int (M1^2 + M2^2) dt`` (N^2 m^2 s), ``peak_torque``
    ``max |M_i|`` (N m), ``friction_needed`` ``max mu_i`` (the worst drive wheel),
    ``solve_time`` (s).
    """

    layout: str
    gamma: float
    l2: float
    success: bool
    status: str
    objective: float
    duration: float
    effort: float
    peak_torque: float
    friction_needed: float
    iterations: int
    solve_time: float


def _point(layout: Layout, gamma: float, l2: float, result: OptimalProfile) -> DesignPoint:
    nan = math.nan
    if not result.success:
        return DesignPoint(layout.value, gamma, l2, False, result.status, nan, nan, nan, nan, nan,
                           result.iterations, result.solve_time)
    f = figures_of(optimal_samples(result))
    return DesignPoint(layout.value, gamma, l2, True, result.status, result.objective, result.duration,
                       f.effort, f.peak_torque, f.friction_needed, result.iterations, result.solve_time)


@dataclass(frozen=True)
class DesignSweep:
    """Points of an ``l2`` x ``gamma`` sweep for both layouts."""

    objective: str
    layouts: tuple[Layout, ...]
    gammas: tuple[float, ...]
    l2_values: tuple[float, ...]
    points: tuple[DesignPoint, ...]
    build_times: dict

    def curve(self, layout: Layout | str, gamma: float, quantity: str) -> tuple[np.ndarray, np.ndarray]:
        """``(l2, values)`` of the successful points of one layout and inclination, by ``l2``."""
        layout = Layout.parse(layout)
        pts = sorted((p for p in self.points if p.layout == layout.value and p.gamma == gamma and p.success),
                     key=lambda p: p.l2)
        return np.array([p.l2 for p in pts]), np.array([getattr(p, quantity) for p in pts])

    @property
    def failures(self) -> list[DesignPoint]:
        return [p for p in self.points if not p.success]

    def rows(self) -> list[dict]:
        return [p.__dict__.copy() for p in self.points]

    def table(self) -> str:
        """One line per point, in the order solved."""
        lines = [f"{'layout':<11} {'gamma[deg]':>10} {'l2[m]':>7} {'objective':>10} {'T[s]':>7} "
                 f"{'int M^2':>8} {'|M|max':>7} {'mu_req':>7} {'iter':>5}  status"]
        for p in self.points:
            lines.append(f"{p.layout:<11} {math.degrees(p.gamma):>10.4g} {p.l2:>7.4f} {p.objective:>10.5g} "
                         f"{p.duration:>7.3f} {p.effort:>8.4f} {p.peak_torque:>7.3f} "
                         f"{p.friction_needed:>7.3f} {p.iterations:>5}  {p.status}")
        return "\n".join(lines)


def l2_gamma_sweep(l2_values: Sequence[float], gammas: Sequence[float], objective: str = "min-torque",
                   layouts: Sequence[Layout | str] = tuple(Layout), params: RobotParams | None = None,
                   path: Path | None = None, intervals: int = 40, scheme: str = DEFAULT_SCHEME,
                   duration: float | None = None,
                   torque_limit: float = DEFAULT_LIMITS["torque_limit"],
                   wheel_speed_limit: float = DEFAULT_LIMITS["wheel_speed_limit"],
                   progress: Progress = quiet) -> DesignSweep:
    """Solve ``objective`` for every ``l2`` (m) and ``gamma`` (rad), both layouts, serially.

    Parameters
    ----------
    l2_values, gammas : sequence of float
    objective : {"min-torque", "min-time"}
        Min-torque runs in ``duration`` (default: the paper profile's
        duration, which ``l2`` does not change); min-time under the limits
        (N m, rad/s).
    params : RobotParams, optional
        The design the other fields come from (default: the paper's).
    intervals, scheme
        The transcription.
    """
    if objective not in ("min-torque", "min-time"):
        raise ValueError(f"objective must be min-torque or min-time, got {objective!r}")
    params = params or RobotParams.paper()
    path = path or paper_path()
    l2_values = tuple(float(v) for v in l2_values)
    gammas = tuple(float(g) for g in gammas)
    designs = [params.replace(l2=v) for v in l2_values]  # checks every value before any solve
    layouts = tuple(Layout.parse(x) for x in layouts)
    points, builds = [], {}
    for layout in layouts:
        dynamics = PathDynamics(PathTracking(path, params, layout))
        problem = VelocityProfileProblem(dynamics, objective, scheme=scheme, intervals=intervals,
                                         vary_design=True)
        builds[layout.value] = problem.build_time
        progress(f"{layout.value}: {objective} problem built with the design as a parameter "
                 f"({problem.build_time:.2f} s)")
        if objective == "min-torque":
            values = {"duration": problem.paper_guess[0] if duration is None else duration}
        else:
            values = {"torque_limit": torque_limit, "wheel_speed_limit": wheel_speed_limit}
        for k, gamma in enumerate(gammas):
            # Snake through the grid so that each solve starts from a neighbour.
            order = range(len(l2_values)) if k % 2 == 0 else range(len(l2_values) - 1, -1, -1)
            for i in order:
                result = problem.solve(gamma=gamma, params=designs[i], warm=True, **values)
                points.append(_point(layout, gamma, l2_values[i], result))
                progress(f"{layout.value}, gamma = {gamma:.4g}, l2 = {l2_values[i]:.4g} ({result.start}): "
                         f"{result.message if result.success else 'FAILED: ' + result.message}")
    return DesignSweep(objective, layouts, gammas, l2_values, tuple(points), builds)

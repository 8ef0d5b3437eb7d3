"""Design studies in one process: a sweep over ``l2`` and ``gamma``, and a time-energy front.

``l2_gamma_sweep`` builds one problem per layout with the robot parameters as
an NLP parameter (``VelocityProfileProblem(..., vary_design=True)``) and
re-solves it warm from point to point, serially (``twr-opt sweep`` does the
same on Dask). ``pareto_front`` solves the time-energy objective
``T + w int (M1^2 + M2^2) dt`` over a range of weights ``w``, warm from one
weight to the next. The figures of merit of every point come from
``compare.figures_of``, as in the comparison.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..model.layout import Layout
from ..model.params import RobotParams
from ..ocp import DEFAULT_SCHEME, OptimalProfile, PathDynamics, VelocityProfileProblem
from ..path.geometry import Path, paper_path
from ..path.tracking import PathTracking
from .comparison import figures_of, optimal_samples

__all__ = ["DesignPoint", "DesignSweep", "l2_gamma_sweep", "ParetoFront", "pareto_front"]

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    pass


@dataclass(frozen=True)
class DesignPoint:
    """One design and inclination of a sweep; the numbers are NaN where the solve failed.

    ``objective`` is the solver's (N^2 m^2 s or s), ``duration`` (s),
    ``effort`` ``int (M1^2 + M2^2) dt`` (N^2 m^2 s), ``peak_torque``
    ``max |M_i|`` (N m), ``friction_needed`` ``max |lambda|/(N1+N2)``,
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


def _point(layout: Layout, gamma: float, l2: float, result: OptimalProfile, p_end: float) -> DesignPoint:
    nan = math.nan
    if not result.success:
        return DesignPoint(layout.value, gamma, l2, False, result.status, nan, nan, nan, nan, nan,
                           result.iterations, result.solve_time)
    f = figures_of(optimal_samples(result, p_end))
    return DesignPoint(layout.value, gamma, l2, True, result.status, result.objective, result.duration,
                       f.effort, max(f.peak_M1, f.peak_M2), f.friction_needed, result.iterations,
                       result.solve_time)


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


def _solve_warm(problem: VelocityProfileProblem, warm: bool, **values) -> OptimalProfile:
    result = problem.solve(warm=warm, **values)
    if not result.success and warm:
        result = problem.solve(warm=False, **values)
    return result


def l2_gamma_sweep(l2_values: Sequence[float], gammas: Sequence[float], objective: str = "min-torque",
                   layouts: Sequence[Layout | str] = tuple(Layout), params: RobotParams | None = None,
                   path: Path | None = None, intervals: int = 40, scheme: str = DEFAULT_SCHEME,
                   duration: float | None = None, torque_limit: float = 2.0,
                   wheel_speed_limit: float = 15.0, progress: Progress = _quiet) -> DesignSweep:
    """Solve ``objective`` for every ``l2`` (m) and ``gamma`` (rad), both layouts, serially.

    Parameters
    ----------
    l2_values, gammas : sequence of float
    objective : {"min-torque", "min-time"}
        Min-torque runs in ``duration`` (default: the paper profile's
        duration, which ``l2`` does not change); min-time under the limits.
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
        first = True
        for k, gamma in enumerate(gammas):
            # Snake through the grid so that each solve starts from a neighbour.
            order = range(len(l2_values)) if k % 2 == 0 else range(len(l2_values) - 1, -1, -1)
            for i in order:
                result = _solve_warm(problem, not first, gamma=gamma, params=designs[i], **values)
                first = first and not result.success
                points.append(_point(layout, gamma, l2_values[i], result, dynamics.p_end))
                progress(f"{layout.value}, gamma = {gamma:.4g}, l2 = {l2_values[i]:.4g}: "
                         f"{result.message if result.success else 'FAILED: ' + result.message}")
    return DesignSweep(objective, layouts, gammas, l2_values, tuple(points), builds)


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
                 scheme: str = DEFAULT_SCHEME, torque_limit: float = 2.0, wheel_speed_limit: float = 15.0,
                 progress: Progress = _quiet) -> ParetoFront:
    """Minimise ``T + w int (M1^2 + M2^2) dt`` for each weight, warm in the order given."""
    layout = Layout.parse(layout)
    weights = np.asarray(weights, dtype=float)
    if weights.ndim != 1 or weights.size == 0 or not np.all(np.isfinite(weights)) or np.any(weights <= 0):
        raise ValueError("weights must be a non-empty sequence of positive numbers")
    params = params or RobotParams.paper()
    dynamics = PathDynamics(PathTracking(path or paper_path(), params, layout))
    problem = VelocityProfileProblem(dynamics, "time-energy", scheme=scheme, intervals=intervals)
    progress(f"{layout.value}: time-energy problem built ({problem.build_time:.2f} s)")
    n = weights.size
    out = {k: np.full(n, np.nan) for k in ("duration", "effort", "energy", "peak_torque")}
    success, statuses, first = np.zeros(n, dtype=bool), [], True
    for i, w in enumerate(weights):
        result = _solve_warm(problem, not first, gamma=gamma, weight=float(w), torque_limit=torque_limit,
                             wheel_speed_limit=wheel_speed_limit)
        statuses.append(result.status)
        progress(f"{layout.value}, gamma = {gamma:.4g}, w = {w:.3g}: "
                 f"{result.message if result.success else 'FAILED: ' + result.message}")
        if not result.success:
            continue
        first = False
        f = figures_of(optimal_samples(result, dynamics.p_end))
        success[i] = True
        out["duration"][i], out["effort"][i], out["energy"][i] = f.duration, f.effort, f.energy
        out["peak_torque"][i] = max(f.peak_M1, f.peak_M2)
    return ParetoFront(layout.value, float(gamma), weights, success, out["duration"], out["effort"],
                       out["energy"], out["peak_torque"], tuple(statuses))

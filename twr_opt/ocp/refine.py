"""Adaptive mesh refinement: solve, check the limits between the nodes, split where they fail, solve again.

As in Dymos and GPOPS-II, the grid is refined where the solution misses:
a solve imposes the limits at its points only, and between them a limit can
be exceeded (on the paper's min-time at N = 200, the torque by 0.6 %). Each
round samples every interval densely (the scheme's ``dense_per_interval``
points, the full model: torques, wheel speeds, friction, the drive's current
and voltage where the problem has them, and how far the samples run back along
the path or past its ends, ``judge.PATH_TOL`` counted as the verdict's tolerance
of a limit), measures each interval's worst excess relative to its limit, and
splits the intervals over ``tolerance`` into ``ceil(excess / tolerance)`` equal
parts, at least 2 and at most 4 a round, and their neighbours in two. An excess falls at least as the interval
(a smooth one as its square; the trapezoidal scheme's interpolated speed
overshoots where the acceleration alternates from node to node by an amount
in proportion to the interval), and the neighbours keep the grid graded:
where the wheel-speed limit holds at every node, the trapezoidal defects fix
only ``u_k + u_k+1`` and an abrupt change of interval length lets that
alternation grow (a 4 rad/s limit on the paper's path: 0.2 % over between
the nodes became 1.6 % after two rounds of splitting alone). The
new grid keeps every old node, so the path's joints stay among them
(``path_model.check_nodes``). The next solve starts from the previous result
(the NLP: ``solve(guess=previous)``; the conic min-time needs no start).

Where the samples ran back along the path (a crawl mid-path: min-torque on a
slope waits where holding the robot is cheap, and a Gauss scheme's polynomials
stretched over a slow interval ran back between the nodes), the next round holds
those intervals, and two either side, forward from then on, as well as splitting
them (``HeldForward``, ``Collocation.forward_rows``): on the S-bend route, one
more solve, where splitting alone took three more, halving the excess a round as
the crawl moved to the interval beside, and on a graded route ran out of budget.

A refined result that still exceeds its tolerance when the budget (rounds,
intervals) is spent is a failure naming the limit, the place and the amount.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..model.validity import FRICTION_TOL, LOAD_TOL
from ..util.checks import check_integer, check_number
from ..util.peaks import interval_peaks
from ..util.progress import Progress, quiet
from .collocation import Scheme
from .judge import BETWEEN_NODES_TOL, PATH_TOL, SPEED_TOL, speed_held
from .path_dynamics import PathDynamics
from .postprocess import dense_times, signed_series
from .problem import MAX_INTERVALS, VelocityProfileProblem
from .result import OptimalProfile
from .spec import auto_scheme

__all__ = ["solve_refined", "RefinedProfile", "RefinementRound", "interval_excess", "refine_nodes",
           "DEFAULT_TOLERANCE"]

DEFAULT_TOLERANCE = 1e-3  # relative to each limit
LOAD_SCALE = LOAD_TOL / FRICTION_TOL  # N: a lift-off excess of LOAD_TOL counts as a relative FRICTION_TOL
PATH_SCALE = PATH_TOL / BETWEEN_NODES_TOL  # m: running PATH_TOL back counts as a limit's BETWEEN_NODES_TOL
SPEED_SCALE = SPEED_TOL / BETWEEN_NODES_TOL  # m/s: and a speed of -SPEED_TOL along it (judge.speed_held)
_MAX_SPLIT = 4


@dataclass(frozen=True)
class RefinementRound:
    """One solve of the refinement: its grid, its answer, where it missed most.

    ``excess`` is the worst relative excess between the nodes (``(value - limit) / limit``,
    <= 0 where every limit holds), on ``limit`` at time ``t`` (s) and path
    parameter ``p``; ``split`` the intervals split after it; ``start`` how the solve
    started (``OptimalProfile.start``).
    """

    intervals: int
    success: bool
    status: str
    duration: float
    objective: float
    excess: float
    limit: str
    t: float
    p: float
    iterations: int
    solve_time: float
    split: int
    start: str = "cold"


@dataclass(frozen=True)
class RefinedProfile(OptimalProfile):
    """The refined result: the last round's profile (its fields) and the rounds.

    ``success`` is true only when the last solve succeeded and every limit holds
    between the nodes within ``tolerance``; otherwise ``status`` is the solver's
    or ``"limits_exceeded_between_nodes"`` and ``message`` says where and by
    how much, with no histories (the last round's profile is ``final``, the
    last round that solved ``solved``: the same, unless a finer grid failed).
    ``p_nodes`` is the final grid; ``iterations`` and ``solve_time`` are the
    rounds' totals.
    """

    tolerance: float = DEFAULT_TOLERANCE
    rounds: tuple = ()
    final: OptimalProfile | None = None
    solved: OptimalProfile | None = None


def interval_excess(profile: OptimalProfile, values: dict,
                    dynamics: PathDynamics | None = None) -> tuple[np.ndarray, list]:
    """Worst relative excess per interval between the nodes, by the full model.

    Returns ``(excess (N,), where)``: ``where[k] = (limit, t, p)`` of interval
    ``k``'s worst sample. Limits absent from ``values`` are not checked; with
    ``dynamics``, a route's speed limits of H and friction limits on its segments are.
    """
    t_nodes = np.asarray(profile.node_times, dtype=float)
    N, m = t_nodes.size - 1, profile.dense_per_interval
    t = dense_times(t_nodes, m)
    # The result's own dense check sampled these times: read it rather than sample again.
    h = profile.dense if np.array_equal(profile.dense.get("t"), t) else profile.sample(t)
    # Each limit's ratios, one smooth series per signed quantity (a max of two has kinks).
    ratios = {}
    if "torque_limit" in values:
        ratios["torque_limit"] = _relative(signed_series(h, "M1", "M2"), values["torque_limit"])
    if "wheel_speed_limit" in values:
        ratios["wheel_speed_limit"] = _relative(signed_series(h, "dalpha1", "dalpha2"),
                                                 values["wheel_speed_limit"])
    cond = dynamics.conditions if dynamics is not None else None
    if cond is not None and cond.has_frictions:  # a route's own: each interval its segment's (NaN: none)
        p_nodes = np.asarray(profile.p_nodes, dtype=float)
        limit = np.repeat(cond.friction_limits(cond.segment_at(0.5 * (p_nodes[:-1] + p_nodes[1:])),
                                               values.get("friction")), m)
        loaded = [(h["N" + i] > 0) & np.isfinite(limit) for i in ("1", "2")]
        ratios["friction"] = [np.where(on, h["mu" + i] / np.where(on, limit, 1.0) - 1, -np.inf)
                              for i, on in zip(("1", "2"), loaded, strict=True)]
    elif "friction" in values:  # per wheel: the friction each loaded drive wheel needs
        ratios["friction"] = [np.where(h["N" + i] > 0, h["mu" + i], -np.inf) / values["friction"] - 1
                              for i in ("1", "2")]
    if "lift_off" in values:
        # Below the margin, in units of LOAD_SCALE: the verdict's LOAD_TOL counts as its FRICTION_TOL.
        ratios["lift_off"] = [(values["lift_off"] - h[n]) / LOAD_SCALE for n in ("N1", "N2", "N3")]
    if dynamics is not None and dynamics.conditions.has_speed_limits:
        limit = dynamics.conditions.speed_limits[dynamics.conditions.segment_at(h["p"])]
        v_H = h["dp"] * dynamics.tracking.path.parameter_speed(h["p"])
        limited = np.isfinite(limit)
        ratios["speed_limit"] = [np.where(limited, v_H / np.where(limited, limit, 1.0) - 1, -np.inf)]
    drive = getattr(profile, "drive", None)
    if drive is not None:
        from ..drive.electrical import electrical

        e = electrical(drive, t, h["dalpha1"], h["dalpha2"], h["ddalpha1"], h["ddalpha2"], h["M1"], h["M2"])
        ratios["drive current"] = _relative(signed_series(e, "I1", "I2"), drive.current_peak)
        ratios["drive voltage"] = _relative(signed_series(e, "V1", "V2"), drive.voltage)
    # The path (judge.PATH_TOL, counted as BETWEEN_NODES_TOL): how far the samples run back
    # along it, or past its ends, in units of PATH_SCALE.
    p_ends = np.asarray(profile.p_nodes, dtype=float)[[0, -1]]
    ratios["path"] = [(np.maximum.accumulate(h["p"]) - h["p"]) / PATH_SCALE,
                      (p_ends[0] - h["p"]) / PATH_SCALE, (h["p"] - p_ends[1]) / PATH_SCALE]
    if speed_held(Scheme.parse(profile.scheme).family):  # running backwards, in units of SPEED_SCALE
        ratios["path"].append(-h["dp"] / SPEED_SCALE)
    # Each series' peak in each interval, refined between the samples (util.peaks), and its sample.
    names = [name for name, series in ratios.items() for _ in series]
    peaks, index = (np.stack(v) for v in zip(*(interval_peaks(r, m) for series in ratios.values()
                                                for r in series), strict=True))
    which = np.argmax(peaks, axis=0)  # [interval]: the series worst placed
    excess, sample = peaks[which, np.arange(N)], index[which, np.arange(N)]
    where = [(names[w], float(t[j]), float(h["p"][j])) for w, j in zip(which, sample, strict=True)]
    return excess, where


def _relative(series, limit: float) -> list[np.ndarray]:
    """Each series over ``limit``, less 1: above 0 where it exceeds it."""
    return [q / limit - 1 for q in series]


def refine_nodes(p_nodes, excess, tolerance: float, max_split: int = _MAX_SPLIT) -> np.ndarray:
    """The grid with each interval whose ``excess`` is over ``tolerance`` split
    into ``min(max_split, ceil(excess / tolerance))`` equal parts (at least 2),
    and its neighbours in two (the grid stays graded: module notes)."""
    p_nodes = np.asarray(p_nodes, dtype=float)
    excess = np.asarray(excess, dtype=float)
    over = excess > tolerance
    parts = np.where(over, np.clip(np.ceil(np.maximum(excess, tolerance) / tolerance), 2, max_split), 1)
    beside = np.zeros_like(over)
    beside[1:] |= over[:-1]
    beside[:-1] |= over[1:]
    parts = np.where(beside & ~over, 2, parts)
    pieces = [np.linspace(a, b, int(m) + 1)[:-1] for a, b, m in zip(p_nodes[:-1], p_nodes[1:], parts,
                                                                   strict=True)]
    return np.r_[np.concatenate(pieces), p_nodes[-1]]


def solve_refined(dynamics: PathDynamics, objective: str, tolerance: float = DEFAULT_TOLERANCE,
                  max_rounds: int = 5, intervals: int | None = None, max_intervals: int = 8000,
                  scheme: str | None = None, limits=None, solver: str | None = None,
                  progress: Progress = quiet, nodes=None, **solve_values) -> RefinedProfile:
    """Solve, then refine the grid until the limits hold between the nodes.

    Parameters
    ----------
    dynamics : PathDynamics
    objective : str
        One of ``spec.OBJECTIVES``.
    tolerance : float
        Largest relative excess of any limit between the nodes (e.g. 1e-3:
        2.002 N m on a 2 N m limit), in (0, 0.5].
    max_rounds : int
        Solves after the first, at most.
    intervals : int, optional
        ``N`` of the first grid (``path_model.path_nodes``); by default 200 for
        the conic min-time (its smoothed effort is converged to 0.5 % there,
        tests/test_ocp_smoothness.py), 100 for the NLP.
    max_intervals : int
        No grid beyond this many intervals (the refinement stops there).
    nodes : array, optional
        The first grid itself (its ``p`` at the nodes, as ``VelocityProfileProblem`` takes
        it) instead of ``intervals`` evenly spaced: another solve's final grid, so that two
        solves compare on one discretisation.
    scheme : str, optional
        Collocation scheme of the NLP (default ``DEFAULT_SCHEME``, radau-3 for
        min-time); the conic min-time is trapezoidal.
    limits : iterable of str, optional
        As ``VelocityProfileProblem``.
    solver : {"conic", "ipopt"}, optional
        For min-time, the cone program (``conic_min_time``, the default where
        the path sets no route conditions) or the NLP; other objectives are the NLP's.
    progress : callable
        Called with one line per solve (its grid and build time).
    **solve_values
        ``gamma``, ``duration``, the limit values... as the problem's ``solve``
        takes them (``smoothing`` for the conic min-time).

    Returns
    -------
    RefinedProfile
    """
    tolerance = check_number("tolerance", tolerance, positive=True)
    if tolerance > 0.5:
        raise ValueError(f"tolerance must be at most 0.5 (relative), got {tolerance:g}")
    max_rounds = check_integer("max_rounds", max_rounds, minimum=0, maximum=50)
    max_intervals = check_integer("max_intervals", max_intervals, minimum=2, maximum=MAX_INTERVALS)
    if solver is None:
        from .conic_program import conic_applies

        solver = "conic" if conic_applies(dynamics.tracking.path, objective, limits, scheme) else "ipopt"
    if solver not in ("conic", "ipopt"):
        raise ValueError(f"solver must be 'conic' or 'ipopt', got {solver!r}")
    if solver == "conic" and (objective != "min-time" or scheme not in (None, "trapezoidal")):
        raise ValueError("the conic solver does min-time on the trapezoidal scheme only")

    intervals = intervals if intervals is not None else (200 if solver == "conic" else 100)
    nlp_scheme = auto_scheme(objective, None)  # the objective's (spec.AUTO_SCHEMES)

    def build(nodes=None, forward=None):
        if solver == "conic":
            from .conic_min_time import ConicMinTime

            return ConicMinTime(dynamics, intervals=intervals, nodes=nodes, limits=limits)
        return VelocityProfileProblem(dynamics, objective, scheme=scheme or nlp_scheme,
                                      intervals=intervals, limits=limits, nodes=nodes, forward=forward)

    rounds: list[RefinementRound] = []
    solved, held = None, HeldForward()
    while True:
        problem = build(nodes, held.flags(nodes))
        progress(f"solve {len(rounds) + 1}, N = {problem.intervals} built in {problem.build_time:.2f} s")
        start = {} if solver == "conic" or solved is None else {"guess": solved}  # the cone needs none
        result = problem.solve(**solve_values, **start)
        if not result.success:
            rounds.append(_round(result, -math.inf, ("", math.nan, math.nan), 0))
            return _refined(result, rounds, tolerance, result.status, result.message, False, solved)
        solved = result
        values = dict(result.limits) | {"gamma": result.gamma}
        excess, where = interval_excess(result, values, dynamics)
        k = int(np.argmax(excess))
        over = excess > tolerance
        # Where the motion ran back, hold it forward from now on (and split it, as any excess).
        held.add(result.p_nodes, over & np.array([w[0] == "path" for w in where]),
                 solver != "conic" and speed_held(problem.scheme.family))
        nodes = refine_nodes(result.p_nodes, excess, tolerance)
        budget = len(rounds) >= max_rounds or nodes.size - 1 > max_intervals
        rounds.append(_round(result, float(excess[k]), where[k], int(over.sum()) if not budget else 0))
        if not over.any():
            missed = _unchecked_excess(result, dynamics, tolerance)
            if missed:
                return _refined(result, rounds, tolerance, "limits_exceeded_between_nodes", missed, False,
                                solved)
            return _refined(result, rounds, tolerance, result.status, _ok(result, rounds, tolerance), True,
                            solved)
        if budget:
            limit, t, p = where[k]
            message = (f"{limit.replace('_', ' ')} exceeded between the nodes by {excess[k]:.3%} "
                       f"(tolerance {tolerance:.3%}) at t = {t:.4g} s, p = {p:.4g}, after {len(rounds)} "
                       f"solve(s), N = {result.intervals}: the refinement's budget is spent")
            return _refined(result, rounds, tolerance, "limits_exceeded_between_nodes", message, False,
                            solved)


class HeldForward:
    """The stretches of the path where the motion is held forward (``Collocation.forward_rows``):
    where a slow motion's polynomials ran back along it (a crawl mid-path, waiting where holding
    the robot is cheap, has no wait of its own), and ``NEIGHBOURS`` intervals either side (the
    crawl moves to an interval beside, and rounds of splitting chased it there, halving the
    excess a round)."""

    NEIGHBOURS = 2

    def __init__(self):
        self.ranges = np.empty((0, 2))

    def add(self, p_nodes, back: np.ndarray, applies: bool) -> np.ndarray:
        """Hold the intervals ``back`` of the grid ``p_nodes`` (bool, one an interval) where the
        scheme's motion can run back (``applies``) and they are not held yet; those, else none."""
        fresh = back & ~self.flags(p_nodes) if applies else np.zeros_like(back)
        if fresh.any():
            wide = np.convolve(fresh, np.ones(2 * self.NEIGHBOURS + 1), mode="same") > 0
            k = np.flatnonzero(wide)
            self.ranges = np.r_[self.ranges, np.c_[p_nodes[k], p_nodes[k + 1]]]
        return fresh

    def flags(self, p_nodes) -> np.ndarray | None:
        """The intervals of the grid ``p_nodes`` held (bool), None where none is (or no grid yet)."""
        if p_nodes is None or not len(self.ranges):
            return None if p_nodes is None else np.zeros(len(p_nodes) - 1, dtype=bool)
        mid = 0.5 * (p_nodes[:-1] + p_nodes[1:])
        return np.any((mid[:, None] > self.ranges[:, 0]) & (mid[:, None] < self.ranges[:, 1]), axis=1)


def _unchecked_excess(result: OptimalProfile, dynamics: PathDynamics, tolerance: float) -> str:
    """What the result's own dense check found beyond the tolerance among the limits the
    per-interval check does not measure (a route's speed limits of H), or ''."""
    speed = float(getattr(result.overshoot, "speed", 0.0))
    limits = [v for v in (getattr(dynamics.tracking.path, "speed_limits", None) or ()) if v is not None]
    if limits and speed > tolerance * min(limits):
        return (f"H's speed exceeds its segment's speed limit by {speed:.3g} m/s between the nodes "
                f"(tolerance {tolerance:.3%} of {min(limits):g} m/s)")
    return ""


def _round(result: OptimalProfile, excess: float, where, split: int) -> RefinementRound:
    return RefinementRound(intervals=result.intervals, success=result.success, status=result.status,
                           duration=result.duration, objective=result.objective, excess=excess,
                           limit=where[0], t=where[1], p=where[2], iterations=result.iterations,
                           solve_time=result.solve_time, split=split, start=result.start)


def _ok(result: OptimalProfile, rounds, tolerance: float) -> str:
    r = rounds[-1]
    return (f"{result.message}; limits hold between the nodes within {tolerance:.2%} (worst "
            f"{max(r.excess, 0.0):.3%}) after {len(rounds)} solve(s), N = {result.intervals}")


def _refined(result: OptimalProfile, rounds, tolerance: float, status: str, message: str,
             success: bool, solved: OptimalProfile | None) -> RefinedProfile:
    base = {f.name: getattr(result, f.name) for f in fields(OptimalProfile)}
    base |= {"success": success, "status": status, "message": message,
             "iterations": sum(r.iterations for r in rounds if r.iterations > 0),
             "solve_time": sum(r.solve_time for r in rounds)}
    if not success:
        base |= {"histories": {}, "_sampler": None, "objective": math.nan, "duration": math.nan}
    return RefinedProfile(**base, tolerance=tolerance, rounds=tuple(rounds), final=result, solved=solved)

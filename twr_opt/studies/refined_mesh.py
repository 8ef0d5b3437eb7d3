"""One optimal profile on a refined mesh: solve, check every limit between the nodes, split, solve again.

As ``ocp.refine.solve_refined`` (its excess per interval, ``interval_excess``:
torque, wheel speed, per-wheel friction, no-lift-off margin, the drive's
current and voltage; its split rule, ``refine_nodes``; its tolerance), with
a progress line per build and a record per solve for the summary. The conic
min-time (``ocp.conic_min_time``) solves where it applies (torque and
wheel-speed boxes, no drive, the trapezoidal scheme, a path without route
conditions), the NLP elsewhere, each round from the last (the NLP warm from
its profile; the cone program needs no start).

A budget spent (``MAX_REFINE_ROUNDS`` refinements, ``MAX_REFINED_INTERVALS``
intervals), or a finer grid that does not solve, leaves the last solved
profile as the result: its verdict (``OptimalProfile.verdict``) then says
which limit is exceeded where, so the result is marked invalid, not dropped.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..ocp import OptimalProfile, PathDynamics, VelocityProfileProblem
from ..ocp.conic_program import conic_applies
from ..ocp.refine import DEFAULT_TOLERANCE, interval_excess, refine_nodes
from ..ocp.spec import auto_scheme
from ..util.progress import Progress, quiet

__all__ = ["refine_case", "solver_for", "solve_record", "MAX_REFINE_ROUNDS",
           "MAX_REFINED_INTERVALS"]

MAX_REFINED_INTERVALS = 8000  # no grid beyond this (or the first grid, if larger)
MAX_REFINE_ROUNDS = 6  # refinements after the first solve


def solver_for(dynamics: PathDynamics, objective: str, limits, scheme: str | None) -> str:
    """``"conic"`` where the cone program applies (``ocp.conic_program.conic_applies``: min-time,
    the trapezoidal scheme, no route conditions, no drive), else ``"ipopt"``."""
    return "conic" if conic_applies(dynamics.tracking.path, objective, limits, scheme) else "ipopt"


def solve_record(intervals, success, status, excess=math.nan, limit="", iterations=0, solve_time=0.0) -> dict:
    """One solve of a mesh, for ``summary.json``: its grid, outcome and worst excess
    between the nodes (relative, None where the problem has no limit to check)."""
    return {"intervals": int(intervals), "success": bool(success), "status": status,
            "excess": float(excess) if np.isfinite(excess) else None, "limit": limit,
            "iterations": int(iterations), "solve_time_s": float(solve_time)}


def _excess(profile: OptimalProfile, dynamics: PathDynamics) -> tuple[np.ndarray, list[str]]:
    """Worst relative excess per interval of every limit the profile has, and on which."""
    excess, where = interval_excess(profile, dict(profile.limits) | {"gamma": profile.gamma}, dynamics)
    return excess, [w[0] for w in where]


def refine_case(dynamics: PathDynamics, objective: str, limits: tuple[str, ...], values: dict,
                scheme: str | None = None, intervals: int | None = None,
                tolerance: float = DEFAULT_TOLERANCE, progress: Progress = quiet,
                label: str = "") -> tuple[OptimalProfile, list[dict]]:
    """One case on a refined mesh (module notes): the profile and one ``solve_record`` per solve.

    Parameters
    ----------
    dynamics : PathDynamics
    objective : str
    limits : tuple of str
        The limits of the problem (``ocp.LIMITS`` names).
    values : dict
        The keywords of ``solve``, ``gamma`` included.
    scheme : str, optional
        The NLP's scheme; by default the objective's (``ocp.spec.AUTO_SCHEMES``).
    intervals : int, optional
        ``N`` of the first grid; default 200 for the conic min-time, 100 for the NLP.
    tolerance : float
        Largest relative excess of a limit between the nodes.
    progress : callable
        One line per build, prefixed by ``label``.
    """
    solver = solver_for(dynamics, objective, limits, scheme)
    first = intervals or (200 if solver == "conic" else 100)
    max_intervals = max(MAX_REFINED_INTERVALS, first)
    nodes, previous, rounds = None, None, []
    for k in range(MAX_REFINE_ROUNDS + 1):
        grid = {"intervals": first} if nodes is None else {"nodes": nodes}
        if solver == "conic":
            from ..ocp.conic_min_time import ConicMinTime

            problem = ConicMinTime(dynamics, limits=limits, **grid)
        else:
            problem = VelocityProfileProblem(dynamics, objective, scheme=auto_scheme(objective, scheme),
                                             limits=limits, **grid)
        progress(f"{label}solve {k + 1}, N = {problem.intervals} built in {problem.build_time:.2f} s")
        guess = {} if solver == "conic" or previous is None else {"guess": previous}
        result = problem.solve(**values, **guess)
        if not result.success:
            rounds.append(solve_record(result.intervals, False, result.status, iterations=result.iterations,
                                       solve_time=result.solve_time))
            return (result if previous is None else previous), rounds
        excess, names = _excess(result, dynamics)
        worst = int(np.argmax(excess))
        rounds.append(solve_record(result.intervals, True, result.status, excess[worst], names[worst],
                                   result.iterations, result.solve_time))
        if not np.any(excess > tolerance):
            note = (f"; limits hold between the nodes within {tolerance:.2%} after {k + 1} solve(s), "
                    f"N = {result.intervals}")
            return dataclasses.replace(result, message=result.message + note), rounds
        refined = refine_nodes(result.p_nodes, excess, tolerance)
        if k == MAX_REFINE_ROUNDS or refined.size - 1 > max_intervals:
            note = (f"; {names[worst]} exceeded between the nodes by {excess[worst]:.3%} after {k + 1} "
                    f"solve(s), N = {result.intervals}: the refinement's budget is spent")
            return dataclasses.replace(result, message=result.message + note), rounds
        nodes, previous = refined, result
    raise AssertionError("unreachable")  # pragma: no cover

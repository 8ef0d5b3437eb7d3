"""One optimal profile on a refined mesh, for the commands: ``ocp.refine.solve_refined`` with their budget.

The loop is ``ocp.refine.solve_refined`` (its excess per interval,
``interval_excess``: torque, wheel speed, per-wheel friction, no-lift-off
margin, the drive's current and voltage, H's speed; its split rule,
``refine_nodes``; its tolerance); here are the commands' budget, a progress
line per build and a record per solve for the summary. The conic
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

from ..ocp import OptimalProfile, PathDynamics
from ..ocp.conic_program import conic_applies
from ..ocp.refine import DEFAULT_TOLERANCE, solve_refined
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


def refine_case(dynamics: PathDynamics, objective: str, limits: tuple[str, ...], values: dict,
                scheme: str | None = None, intervals: int | None = None,
                tolerance: float = DEFAULT_TOLERANCE, progress: Progress = quiet,
                label: str = "", nodes=None) -> tuple[OptimalProfile, list[dict]]:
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
    nodes : array, optional
        The first grid itself (``ocp.refine.solve_refined``), instead of ``intervals``.
    """
    solver = solver_for(dynamics, objective, limits, scheme)
    first = len(nodes) - 1 if nodes is not None else intervals or (200 if solver == "conic" else 100)
    refined = solve_refined(dynamics, objective, tolerance=tolerance, max_rounds=MAX_REFINE_ROUNDS,
                            intervals=first, max_intervals=max(MAX_REFINED_INTERVALS, first),
                            scheme=None if solver == "conic" else auto_scheme(objective, scheme),
                            limits=limits, solver=solver, progress=lambda line: progress(label + line),
                            nodes=nodes, **values)
    records = [solve_record(r.intervals, r.success, r.status, r.excess if r.success else math.nan, r.limit,
                            r.iterations, r.solve_time) for r in refined.rounds]
    if refined.success or refined.solved is None:  # solved and refined, or the first grid failed
        return refined, records
    # A budget spent, or a finer grid that did not solve: the last solved profile, whose
    # verdict names the limit exceeded between the nodes.
    solved, last = refined.solved, refined.rounds[-1]
    why = refined.message if last.success else (  # the failed grid's message is of its own last iterate
        f"the finer grid N = {last.intervals} did not solve ({last.status}): {refined.message}")
    return dataclasses.replace(solved, message=f"{solved.message}; {why}"), records

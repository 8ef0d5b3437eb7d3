"""Solving one sweep point, in whatever process runs it (a Dask worker or this one).

Each process keeps the problems it has built in a module-level cache keyed
by ``SweepDefinition.structure_key``: layout, geometry (path, track offset)
and structure (objective, scheme, grid, limits, fixed or parametric design).
A problem is built once per key and process; every later point with that key
re-solves it warm from the last point it solved (``warm=True``); the problem
repeats a warm start that fails cold from the paper's profile, so that a warm
start never turns a solvable point into a failure, and the ``start`` column
says which it took (``OptimalProfile.start``, or ``refused`` by the pre-check).
The cache holds ``CACHE_SIZE`` problems, least recently used out.
A problem is not safe to solve from two threads at once, so the cache is
per thread (``threading.local``): with the single-threaded workers of the
embedded cluster that is one cache per process; a multi-threaded worker of
an external cluster builds one problem per thread.

Nothing here raises for a point: a failure of any kind comes back as a row
with ``success`` false and its reason (``status``, ``message``).
"""

from __future__ import annotations

import math
import os
import socket
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from datetime import UTC, datetime

from ..ocp import PathDynamics, VelocityProfileProblem
from ..ocp.spec import objective_spec, solve_values
from ..path.geometry import paper_path
from ..path.tracking import PathTracking
from .points import PointInputs, SweepDefinition, SweepPoint

__all__ = ["solve_point", "clear_cache", "cache_info", "CACHE_SIZE"]

CACHE_SIZE = 4
REFUSED_STATUS = "infeasible_torque_limit"  # the pre-check's status: no solve was run


@dataclass
class _Entry:
    problem: VelocityProfileProblem | None
    error: str | None  # why this geometry has no problem


_LOCAL = threading.local()


def _problems() -> OrderedDict[tuple, _Entry]:
    if not hasattr(_LOCAL, "problems"):
        _LOCAL.problems = OrderedDict()
    return _LOCAL.problems


def clear_cache() -> None:
    """Forget every problem this thread has built."""
    _problems().clear()


def cache_info() -> dict:
    """``{"problems": n, "pid": ...}``: what this thread holds (for tests)."""
    return {"problems": len(_problems()), "pid": os.getpid()}


def _entry(definition: SweepDefinition, inputs: PointInputs) -> tuple[_Entry, float]:
    problems = _problems()
    key = definition.structure_key(inputs)
    if key in problems:
        problems.move_to_end(key)
        return problems[key], 0.0
    clock = time.perf_counter()
    try:
        path = paper_path(inputs.amplitude, inputs.period, inputs.lead_in, inputs.lead_out)
        design = definition.params if definition.vary_design else inputs.params
        tracking = PathTracking(path, design, inputs.layout, track_offset=inputs.track_offset)
        problem = VelocityProfileProblem(
            PathDynamics(tracking), definition.objective, scheme=definition.scheme,
            intervals=definition.intervals, limits=definition.problem_limits,
            vary_design=definition.vary_design)
        entry = _Entry(problem, None)
    except ValueError as exc:  # a geometry the tracking refuses: every point of it fails alike
        entry = _Entry(None, str(exc))
    problems[key] = entry
    while len(problems) > CACHE_SIZE:
        problems.popitem(last=False)
    return entry, time.perf_counter() - clock


def _solve_kwargs(definition: SweepDefinition, inputs: PointInputs, duration: float | None) -> dict:
    """The keywords of ``VelocityProfileProblem.solve`` for this point (ValueError on a bad value)."""
    limits = definition.problem_limits
    spec = objective_spec(definition.objective)
    kwargs = {"gamma": inputs.gamma} | solve_values(spec, limits, duration if spec.fixed_duration else None,
                                                    inputs.weight, {n: getattr(inputs, n) for n in limits})
    if definition.vary_design:
        kwargs["params"] = inputs.params
    return kwargs


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def solve_point(definition: SweepDefinition, point: SweepPoint, warm: bool = True) -> dict:
    """Solve ``point``; the row of the results (``store.COLUMNS``) without ``attempt``.

    Parameters
    ----------
    definition : SweepDefinition
    point : SweepPoint
    warm : bool
        Start from the last point this process solved on the same problem
        (module notes); False solves every point from the paper's profile.
    """
    clock = time.perf_counter(), time.process_time()
    inputs = definition.inputs(point)
    row = {"id": point.id, "index": point.index, "layout": point.layout.value}
    row |= inputs.values() | dict(point.varied)
    row |= {"success": False, "status": "", "objective": math.nan, "T": math.nan,
            "peak_M1": math.nan, "peak_M2": math.nan, "peak_lam1": math.nan, "peak_lam2": math.nan,
            "effort": math.nan, "iterations": 0, "solve_time": 0.0, "build_time": 0.0, "start": "",
            "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        entry, build_time = _entry(definition, inputs)
        row["build_time"] = build_time
        if entry.problem is None:
            row |= {"status": "invalid_geometry", "message": entry.error}
            return _finish(row, clock)
        problem = entry.problem
        duration = inputs.duration
        if objective_spec(definition.objective).fixed_duration and duration is None:
            duration = float(problem.paper_guess[0])
            row["duration"] = duration
        try:
            result = problem.solve(warm=warm, **_solve_kwargs(definition, inputs, duration))
        except ValueError as exc:
            row |= {"status": "invalid_input", "message": _one_line(exc)}
            return _finish(row, clock)
        # A refusal of the pre-check solved nothing.
        start = "refused" if result.status == REFUSED_STATUS else result.start
        row |= {"success": bool(result.success), "status": result.status,
                "message": _one_line(result.message), "iterations": result.iterations,
                "solve_time": result.solve_time, "start": start}
        if result.success:
            peaks = result.peaks
            row |= {"objective": result.objective, "T": result.duration, "effort": result.effort}
            row |= {f"peak_{k}": peaks[k] for k in ("M1", "M2", "lam1", "lam2")}
    except Exception as exc:  # any failure of a point is recorded, never raised
        row |= {"success": False, "status": "error", "message": _one_line(f"{type(exc).__name__}: {exc}")}
    return _finish(row, clock)


def _finish(row: dict, clock: tuple[float, float]) -> dict:
    row["wall_time"] = time.perf_counter() - clock[0]
    row["cpu_time"] = time.process_time() - clock[1]
    row["finished_at"] = datetime.now(UTC).isoformat(timespec="microseconds")
    return row

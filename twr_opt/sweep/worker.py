"""Solving one sweep point, in whatever process runs it (a Dask worker or this one).

Each process keeps the problems it has built in a module-level cache keyed
by ``SweepDefinition.structure_key``: layout, geometry (path, track offset)
and structure (objective, scheme, grid, limits, fixed or parametric design).
A problem is built once per key and process; every later point with that key
re-solves it warm from the last point it solved (``warm=True``); the problem
repeats a warm start that fails cold from the paper's profile, so that a warm
start never turns a solvable point into a failure, and the ``start`` column
says which it took (``OptimalProfile.start``, or ``refused`` by the pre-check).
The cache holds ``CACHE_SIZE`` problems, least recently used out. On a
refined mesh (``SweepDefinition.mesh``) the cache holds the robot on its
path (``PathDynamics``, per design) instead, and each point is refined from
the sweep's grid by ``studies.refined_mesh.refine_case``, cold
(``intervals_final`` its last grid).
A problem is not safe to solve from two threads at once, so the cache is
per thread (``threading.local``): with the single-threaded workers of the
embedded cluster that is one cache per process; a multi-threaded worker of
an external cluster builds one problem per thread.

Nothing here raises for a point: a failure of any kind comes back as a row
with ``success`` false and its reason (``status``, ``message``). A solved
point carries its verdict (``valid``, ``reasons``: ``OptimalProfile.verdict``)
and the loads it needed (``min_N1`` ... ``peak_mu2``). But a Ctrl-C is no
verdict: in this process's main thread it propagates (``KeyboardInterrupt``,
nothing returned, nothing recorded); on a worker thread, where CasADi itself
catches the signal and stops IPOPT (status ``User_Requested_Stop``), the
row's status is ``interrupted``, which a resume solves again
(``store.RETRIED_STATUSES``).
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

import numpy as np

from ..ocp import PathDynamics, VelocityProfileProblem
from ..ocp.spec import auto_scheme, objective_spec, solve_values
from ..path.inverse_kinematics import inverse_kinematics
from ..path.tracking import PathTracking
from ..studies.refined_mesh import refine_case
from .points import PointInputs, SweepDefinition, SweepPoint

__all__ = ["solve_point", "clear_cache", "cache_info", "CACHE_SIZE", "INTERRUPTED_STATUS"]

CACHE_SIZE = 4
REFUSED_PREFIX = "infeasible_"  # the pre-check's statuses: no solve was run
STOPPED = "User_Requested_Stop"  # IPOPT stopped by a callback: on a worker, CasADi's own Ctrl-C check
INTERRUPTED_STATUS = "interrupted"
_LOADS = {"min_N1": ("N1", np.min), "min_N2": ("N2", np.min), "min_N3": ("N3", np.min),
          "peak_mu1": ("mu1", np.max), "peak_mu2": ("mu2", np.max)}


@dataclass
class _Entry:
    problem: VelocityProfileProblem | None
    error: str | None  # why this geometry has no problem
    dynamics: PathDynamics | None = None  # a refined mesh's: each point builds its problems
    paper_duration: float | None = None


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
        design = definition.params if definition.vary_design else inputs.params
        tracking = PathTracking(definition.path(inputs), design, inputs.layout,
                                track_offset=inputs.track_offset)
        dynamics = PathDynamics(tracking, wheel_loads=definition.wheel_loads)
        if definition.mesh == "refined":
            entry = _Entry(None, None, dynamics, inverse_kinematics(tracking, n=2001)[0].duration)
        else:
            scheme = auto_scheme(definition.objective, definition.scheme)
            problem = VelocityProfileProblem(dynamics, definition.objective, scheme=scheme,
                                             intervals=definition.intervals, limits=definition.problem_limits,
                                             vary_design=definition.vary_design)
            entry = _Entry(problem, None, paper_duration=float(problem.paper_guess[0]))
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
    numbers = {n: getattr(inputs, n) for n in limits if n not in ("drive", "current_rms")}
    kwargs = {"gamma": inputs.gamma} | solve_values(spec, limits, duration if spec.fixed_duration else None,
                                                    inputs.weight, numbers)
    if definition.vary_design:
        kwargs["params"] = inputs.params
    if inputs.drive is not None:
        kwargs["drive"] = inputs.drive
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
    row |= {"success": False, "valid": False, "status": "", "reasons": "", "objective": math.nan,
            "T": math.nan, "peak_M1": math.nan, "peak_M2": math.nan, "peak_lam1": math.nan,
            "peak_lam2": math.nan, **dict.fromkeys(_LOADS, math.nan), "N0": inputs.params.N0,
            "effort": math.nan, "battery_energy": math.nan, "drive_smoothing": math.nan, "iterations": 0,
            "solve_time": 0.0,
            "build_time": 0.0, "start": "", "intervals_final": definition.intervals,
            "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        entry, build_time = _entry(definition, inputs)
        row["build_time"] = build_time
        if entry.error is not None:
            row |= {"status": "invalid_geometry", "message": entry.error}
            return _finish(row, clock)
        duration = inputs.duration
        if objective_spec(definition.objective).fixed_duration and duration is None:
            duration = entry.paper_duration
            row["duration"] = duration
        try:
            kwargs = _solve_kwargs(definition, inputs, duration)
            if entry.problem is not None:
                result = entry.problem.solve(warm=warm, **kwargs)
            else:
                result, rounds = refine_case(entry.dynamics, definition.objective, definition.problem_limits,
                                             kwargs, definition.scheme, definition.intervals)
                row["intervals_final"] = result.intervals
        except ValueError as exc:
            row |= {"status": "invalid_input", "message": _one_line(exc)}
            return _finish(row, clock)
        # A refusal of the pre-check solved nothing.
        start = "refused" if result.status.startswith(REFUSED_PREFIX) else result.start
        status = INTERRUPTED_STATUS if result.status == STOPPED else result.status
        reasons = result.verdict.reasons if result.success else [f"{status}: {_one_line(result.message)}"]
        row |= {"success": bool(result.success), "valid": bool(result.valid), "status": status,
                "reasons": " | ".join(_one_line(r) for r in reasons),
                "message": _one_line(result.message), "iterations": result.iterations,
                "solve_time": result.solve_time, "start": start}
        if entry.problem is None:  # every solve of the refinement
            row |= {"iterations": sum(r["iterations"] for r in rounds),
                    "solve_time": sum(r["solve_time_s"] for r in rounds)}
        if result.success:
            peaks, h = result.peaks, result.histories
            row |= {"objective": result.objective, "T": result.duration, "effort": result.effort,
                    "battery_energy": result.battery_energy,
                    "drive_smoothing": result.drive_eps if result.drive is not None else math.nan}
            row |= {f"peak_{k}": peaks[k] for k in ("M1", "M2", "lam1", "lam2")}
            row |= {name: float(reduce(h[column])) for name, (column, reduce) in _LOADS.items()}
    except Exception as exc:  # any failure of a point is recorded, never raised
        message = _one_line(f"{type(exc).__name__}: {exc}")
        row |= {"success": False, "valid": False, "status": "error", "message": message,
                "reasons": f"error: {message}"}
    return _finish(row, clock)


def _finish(row: dict, clock: tuple[float, float]) -> dict:
    row["wall_time"] = time.perf_counter() - clock[0]
    row["cpu_time"] = time.process_time() - clock[1]
    row["finished_at"] = datetime.now(UTC).isoformat(timespec="microseconds")
    return row

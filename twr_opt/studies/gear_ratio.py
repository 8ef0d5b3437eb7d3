"""The gear ratio as a design variable: the best ``n`` of a drive for minimum time or minimum energy.

The drive's numbers are parameters of the optimisation problem, so one
problem per layout serves every ratio: the ratios of a grid are solved in
order, each warm from the last. The best ratio is then refined by golden-
section search on the bracket around the best grid point (each evaluation a
warm re-solve), to a relative tolerance in ``n``: the objective as a function
of ``n`` is smooth where the binding limit does not change, and the bracket
holds its minimum when the grid resolves it (the figure shows whether it does).

The grid and the search are one grid of ``intervals`` (a screening: each value
with its verdict, ``valid``); the best ratio is solved again on a mesh refined
until the drive's limits hold between the nodes (``refined_mesh.refine_case``),
and that profile, with its verdict, is the study's ``best`` (on one grid of 100
intervals the best ratio's current broke its limit between the nodes by 3.5 %).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..drive.params import DriveParams
from ..model.layout import Layout
from ..model.params import RobotParams
from ..ocp import OptimalProfile, PathDynamics, VelocityProfileProblem
from ..ocp.spec import DEFAULT_TRACTION
from ..path.geometry import Path
from ..path.tracking import PathTracking
from ..util.checks import check_number
from ..util.progress import Progress, quiet
from .optimization import grades_everywhere
from .refined_mesh import refine_case

__all__ = ["GearRatioStudy", "gear_ratio_study", "GEAR_OBJECTIVES"]

GEAR_OBJECTIVES = {"min-time": ("T", "s"), "min-energy": ("battery energy", "J")}
_GOLDEN = (math.sqrt(5) - 1) / 2


@dataclass(frozen=True)
class GearRatioStudy:
    """One drive's objective against its gear ratio on one layout.

    Attributes
    ----------
    drive : DriveParams
        The drive as given (its own ratio is one design among the grid's).
    layout : Layout
    objective : {"min-time", "min-energy"}
    ratios : ndarray (n,)
        The grid of gear ratios, increasing.
    values : ndarray (n,)
        The optimum at each ratio: T (s) or battery energy (J); NaN where the
        drive cannot carry the robot at that ratio (``statuses`` says why).
    statuses : tuple of str
    valid : tuple of bool
        Whether each grid point's profile passed its verdict (on the grid's one mesh).
    reasons : tuple of str
        Why a grid point that solved is invalid (its verdict's reasons), else "".
    best_ratio, best_value : float
        The refined best ratio and its optimum on the refined mesh (NaN if no ratio worked).
    search_value : float
        The optimum at ``best_ratio`` on the grid's mesh, where the search compared it.
    best : OptimalProfile or None
        The optimal profile at ``best_ratio``, on the refined mesh: ``best.valid``,
        ``best.verdict`` say whether it can be trusted.
    """

    drive: DriveParams
    layout: Layout
    objective: str
    ratios: np.ndarray
    values: np.ndarray
    statuses: tuple[str, ...]
    valid: tuple[bool, ...]
    best_ratio: float
    best_value: float
    best: OptimalProfile | None
    search_value: float = float("nan")
    reasons: tuple[str, ...] = ()

    @property
    def unit(self) -> str:
        """The objective's unit (s or J)."""
        return GEAR_OBJECTIVES[self.objective][1]

    @property
    def best_valid(self) -> bool:
        """The best ratio's profile passed its verdict."""
        return self.best is not None and self.best.valid

    @property
    def best_at_edge(self) -> bool:
        """The best ratio is not between two ratios of the grid that solved: at the first or
        the last, or past it (the search ran on towards a ratio that failed). The optimum may
        lie beyond the grid, or where the drive stops carrying the duty."""
        finite = self.ratios[np.isfinite(self.values)]
        return bool(finite.size and (self.best_ratio <= finite[0] or self.best_ratio >= finite[-1]
                                     or np.isclose(self.best_ratio, finite[0])
                                     or np.isclose(self.best_ratio, finite[-1])))

    def as_dict(self) -> dict:
        """Plain numbers for JSON (NaN as None)."""
        def num(x):
            return float(x) if np.isfinite(x) else None
        return {"drive": self.drive.name, "layout": self.layout.value, "objective": self.objective,
                "unit": self.unit, "gear_ratios": [float(n) for n in self.ratios],
                "values": [num(v) for v in self.values], "statuses": list(self.statuses),
                "valid": list(self.valid), "best_gear_ratio": num(self.best_ratio),
                "best_value": num(self.best_value), "search_value": num(self.search_value),
                "best_at_edge_of_grid": self.best_at_edge,
                "best_valid": self.best_valid, "best_intervals": self.best.intervals if self.best else None,
                "best_reasons": [f.message for f in self.best.verdict.findings] if self.best else []}


def _value(objective: str, result: OptimalProfile) -> float:
    if not result.success:
        return float("nan")
    return result.duration if objective == "min-time" else result.battery_energy


def gear_ratio_study(params: RobotParams, path: Path, layout: Layout | str, drive: DriveParams,
                     ratios: Sequence[float], objective: str = "min-time", gamma: float = 0.0,
                     duration: float | None = None, intervals: int = 100, track_offset: float | None = None,
                     tolerance: float = 1e-3, progress: Progress = quiet) -> GearRatioStudy:
    """The optimum of ``objective`` at every gear ratio of ``ratios``, and the best ratio.

    Parameters
    ----------
    ratios : sequence of float
        Gear ratios (motor turns per wheel turn), positive, at least 2.
    objective : {"min-time", "min-energy"}
        Minimum time, or minimum battery energy at ``duration`` (s; default
        the paper motion's), both under the drive's envelope, its RMS rating
        and the traction limits (``DEFAULT_TRACTION``).
    tolerance : float
        Relative tolerance of the refined best ratio.
    """
    if objective not in GEAR_OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(GEAR_OBJECTIVES)}, got {objective!r}")
    ratios = np.asarray([check_number("gear ratio", n, positive=True) for n in ratios], dtype=float)
    if ratios.size < 2 or np.any(np.diff(ratios) <= 0):
        raise ValueError("ratios must be at least two increasing gear ratios")
    layout = Layout.parse(layout)
    dynamics = PathDynamics(PathTracking(path, params, layout, track_offset))
    # The traction limits too (ocp.spec.DEFAULT_TRACTION): a ratio fast enough to lift the
    # caster or slip a wheel is no design.
    # The motor's RMS current within its continuous rating too, as a duty's sizing asks: the
    # fastest ratio ran 2.24 A RMS on a 1.5 A motor and was reported best.
    limits = ["drive", "current_rms"] + list(DEFAULT_TRACTION)
    problem = VelocityProfileProblem(dynamics, objective, intervals=intervals, limits=limits)
    values = ({} if grades_everywhere(path) else {"gamma": gamma}) | DEFAULT_TRACTION  # the route's own
    if objective == "min-energy":
        values["duration"] = duration or problem.paper_guess[0]

    def solve(n: float) -> OptimalProfile:
        return problem.solve(drive=dataclasses.replace(drive, gear_ratio=float(n)), warm=True, **values)

    results = []
    for n in ratios:
        results.append(solve(n))
        progress(f"{layout.value}, {drive.name}, n = {n:.4g}: "
                 + (f"{_value(objective, results[-1]):.6g} {GEAR_OBJECTIVES[objective][1]}"
                    if results[-1].success else results[-1].status))
    grid = np.array([_value(objective, r) for r in results])
    statuses = tuple(r.status if r.success else f"{r.status}: {r.message}" for r in results)
    valid = tuple(bool(r.success and r.valid) for r in results)
    reasons = tuple("; ".join(r.verdict.reasons) if r.success else "" for r in results)
    if not np.any(np.isfinite(grid)):
        nan = float("nan")
        return GearRatioStudy(drive, layout, objective, ratios, grid, statuses, valid, nan, nan, None,
                              reasons=reasons)
    k = int(np.nanargmin(grid))
    lo, hi = ratios[max(k - 1, 0)], ratios[min(k + 1, ratios.size - 1)]
    best_n, best = ratios[k], results[k]
    # Golden section on [lo, hi]; a failed solve counts as +inf (outside what the drive can do).
    cache = {}

    def f(n):
        if n not in cache:
            r = solve(n)
            cache[n] = (_value(objective, r) if r.success else math.inf, r)
            progress(f"{layout.value}, {drive.name}, search n = {n:.5g}: "
                     + (f"{cache[n][0]:.6g} {GEAR_OBJECTIVES[objective][1]}" if r.success else r.status))
        return cache[n][0]

    a, b = lo, hi
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    while (b - a) > tolerance * best_n:
        if f(c) < f(d):
            b, d = d, c
            c = b - _GOLDEN * (b - a)
        else:
            a, c = c, d
            d = a + _GOLDEN * (b - a)
    for n, (v, r) in cache.items():
        if v < _value(objective, best) or not best.success:
            best_n, best = n, r
    search_value = _value(objective, best)
    # The best ratio on a mesh refined until its limits hold between the nodes.
    at_best = values | {"drive": dataclasses.replace(drive, gear_ratio=float(best_n))}
    best, _ = refine_case(dynamics, objective, tuple(limits), at_best, intervals=intervals,
                          label=f"{layout.value}, {drive.name}, best n: ", progress=progress)
    best_value = _value(objective, best)
    progress(f"{layout.value}, {drive.name}: best n = {best_n:.5g} ({best_value:.6g} "
             f"{GEAR_OBJECTIVES[objective][1]}, N = {best.intervals}, "
             f"{'valid' if best.success and best.valid else 'INVALID'})")
    return GearRatioStudy(drive, layout, objective, ratios, grid, statuses, valid, float(best_n), best_value,
                          best, search_value, reasons)

"""``twr-opt optimize``: optimal velocity profiles along the path.

For each layout one ``VelocityProfileProblem`` is built and solved for every
inclination, each solve warm from the one before (a warm solve that fails is
repeated cold before it counts as failed). The paper's own profile on the same
path is computed alongside, as the reference of the comparison and the
figures, and it gives the default duration of the min-torque objective.

As for ``twr-opt paper``: every option is checked before anything is
computed, and the writing is all or nothing (a temporary directory moved into
place, ``twr_opt.output.paper_files``): an invalid option leaves ``--out`` as it was. A
failed solve is a *failed case* in ``summary.json`` (``success`` false, the
solver's status and which limit binds where), never a CSV; the command then
exits with 1 after writing everything else.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass
from functools import partial

import numpy as np

from .. import __version__
from ..model.layout import Layout
from ..model.params import PARAM_NAMES, RobotParams
from ..ocp import DEFAULT_SCHEME, OBJECTIVES, PathDynamics, Scheme, VelocityProfileProblem
from ..ocp.result import OptimalProfile
from ..output.paper_files import check_out_dir, write_files
from ..paper.case import CSV_COLUMNS, CaseResult, PaperSettings, check_feasible, integrate, run_layout
from ..path.tracking import PathTracking
from ..plots.optimal import optimal_figure, optimal_figure_name
from ..plots.paper import gamma_label, save_figure
from .common import (
    NON_NEGATIVE_PATH_OPTIONS,
    add_params_option,
    load_params,
    parse_angle,
    parse_integer,
    parse_layouts,
    parse_number,
    path_option_specs,
)

__all__ = ["register", "run", "OptimizeSettings", "CaseOutcome", "solve_layout", "format_comparison"]

_PAPER = PaperSettings()
_DEFAULT_TORQUE = 2.0         # N m, the paper min-time instance
_DEFAULT_WHEEL_SPEED = 15.0   # rad/s
_PATH_OPTIONS = path_option_specs(_PAPER)
_NON_NEGATIVE = NON_NEGATIVE_PATH_OPTIONS


def register(sub) -> None:
    parser = sub.add_parser(
        "optimize", help="optimal velocity profiles along the path: min-torque, min-time, time-energy",
        description="Find the best speed profile of the tracked point H along the paper's path, from "
                    "rest to rest: min-torque minimises int(M1^2 + M2^2) dt for a given duration, "
                    "min-time the duration under torque and wheel-speed limits, time-energy "
                    "T + w int(M1^2 + M2^2) dt under the same limits. Direct collocation in the path "
                    "parameter, solved by IPOPT. Writes one CSV per layout and inclination (the "
                    "columns of 'twr-opt paper'), summary.json and a figure per case against the "
                    "paper's profile into --out, and prints the layouts side by side. Exits with 1 "
                    "if a case failed (written as a failed case, never as a result).")
    parser.add_argument("--objective", metavar="min-torque|min-time|time-energy", default=None,
                        help="what to minimise (required)")
    parser.add_argument("--layout", default="both", metavar="dragging|propelling|both",
                        help="layout(s) to solve (default both)")
    parser.add_argument("--gamma", nargs="+", metavar="RAD", default=None,
                        help="inclination(s) of the motion plane in rad; 'pi/24' is accepted, a "
                             "negative one as --gamma=-pi/24 (default pi/24 and 0)")
    parser.add_argument("--duration", metavar="S", default=None,
                        help="duration T of the min-torque objective (s; default the paper "
                             "profile's duration on the same path)")
    parser.add_argument("--torque-limit", dest="torque_limit", metavar="NM", default=None,
                        help=f"|M1|, |M2| <= NM (N m; default {_DEFAULT_TORQUE:g} for the time "
                             "objectives, none for min-torque)")
    parser.add_argument("--wheel-speed-limit", dest="wheel_speed_limit", metavar="RAD_S", default=None,
                        help=f"|dalpha1|, |dalpha2| <= RAD_S (rad/s; default {_DEFAULT_WHEEL_SPEED:g} "
                             "for the time objectives, none for min-torque)")
    parser.add_argument("--weight", metavar="W", default=None,
                        help="w of time-energy, per N^2 m^2 s (required for time-energy)")
    parser.add_argument("--friction", metavar="MU", default=None,
                        help="no-slip limit |lambda| <= MU (N1 + N2) (friction coefficient; default none)")
    parser.add_argument("--intervals", metavar="N", default="100",
                        help="collocation intervals, evenly spaced in p within each path segment "
                             "(at least one per segment, default 100)")
    parser.add_argument("--scheme", metavar="NAME", default=DEFAULT_SCHEME,
                        help="collocation scheme: trapezoidal, hermite-simpson, legendre-2..5, "
                             f"radau-2..5 (default {DEFAULT_SCHEME})")
    for dest, flag, metavar, text in _PATH_OPTIONS:
        parser.add_argument(flag, dest=dest, metavar=metavar, default=None, help=text)
    add_params_option(parser)
    parser.add_argument("--out", default="results/optimize", metavar="DIR",
                        help="output directory (default results/optimize)")
    parser.add_argument("--no-figures", action="store_true", help="write the data only")
    parser.set_defaults(run=run)


# ---------------------------------------------------------------------- settings
@dataclass(frozen=True)
class OptimizeSettings:
    """Everything ``twr-opt optimize`` solves, checked.

    ``duration`` (s) is None for "the paper profile's"; the limits are None
    where the problem has none (N m, rad/s, friction coefficient); ``paper``
    holds the path, the tracked point, the layouts and the inclinations.
    """

    objective: str
    paper: PaperSettings
    duration: float | None = None
    torque_limit: float | None = None
    wheel_speed_limit: float | None = None
    weight: float | None = None
    friction: float | None = None
    intervals: int = 100
    scheme: str = DEFAULT_SCHEME

    def limits(self) -> dict:
        return {"torque_limit": self.torque_limit, "wheel_speed_limit": self.wheel_speed_limit,
                "friction": self.friction, "weight": self.weight}


def _number(text: str, flag: str, non_negative: bool = False) -> float:
    value = parse_number(text, flag)
    if non_negative and value < 0:
        raise ValueError(f"{flag} must be >= 0, got {text!r}")
    if not non_negative and value <= 0:
        raise ValueError(f"{flag} must be positive, got {text!r}")
    return value


def _settings(args) -> OptimizeSettings:
    if args.objective is None:
        raise ValueError(f"--objective is required: {', '.join(OBJECTIVES)}")
    objective = args.objective.strip().lower()
    if objective not in OBJECTIVES:
        raise ValueError(f"--objective must be one of {', '.join(OBJECTIVES)}, got {args.objective!r}")
    layouts = parse_layouts(args.layout)
    gammas = _PAPER.gammas if args.gamma is None else tuple(parse_angle(g) for g in args.gamma)
    if len(set(gammas)) != len(gammas):
        raise ValueError(f"--gamma lists an inclination twice: {' '.join(args.gamma)}")
    labels = [gamma_label(g) for g in gammas]
    if len(set(labels)) != len(labels):
        raise ValueError(f"--gamma: inclinations too close to tell apart in file names: "
                         f"{' '.join(args.gamma)}")
    path_values = {}
    for dest, flag, _, _ in _PATH_OPTIONS:
        text = getattr(args, dest)
        if text is not None:
            path_values[dest] = _number(text, flag, non_negative=dest in _NON_NEGATIVE)
    paper = PaperSettings(layouts=layouts, gammas=gammas, **path_values)

    def optional(flag, text):
        return None if text is None else _number(text, flag)

    duration = optional("--duration", args.duration)
    torque = optional("--torque-limit", args.torque_limit)
    speed = optional("--wheel-speed-limit", args.wheel_speed_limit)
    weight = optional("--weight", args.weight)
    friction = optional("--friction", args.friction)
    if objective == "min-torque":
        if weight is not None:
            raise ValueError("--weight applies to the time-energy objective only")
    else:
        if duration is not None:
            raise ValueError(f"--duration: {objective} finds the duration; do not give one")
        torque = _DEFAULT_TORQUE if torque is None else torque
        speed = _DEFAULT_WHEEL_SPEED if speed is None else speed
        if objective == "min-time" and weight is not None:
            raise ValueError("--weight applies to the time-energy objective only")
        if objective == "time-energy" and weight is None:
            raise ValueError("--weight is required for time-energy (w in T + w int(M1^2 + M2^2) dt, "
                             "per N^2 m^2 s)")
    intervals = parse_integer(args.intervals, "--intervals", 2)
    try:
        scheme = Scheme.parse(args.scheme).name
    except ValueError as exc:
        raise ValueError(f"--scheme: {exc}") from None
    return OptimizeSettings(objective, paper, duration, torque, speed, weight, friction, intervals, scheme)


# ---------------------------------------------------------------------- solving
@dataclass(frozen=True)
class CaseOutcome:
    """One layout at one inclination: the optimal profile (or its failure),
    the paper's profile on the same path, and how the solve was started."""

    layout: Layout
    gamma: float
    profile: OptimalProfile
    paper: CaseResult
    start: str  # "cold", "warm" or "cold after a failed warm start"

    @property
    def name(self) -> str:
        return f"{self.layout.value}_gamma_{gamma_label(self.gamma)}"


def _quiet(_: str) -> None:
    pass


def solve_layout(params: RobotParams, layout: Layout, settings: OptimizeSettings,
                 progress=_quiet) -> tuple[list[CaseOutcome], float]:
    """Build one problem for ``layout`` and solve every inclination of
    ``settings``, warm from the previous solve. Returns the cases and the build time (s)."""
    paper_settings = settings.paper
    path = paper_settings.path()
    tracking = PathTracking(path, params, layout, paper_settings.track_offset)
    papers = run_layout(params, layout, paper_settings, round_trip=False, path=path)
    dynamics = PathDynamics(tracking)
    problem = VelocityProfileProblem(dynamics, settings.objective, scheme=settings.scheme,
                                     intervals=settings.intervals,
                                     limits=[name for name, value in settings.limits().items()
                                             if value is not None and name != "weight"])
    progress(f"{layout.value}: {settings.objective}, {settings.scheme}, N = {settings.intervals} "
             f"built in {problem.build_time:.2f} s")
    values = {"torque_limit": settings.torque_limit, "wheel_speed_limit": settings.wheel_speed_limit,
              "friction": settings.friction, "weight": settings.weight}
    values = {k: v for k, v in values.items() if v is not None}
    if settings.objective == "min-torque":
        values["duration"] = papers[0].duration if settings.duration is None else settings.duration
    outcomes = []
    warm = False
    for paper in papers:
        profile = problem.solve(gamma=paper.gamma, warm=warm, **values)
        start = "warm" if warm else "cold"
        if warm and not profile.success and profile.iterations > 0:
            profile = problem.solve(gamma=paper.gamma, **values)
            start = "cold after a failed warm start"
        warm = warm or profile.success
        outcomes.append(CaseOutcome(layout, paper.gamma, profile, paper, start))
        progress(f"{layout.value}, gamma = {paper.gamma:.6g} rad ({start}): {profile.status}; "
                 f"{profile.message}")
    return outcomes, problem.build_time


# ---------------------------------------------------------------------- reporting
def _finite(x) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _paper_record(paper: CaseResult) -> dict:
    effort = integrate(paper.dynamics.M1**2 + paper.dynamics.M2**2, paper.trajectory.t)
    return {"duration": paper.duration, "effort_N2m2s": effort, "peaks": paper.peaks}


def _case_record(outcome: CaseOutcome, csv: str | None, figure: str | None) -> dict:
    pr = outcome.profile
    return {"layout": outcome.layout.value, "gamma": outcome.gamma, "csv": csv,
            "success": bool(pr.success), "status": pr.status, "message": pr.message,
            "objective": _finite(pr.objective), "duration": _finite(pr.duration),
            "iterations": int(pr.iterations), "solve_time_s": float(pr.solve_time), "start": outcome.start,
            "peaks": pr.peaks, "overshoot": pr.overshoot.as_dict(),
            "effort_N2m2s": _finite(pr.effort),
            "model_error_Nm": _finite(pr.model_error), "limits": pr.limits,
            "wait_s": {"start": float(pr.dwell[0]), "end": float(pr.dwell[1])},
            "figure": figure, "paper": _paper_record(outcome.paper)}


def summary_dict(params: RobotParams, settings: OptimizeSettings, outcomes: list[CaseOutcome],
                 build_times: dict, files: dict) -> dict:
    """The JSON record of a run; ``files[name] = (csv, figure)`` (None where not written)."""
    path = settings.paper.path()
    d = params.l5 if settings.paper.track_offset is None else settings.paper.track_offset
    return {
        "tool": "twr-opt optimize", "version": __version__,
        "objective": settings.objective, "scheme": settings.scheme, "intervals": settings.intervals,
        "limits": settings.limits(), "duration_requested": settings.duration,
        "params": {name: getattr(params, name) for name in PARAM_NAMES},
        "n0": "derived" if params.n0_derived else "table",
        "track_offset": d,
        "path": {"spec": path.spec, "p_end": path.p_end},
        "build_time_s": build_times,
        "cases": [_case_record(o, *files[o.name]) for o in outcomes],
        "all_succeeded": all(o.profile.success for o in outcomes),
    }


def format_comparison(outcomes: list[CaseOutcome]) -> str:
    """The layouts side by side, one block of rows per inclination."""
    layouts = list(dict.fromkeys(o.layout for o in outcomes))
    gammas = list(dict.fromkeys(o.gamma for o in outcomes))
    by_key = {(o.layout, o.gamma): o for o in outcomes}
    width = 16
    head = f"{'gamma[rad]':>10}  {'':<22}" + "".join(f"{x.value:>{width}}" for x in layouts)
    rows = [head]

    def cell(o: CaseOutcome | None, what) -> str:
        if o is None:
            return f"{'-':>{width}}"
        text = what(o)
        return f"{text:>{width}}"

    def ok(fn):
        return lambda o: fn(o.profile) if o.profile.success else "-"

    quantities = [
        ("status", lambda o: "ok" if o.profile.success else "FAILED"),
        ("objective", ok(lambda p: f"{p.objective:.6g}")),
        ("T [s]", ok(lambda p: f"{p.duration:.4f}")),
        ("wait start/end [s]", ok(lambda p: f"{p.dwell[0]:.3f}/{p.dwell[1]:.3f}")),
        ("int M^2 dt [N^2 m^2 s]", ok(lambda p: f"{p.effort:.5g}")),
        ("|M1| max [N m]", ok(lambda p: f"{p.peaks['M1']:.4f}")),
        ("|M2| max [N m]", ok(lambda p: f"{p.peaks['M2']:.4f}")),
        ("|lam| max [N]", ok(lambda p: f"{max(p.peaks['lam1'], p.peaks['lam2']):.4f}")),
        ("overshoot M [N m]", ok(lambda p: f"{p.overshoot.torque:.2e}")),
        ("overshoot da [rad/s]", ok(lambda p: f"{p.overshoot.wheel_speed:.2e}")),
        ("iterations", lambda o: f"{o.profile.iterations}"),
        ("solve [ms]", lambda o: f"{o.profile.solve_time * 1e3:.0f} {o.start.split()[0]}"),
        ("paper T [s]", lambda o: f"{o.paper.duration:.4f}"),
        ("paper int M^2 dt", lambda o: f"{_paper_record(o.paper)['effort_N2m2s']:.5g}"),
    ]
    for g in gammas:
        for i, (label, what) in enumerate(quantities):
            lead = f"{g:>10.6g}" if i == 0 else f"{'':>10}"
            rows.append(f"{lead}  {label:<22}" + "".join(cell(by_key.get((x, g)), what) for x in layouts))
    failed = [o for o in outcomes if not o.profile.success]
    for o in failed:
        rows.append(f"FAILED {o.layout.value}, gamma = {o.gamma:.6g}: {o.profile.status}: "
                    f"{o.profile.message}")
    return "\n".join(rows)


def _write_csv(profile: OptimalProfile, path) -> None:
    h = profile.histories
    data = np.column_stack([h[k] for k in CSV_COLUMNS])
    np.savetxt(path, data, delimiter=",", header=",".join(CSV_COLUMNS), comments="", fmt="%.17g")


def write_outputs(params, settings, outcomes, build_times, out_dir, figures: bool = True) -> list:
    """Every CSV, figure and ``summary.json``, all or nothing (``output.write_files``)."""
    writers, files = {}, {}
    for o in outcomes:
        csv = figure = None
        if o.profile.success:
            csv = f"{o.name}.csv"
            writers[csv] = partial(_write_csv, o.profile)
            if figures:
                figure = optimal_figure_name(o.layout.value, o.gamma)
                writers[figure] = partial(_write_figure, o)
        files[o.name] = (csv, figure)
    summary = summary_dict(params, settings, outcomes, build_times, files)
    writers["summary.json"] = partial(_write_json, summary)
    return write_files(out_dir, writers)


def _write_figure(outcome: CaseOutcome, path) -> None:
    save_figure(optimal_figure(outcome.profile, outcome.paper), path)


def _write_json(summary: dict, path) -> None:
    with open(path, "w") as f:
        json.dump(summary, f, indent=2, allow_nan=False)
        f.write("\n")


def run(args) -> int:
    clock = time.perf_counter()
    settings = _settings(args)
    out_dir = check_out_dir(args.out)
    params = load_params(args)
    check_feasible(params, settings.paper)  # path, tracked point, the paper profile's phases

    def progress(message: str) -> None:
        print(f"twr-opt optimize: {message}", file=sys.stderr, flush=True)

    progress(f"{settings.objective}: {len(settings.paper.layouts)} layout(s) x "
             f"{len(settings.paper.gammas)} inclination(s), {settings.scheme}, N = {settings.intervals}")
    outcomes, build_times = [], {}
    for layout in settings.paper.layouts:
        cases, build_times[layout.value] = solve_layout(params, layout, settings, progress)
        outcomes += cases
    written = write_outputs(params, settings, outcomes, build_times, out_dir,
                            figures=not args.no_figures)
    failed = sum(not o.profile.success for o in outcomes)
    progress(f"wrote {len(written)} files to {out_dir}/ ({time.perf_counter() - clock:.2f} s in all)"
             + (f"; {failed} case(s) FAILED" if failed else ""))
    print(format_comparison(outcomes))
    return 1 if failed else 0

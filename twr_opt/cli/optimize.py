"""``twr-opt optimize``: optimal velocity profiles along a path (``studies.optimization``).

Every option is checked before anything is computed, and the writing is all
or nothing (``output.optimize_files``): an invalid option leaves ``--out`` as
it was (exit 2). A failed solve is written as a failed case, a solved one
whose verdict fails as an invalid case with its reasons; the command then
exits with 1 after writing everything.
"""

from __future__ import annotations

import time

from ..drive.params import DriveParams
from ..ocp import DEFAULT_LIMITS, OBJECTIVES, SCHEME_NAMES
from ..ocp.problem import MAX_INTERVALS
from ..ocp.spec import DEFAULT_TRACTION
from ..output.optimize_files import check_case_names, optimize_table, write_outputs
from ..paper.case import PaperSettings
from ..path.geometry import paper_path
from ..path.grade_label import grade_label, route_grades
from ..studies.optimization import MESHES, OptimizeSettings, check_case, solve_layout
from . import common
from .scenario import add_drive_options, add_route_option, add_wheel_loads_option, load_route

__all__ = ["register", "run", "route_inclinations"]

_PAPER = PaperSettings()
_PATH_OPTIONS = common.path_option_specs(_PAPER)
_TORQUE, _SPEED = DEFAULT_LIMITS["torque_limit"], DEFAULT_LIMITS["wheel_speed_limit"]
_MU, _LIFT = DEFAULT_TRACTION["friction"], DEFAULT_TRACTION["lift_off"]  # for the description
_SOLVE_OPTIONS = (
    ("duration", "--duration", "S", "duration T of min-torque and min-energy (s; default the paper "
                                    "profile's duration on the same path)"),
    ("torque_limit", "--torque-limit", "NM", f"|M1|, |M2| <= NM (N m; default {_TORQUE:g} for the time "
                                             "objectives without a drive, none otherwise)"),
    ("wheel_speed_limit", "--wheel-speed-limit", "RAD_S",
     f"|dalpha1|, |dalpha2| <= RAD_S (rad/s; default {_SPEED:g} for the time objectives without a drive, "
     "none otherwise)"),
    ("weight", "--weight", "W", "w of time-energy, per N^2 m^2 s (per J with a drive; required for it)"),
)
_HELP = "optimal velocity profiles along the path: min-torque, min-time, time-energy, min-energy"
_DESCRIPTION = f"""\
Find the best speed profile of the tracked point H along the paper's path (or --route), from rest
to rest: min-torque minimises int(M1^2 + M2^2) dt for a given duration, min-time the duration under
torque and wheel-speed limits (or a drive's envelope, --drive), time-energy T + w int(M1^2 + M2^2)
dt (T + w E_battery with a drive), min-energy the drive's battery energy at a given duration.
All but min-torque also keep each drive wheel within friction {_MU:g} and every wheel and the caster
loaded by {_LIFT:g} N unless told otherwise (--friction, --lift-off; 'none' drops the limit). By
default each case is solved on a refined mesh, so that the limits hold between the nodes.
Every result gets a verdict (no wheel lifts off, no wheel slips, the limits hold between the
nodes). Writes one CSV per layout and inclination, summary.json and a figure per case against the
paper's profile into --out, and prints the layouts side by side. Exits with 1 if a case failed
or is invalid (written as such, its figure titled INVALID), 2 on a bad option.
"""


def register(sub) -> None:
    parser = common.add_command(sub, "optimize", run, help=_HELP, description=_DESCRIPTION)
    parser.add_argument("--objective", metavar="|".join(OBJECTIVES), default=None,
                        help="what to minimise (required)")
    common.add_case_options(parser)
    common.add_text_options(parser, _SOLVE_OPTIONS)
    common.add_traction_options(parser)
    add_drive_options(parser, "the motion stays within its voltage and peak current, the energy is its "
                              "battery's")
    add_wheel_loads_option(parser, "dynamic")
    parser.add_argument("--intervals", metavar="N", default=None,
                        help="collocation intervals, evenly spaced in p within each path segment "
                             f"(at most {MAX_INTERVALS}; the first grid of a refined mesh; default 100 "
                             "on a fixed mesh, the refinement's own otherwise)")
    parser.add_argument("--resolution", metavar="PER_METRE", default=None,
                        help="intervals per metre of the route instead of --intervals (long routes)")
    parser.add_argument("--mesh", metavar="|".join(MESHES), default="refined",
                        help="refined (default): refine each case's grid until the limits hold between "
                             "the nodes; fixed: one grid per layout, inclinations re-solved warm")
    parser.add_argument("--scheme", metavar="NAME", default=None,
                        help=f"collocation scheme of the NLP: {', '.join(SCHEME_NAMES)} (default by "
                             "objective: trapezoidal for min-torque, radau-3 for min-time and time-energy "
                             "(the cone program for min-time where it applies), hermite-simpson for "
                             "min-energy)")
    common.add_text_options(parser, _PATH_OPTIONS)
    add_route_option(parser)
    common.add_params_option(parser)
    common.add_output_options(parser, "results/optimize")


def route_inclinations(route, texts, default) -> tuple[float, ...]:
    """The inclinations to solve on ``route``: those given (or ``default``), or, when the
    route sets the grade of every segment (the solve's gamma then applies nowhere),
    that of its first segment alone, the case's key (the outputs name the route's grades,
    ``path.grade_label``); ``--gamma`` is then refused."""
    grades = route_grades(route)
    if grades is not None:
        if texts is not None:
            raise ValueError("--gamma: the route sets the grade of every segment; it applies nowhere")
        return grades[:1]
    return common.parse_inclinations(texts, default)


def _settings(args, params) -> OptimizeSettings:
    if args.objective is None:
        raise ValueError(f"--objective is required: {', '.join(OBJECTIVES)}")
    geometry = common.read_numbers(args, _PATH_OPTIONS)
    track_offset = geometry.pop("track_offset", None)
    if args.route is not None and geometry:
        raise ValueError(f"--{next(iter(geometry)).replace('_', '-')} shapes the paper's path; "
                         "not with --route")
    route = None if args.route is None and args.route_tolerance is None else \
        load_route(args.route, track_offset or params.l5, paper_path(), args.route_tolerance)
    gammas = route_inclinations(route, args.gamma, _PAPER.gammas)
    check_case_names(gammas)
    paper = PaperSettings(layouts=common.parse_layouts(args.layout), gammas=gammas, track_offset=track_offset,
                          **geometry)
    (friction, lift_off), no_default = common.read_traction(args)
    drive = DriveParams.from_toml(args.drive) if args.drive is not None else None
    intervals = None if args.intervals is None else common.parse_integer("--intervals", args.intervals,
                                                                          minimum=2)
    if intervals is not None and intervals > MAX_INTERVALS:
        raise ValueError(f"--intervals {intervals} is more than the {MAX_INTERVALS} this machine can build "
                         "(the build alone would take minutes and gigabytes); for a long route give "
                         "--resolution PER_METRE")
    resolution = common.parse_number("--resolution", args.resolution, positive=True, required=False)
    if intervals is not None and resolution is not None:
        raise ValueError("--intervals and --resolution both set the grid: give one")
    mesh = args.mesh.strip().lower()
    if mesh not in MESHES:
        raise ValueError(f"--mesh must be one of {', '.join(MESHES)}, got {args.mesh!r}")
    try:
        return OptimizeSettings(args.objective.strip().lower(), paper, scheme=args.scheme,
                                intervals=intervals, resolution=resolution, friction=friction,
                                lift_off=lift_off, drive=drive,
                                rms_current=args.rms_current, wheel_loads=args.wheel_loads, route=route,
                                mesh=mesh, no_default=no_default,
                                **common.read_numbers(args, _SOLVE_OPTIONS))
    except ValueError as exc:
        if str(exc).startswith("resolution "):
            raise ValueError(f"--{exc}") from None
        raise


def run(args) -> int:
    clock = time.perf_counter()
    out_dir, params, progress = common.prepare(args, "optimize")
    settings = _settings(args, params)
    given = settings.paper.take_off
    settings = check_case(params, settings)  # path, tracked point, the paper profile's phases
    if settings.paper.take_off != given:
        progress(f"the route is shorter than the reference motion's ramps: take-off and braking "
                 f"{settings.paper.take_off:.3g} s each")
    n = "refined from the default grid" if settings.intervals is None and settings.mesh == "refined" else \
        f"N = {settings.intervals or 100}" + (" (first grid, refined)" if settings.mesh == "refined" else "")
    gammas = settings.paper.gammas
    inclinations = grade_label(gammas[0], route_grades(settings.path()), f"x {len(gammas)} inclination(s)")
    progress(f"{settings.objective}: {len(settings.paper.layouts)} layout(s) "
             f"{inclinations}, {settings.scheme or 'scheme by objective'}, {n}, "
             f"{settings.wheel_loads} wheel loads, limits {', '.join(settings.problem_limits) or 'none'}")
    outcomes, build_times = [], {}
    for layout in settings.paper.layouts:
        cases, build_times[layout.value] = solve_layout(params, layout, settings, progress)
        outcomes += cases
    written = write_outputs(params, settings, outcomes, build_times, out_dir, figures=not args.no_figures)
    failed = sum(not o.profile.success for o in outcomes)
    invalid = sum(o.profile.success and not o.profile.valid for o in outcomes)
    note = "".join([f"; {failed} case(s) FAILED" if failed else "",
                    f"; {invalid} case(s) INVALID" if invalid else ""])
    common.report_written(progress, written, out_dir, clock, note)
    print(optimize_table(outcomes))
    return 1 if failed or invalid else 0

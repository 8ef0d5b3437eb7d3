"""``twr-opt optimize``: optimal velocity profiles along the path (``studies.optimization``).

Every option is checked before anything is computed, and the writing is all
or nothing (``output.optimize_files``): an invalid option leaves ``--out`` as
it was. A failed solve is written as a failed case, never as a result; the
command then exits with 1 after writing everything else.
"""

from __future__ import annotations

import time

from ..ocp import DEFAULT_LIMITS, DEFAULT_SCHEME, SCHEME_NAMES
from ..output.optimize_files import check_case_names, optimize_table, write_outputs
from ..paper.case import PaperSettings, check_feasible
from ..studies.optimization import BOX_OBJECTIVES, OptimizeSettings, solve_layout
from . import common

__all__ = ["register", "run"]

_PAPER = PaperSettings()
_PATH_OPTIONS = common.path_option_specs(_PAPER)
_TORQUE, _SPEED = DEFAULT_LIMITS["torque_limit"], DEFAULT_LIMITS["wheel_speed_limit"]
_SOLVE_OPTIONS = (
    ("duration", "--duration", "S", "duration T of the min-torque objective (s; default the paper "
                                    "profile's duration on the same path)"),
    ("torque_limit", "--torque-limit", "NM", f"|M1|, |M2| <= NM (N m; default {_TORQUE:g} for the time "
                                             "objectives, none for min-torque)"),
    ("wheel_speed_limit", "--wheel-speed-limit", "RAD_S",
     f"|dalpha1|, |dalpha2| <= RAD_S (rad/s; default {_SPEED:g} for the time objectives, none for "
     "min-torque)"),
    ("weight", "--weight", "W", "w of time-energy, per N^2 m^2 s (required for time-energy)"),
    ("friction", "--friction", "MU", "no-slip limit |lambda| <= MU (N1 + N2) (friction coefficient; "
                                     "default none)"),
)
_HELP = "optimal velocity profiles along the path: min-torque, min-time, time-energy"
_DESCRIPTION = """\
Find the best speed profile of the tracked point H along the paper's path, from rest to rest: min-
torque minimises int(M1^2 + M2^2) dt for a given duration, min-time the duration under torque and
wheel-speed limits, time-energy T + w int(M1^2 + M2^2) dt under the same limits. Direct collocation
in the path parameter, solved by IPOPT. Writes one CSV per layout and inclination (the columns of
'twr-opt paper'), summary.json and a figure per case against the paper's profile into --out, and
prints the layouts side by side. Exits with 1 if a case failed (written as a failed case, never as a
result).
"""


def register(sub) -> None:
    parser = common.add_command(sub, "optimize", run, help=_HELP, description=_DESCRIPTION)
    parser.add_argument("--objective", metavar="|".join(BOX_OBJECTIVES), default=None,
                        help="what to minimise (required)")
    common.add_case_options(parser)
    common.add_text_options(parser, _SOLVE_OPTIONS)
    parser.add_argument("--intervals", metavar="N", default="100",
                        help="collocation intervals, evenly spaced in p within each path segment "
                             "(at least one per segment, default 100)")
    parser.add_argument("--scheme", metavar="NAME", default=DEFAULT_SCHEME,
                        help=f"collocation scheme: {', '.join(SCHEME_NAMES)} (default {DEFAULT_SCHEME})")
    common.add_text_options(parser, _PATH_OPTIONS)
    common.add_params_option(parser)
    common.add_output_options(parser, "results/optimize")


def _settings(args) -> OptimizeSettings:
    if args.objective is None:
        raise ValueError(f"--objective is required: {', '.join(BOX_OBJECTIVES)}")
    gammas = common.parse_inclinations(args.gamma, _PAPER.gammas)
    check_case_names(gammas)
    paper = PaperSettings(layouts=common.parse_layouts(args.layout), gammas=gammas,
                          **common.read_numbers(args, _PATH_OPTIONS))
    return OptimizeSettings(args.objective.strip().lower(), paper, scheme=args.scheme,
                            intervals=common.parse_integer("--intervals", args.intervals, minimum=2),
                            **common.read_numbers(args, _SOLVE_OPTIONS))


def run(args) -> int:
    clock = time.perf_counter()
    settings = _settings(args)
    out_dir, params, progress = common.prepare(args, "optimize")
    check_feasible(params, settings.paper)  # path, tracked point, the paper profile's phases
    progress(f"{settings.objective}: {len(settings.paper.layouts)} layout(s) x "
             f"{len(settings.paper.gammas)} inclination(s), {settings.scheme}, N = {settings.intervals}")
    outcomes, build_times = [], {}
    for layout in settings.paper.layouts:
        cases, build_times[layout.value] = solve_layout(params, layout, settings, progress)
        outcomes += cases
    written = write_outputs(params, settings, outcomes, build_times, out_dir, figures=not args.no_figures)
    failed = sum(not o.profile.success for o in outcomes)
    common.report_written(progress, written, out_dir, clock, f"; {failed} case(s) FAILED" if failed else "")
    print(optimize_table(outcomes))
    return 1 if failed else 0

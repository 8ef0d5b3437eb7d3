"""``twr-opt compare``: dragging vs propelling, the paper's motion against optimal profiles.

The README's main job (``studies.comparison``). For both layouts and
``gamma`` in {pi/24, 0}: the paper's case, the paper min-torque profile
(``T`` = the paper's duration) and the paper min-time profile (torque and
wheel-speed limits, each drive wheel's friction and no lift-off, held
between the nodes), in one load model (``--wheel-loads``, default the loads
from the dynamics); a report with its figures and data goes to ``--out``
(all or nothing, ``output.report``), progress to stderr, the comparison
table and what the traction limits cost in time to stdout. Exit code 1,
after writing, if any run is invalid (a failed solve, or a verdict that
fails: the report says which and why).
"""

from __future__ import annotations

import time
from dataclasses import replace

from ..drive.params import load_drives
from ..ocp import SCHEME_NAMES
from ..output.drives_section import drives_table
from ..output.records import N0_SOURCES
from ..output.report import write_report
from ..output.report_text import comparison_table, traction_table
from ..paper.case import LOAD_MODEL_TEXT, VERDICT_SAMPLES, check_feasible
from ..path.geometry import paper_path
from ..path.grade_label import grade_label, route_grades
from ..studies.compare_drives import drive_verdicts
from ..studies.comparison import CompareSettings, run_comparison
from . import common
from .scenario import add_route_option, add_wheel_loads_option, load_route

__all__ = ["register", "run"]

_DEFAULTS = CompareSettings()
_QUICK = CompareSettings.quick()
_HELP = "the main job: dragging vs propelling, the paper's motion against optimal profiles"
_DESCRIPTION = """\
For both layouts and gamma in {pi/24, 0}: the paper's case, the min-torque profile in the paper's
time (min int (M1^2 + M2^2) dt) and the min-time profile under torque and wheel-speed limits and the
traction limits (each drive wheel's friction within --friction, every wheel and the caster loaded by
at least --lift-off), held between the nodes. Writes report.md with its figures and the CSV/JSON
behind every number into --out, prints the comparison table (peak and RMS torques, peak |lambda|,
peak wheel speed, the drives' net work (Wnet: braking regenerated) and the work they put in (W+: none),
int (M1^2 + M2^2) dt and its saving over the paper's motion, the friction each drive wheel needs,
the least wheel load, the verdict) and what the traction limits cost in time.
Exits with 1, after writing, if any run is invalid.
"""


def register(sub) -> None:
    parser = common.add_command(sub, "compare", run, help=_HELP, description=_DESCRIPTION)
    common.add_output_options(parser, "results/compare", figures=False)
    parser.add_argument("--intervals", default=None, metavar="N",
                        help=f"collocation intervals (>= 2, default {_DEFAULTS.intervals}; "
                             f"{_QUICK.intervals} with --quick)")
    parser.add_argument("--scheme", default=_DEFAULTS.scheme, metavar="SCHEME",
                        help=f"collocation scheme of the min-torque profiles: {', '.join(SCHEME_NAMES)} "
                             f"(default {_DEFAULTS.scheme}; the min-time profiles are cone programs on "
                             "the trapezoidal scheme)")
    parser.add_argument("--samples", default=None, metavar="N",
                        help=f"points of the paper case's time grid (>= 3, default {_DEFAULTS.samples}; "
                             f"{_QUICK.samples} with --quick; its verdict judges at least {VERDICT_SAMPLES})")
    parser.add_argument("--torque-limit", default=str(_DEFAULTS.torque_limit), metavar="NM",
                        help=f"|M_i| limit of the min-time profile (N m, default {_DEFAULTS.torque_limit:g})")
    parser.add_argument("--wheel-speed-limit", default=str(_DEFAULTS.wheel_speed_limit), metavar="RAD_S",
                        help="|dalpha_i| limit of the min-time profile "
                             f"(rad/s, default {_DEFAULTS.wheel_speed_limit:g})")
    parser.add_argument("--friction", default=str(_DEFAULTS.friction), metavar="MU",
                        help="the friction coefficient each drive wheel may use: a limit of the min-time "
                             f"profile and what every run is judged against (default {_DEFAULTS.friction:g})")
    parser.add_argument("--lift-off", dest="lift_off", default=str(_DEFAULTS.lift_off), metavar="N",
                        help="the least normal load of each wheel and the caster (N, >= 0; default "
                             f"{_DEFAULTS.lift_off:g}), likewise")
    add_wheel_loads_option(parser, _DEFAULTS.wheel_loads)
    add_route_option(parser)
    parser.add_argument("--drive", action="append", metavar="FILE|DIR", default=None,
                        help="a drive file or a folder of them (repeatable): the report gains a drives "
                             "section, each drive's verdict on each compared motion")
    parser.add_argument("--quick", action="store_true",
                        help=f"a coarser, faster run: {_QUICK.intervals} intervals, {_QUICK.samples} "
                             "samples, no round trip")
    common.add_params_option(parser)


def _settings(args) -> CompareSettings:
    base = _QUICK if args.quick else _DEFAULTS

    def integer(text, flag, default, minimum):
        return default if text is None else common.parse_integer(flag, text, minimum=minimum)

    return CompareSettings(
        scheme=args.scheme, round_trip=base.round_trip,
        intervals=integer(args.intervals, "--intervals", base.intervals, 2),
        samples=integer(args.samples, "--samples", base.samples, 3),
        torque_limit=common.parse_number("--torque-limit", args.torque_limit, positive=True),
        wheel_speed_limit=common.parse_number("--wheel-speed-limit", args.wheel_speed_limit, positive=True),
        friction=common.parse_number("--friction", args.friction, positive=True),
        lift_off=common.parse_number("--lift-off", args.lift_off, non_negative=True),
        wheel_loads=args.wheel_loads, min_time_intervals=base.min_time_intervals)


def run(args) -> int:
    clock = time.perf_counter()
    settings = _settings(args)
    out_dir, params, progress = common.prepare(args, "compare")
    path = load_route(args.route, params.l5, paper_path(), args.route_tolerance)
    grades = route_grades(path)
    if grades is not None:  # the route's grades replace the paper's two (the first is the case's key)
        settings = replace(settings, gammas=grades[:1])
    check_feasible(params, settings.paper_settings(), path)  # a bad setting: one error line, before any work
    inclinations = grade_label(settings.gammas[0], grades, f"x {len(settings.gammas)} inclinations")
    progress(f"{len(settings.layouts)} layouts x 3 profiles {inclinations}; "
             f"{LOAD_MODEL_TEXT[settings.wheel_loads]}; friction {settings.friction:g} per wheel, "
             f"loads >= {settings.lift_off:g} N; min-torque {settings.scheme}, N = {settings.intervals}; "
             f"N0 {N0_SOURCES[params.n0_mode]}")
    drives = load_drives(args.drive) if args.drive else []
    comparison = run_comparison(params, settings, progress=progress, path=path)
    rows = drive_verdicts(comparison, drives) if drives else None
    written = write_report(comparison, out_dir, progress=progress, drives=rows)
    invalid = comparison.invalid
    common.report_written(progress, written, out_dir, clock,
                          f"; {len(invalid)} run(s) INVALID" if invalid else "")
    print(f"wheel loads: {settings.wheel_loads} ({LOAD_MODEL_TEXT[settings.wheel_loads]}); traction "
          f"limits: friction {settings.friction:g} per drive wheel, every load >= {settings.lift_off:g} N")
    print(comparison_table(comparison))
    print()
    print(traction_table(comparison))
    if rows:
        print()
        print(drives_table(rows))
    for run in invalid:
        print(f"INVALID: {run.layout.value}, {grade_label(run.gamma, grades)}, {run.profile}: "
              + "; ".join(run.reasons))
    return 1 if invalid else 0

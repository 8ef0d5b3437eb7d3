"""``twr-opt compare``: dragging vs propelling, the paper's motion against optimal profiles.

The README's main job (``studies.comparison``). For both layouts and
``gamma`` in {pi/24, 0}: the paper's case, the paper min-torque profile
(``T`` = the paper's duration) and the paper min-time profile (torque and
wheel-speed limits); a report with its figures and data goes to ``--out``
(all or nothing, ``output.report``), progress to stderr, the comparison
table to stdout. Exit code 1 if a solve failed (the report says which).
"""

from __future__ import annotations

import time

from ..ocp import SCHEME_NAMES
from ..output.records import N0_SOURCES
from ..output.report import write_report
from ..output.report_text import comparison_table
from ..paper.case import check_feasible
from ..studies.comparison import CompareSettings, run_comparison
from . import common

__all__ = ["register", "run"]

_DEFAULTS = CompareSettings()
_QUICK = CompareSettings.quick()
_HELP = "the main job: dragging vs propelling, the paper's motion against optimal profiles"
_DESCRIPTION = """\
For both layouts and gamma in {pi/24, 0}: the paper's case, the min-torque profile in the paper's
time and the min-time profile under torque and wheel-speed limits. Writes report.md with its figures
and the CSV/JSON behind every number into --out, prints the comparison table: peak and RMS torques,
peak |lambda|, peak wheel speed, energy, int (M1^2 + M2^2) dt and its saving over the paper's
motion, and the friction coefficient the no-slip assumption needs.
"""


def register(sub) -> None:
    parser = common.add_command(sub, "compare", run, help=_HELP, description=_DESCRIPTION)
    common.add_output_options(parser, "results/compare", figures=False)
    parser.add_argument("--intervals", default=None, metavar="N",
                        help=f"collocation intervals (>= 2, default {_DEFAULTS.intervals}; "
                             f"{_QUICK.intervals} with --quick)")
    parser.add_argument("--scheme", default=_DEFAULTS.scheme, metavar="SCHEME",
                        help=f"collocation scheme: {', '.join(SCHEME_NAMES)} (default {_DEFAULTS.scheme})")
    parser.add_argument("--samples", default=None, metavar="N",
                        help=f"points of the paper case's time grid (>= 3, default {_DEFAULTS.samples}; "
                             f"{_QUICK.samples} with --quick)")
    parser.add_argument("--torque-limit", default=str(_DEFAULTS.torque_limit), metavar="NM",
                        help=f"|M_i| limit of the min-time profile (N m, default {_DEFAULTS.torque_limit:g})")
    parser.add_argument("--wheel-speed-limit", default=str(_DEFAULTS.wheel_speed_limit), metavar="RAD_S",
                        help="|dalpha_i| limit of the min-time profile "
                             f"(rad/s, default {_DEFAULTS.wheel_speed_limit:g})")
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
        wheel_speed_limit=common.parse_number("--wheel-speed-limit", args.wheel_speed_limit, positive=True))


def run(args) -> int:
    clock = time.perf_counter()
    settings = _settings(args)
    out_dir, params, progress = common.prepare(args, "compare")
    check_feasible(params, settings.paper_settings())  # a bad setting: one error line, before any work
    progress(f"{len(settings.layouts)} layouts x {len(settings.gammas)} inclinations x 3 profiles; "
             f"{settings.scheme}, N = {settings.intervals}; N0 {N0_SOURCES[params.n0_mode]}")
    comparison = run_comparison(params, settings, progress=progress)
    written = write_report(comparison, out_dir, progress=progress)
    common.report_written(progress, written, out_dir, clock)
    print(comparison_table(comparison))
    for failed in comparison.failures:
        print(f"FAILED: {failed.layout.value}, gamma = {failed.gamma:.6g} rad, {failed.profile}: "
              f"{failed.status}: {failed.optimal.message}")
    return 1 if comparison.failures else 0

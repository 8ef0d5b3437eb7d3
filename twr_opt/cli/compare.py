"""``twr-opt compare``: dragging vs propelling, the paper's motion against optimal profiles.

The README's main job. For both layouts and ``gamma`` in {pi/24, 0}: the
paper's case, the paper min-torque profile (``T`` = the paper's duration) and
the paper min-time profile (torque and wheel-speed limits); a report with its
figures and data goes to ``--out`` (all or nothing), progress to stderr, the
comparison table to stdout. Exit code 1 if a solve failed (the report says which).
"""

from __future__ import annotations

import sys
import time

from ..ocp import SCHEME_NAMES
from ..output.paper_files import check_out_dir
from ..output.report import format_table, write_report
from ..paper.case import check_feasible
from ..studies.comparison import CompareSettings, run_comparison
from .common import add_params_option, load_params
from .common import parse_integer as _integer
from .common import parse_number as _number

__all__ = ["register", "run"]

_DEFAULTS = CompareSettings()
_QUICK = CompareSettings.quick()


def register(sub) -> None:
    parser = sub.add_parser(
        "compare", help="the main job: dragging vs propelling, the paper's motion against optimal profiles",
        description="For both layouts and gamma in {pi/24, 0}: the paper's case, the min-torque profile "
                    "in the paper's time and the min-time profile under torque and wheel-speed limits. "
                    "Writes report.md with its figures and the CSV/JSON behind every number into --out, "
                    "prints the comparison table: peak and RMS torques, peak |lambda|, peak wheel speed, "
                    "energy, int (M1^2 + M2^2) dt and its saving over the paper's motion, and the friction "
                    "coefficient the no-slip assumption needs.")
    parser.add_argument("--out", default="results/compare", metavar="DIR",
                        help="output directory (default results/compare)")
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
    add_params_option(parser)
    parser.set_defaults(run=run)


def _settings(args) -> CompareSettings:
    base = _QUICK if args.quick else _DEFAULTS
    values = {"scheme": args.scheme, "round_trip": base.round_trip,
              "intervals": base.intervals if args.intervals is None else _integer(args.intervals,
                                                                                  "--intervals", 2),
              "samples": base.samples if args.samples is None else _integer(args.samples, "--samples", 3)}
    for dest, flag in (("torque_limit", "--torque-limit"), ("wheel_speed_limit", "--wheel-speed-limit")):
        value = _number(getattr(args, dest), flag)
        if value <= 0:
            raise ValueError(f"{flag} must be positive, got {getattr(args, dest)!r}")
        values[dest] = value
    return CompareSettings(**values)


def run(args) -> int:
    clock = time.perf_counter()
    settings = _settings(args)
    out_dir = check_out_dir(args.out)
    params = load_params(args)
    check_feasible(params, settings.paper_settings())  # a bad setting: one error line, before any work

    def progress(message: str) -> None:
        print(f"twr-opt compare: {message}", file=sys.stderr, flush=True)

    progress(f"{len(settings.layouts)} layouts x {len(settings.gammas)} inclinations x 3 profiles; "
             f"{settings.scheme}, N = {settings.intervals}; N0 "
             f"{'derived' if params.n0_derived else 'from the table'}")
    comparison = run_comparison(params, settings, progress=progress)
    written = write_report(comparison, out_dir, progress=progress)
    progress(f"wrote {len(written)} files to {out_dir}/ ({time.perf_counter() - clock:.2f} s in all)")
    print(format_table(comparison))
    for run in comparison.failures:
        print(f"FAILED: {run.layout.value}, gamma = {run.gamma:.6g} rad, {run.profile}: {run.status}: "
              f"{run.optimal.message}")
    return 1 if comparison.failures else 0

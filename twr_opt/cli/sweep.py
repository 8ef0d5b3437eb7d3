"""``twr-opt sweep``: a grid of designs and conditions for one objective, on Dask.

Every option and every ``--vary`` is checked, and the output directory
examined, before a cluster starts or a problem is built: a fault is one line
on stderr and exit code 2. Dask is the optional ``sweep`` extra; without it
the command says how to install it (exit 2). Rows are written as points
finish; an interrupted sweep run again with the same options and ``--out``
solves only what is missing (``twr_opt.sweep.store``).
"""

from __future__ import annotations

import math
import sys

from ..ocp.collocation import DEFAULT_SCHEME, SCHEME_NAMES
from ..ocp.spec import OBJECTIVES
from ..sweep.points import SweepDefinition
from ..sweep.progress import format_duration
from ..sweep.runner import require_dask, run_sweep
from ..sweep.spec import parse_vary
from ..sweep.store import SweepStore
from .common import add_params_option, load_params, parse_integer, parse_layouts

__all__ = ["register", "run", "format_summary"]

# Read as text and converted in ``run``: a bad value is one line (module notes).
_NUMBERS = (
    ("duration", "--duration", "S", "T of min-torque (s, default the paper profile's duration)"),
    ("torque_limit", "--torque-limit", "NM",
     "|M1|, |M2| limit (N m; default 2 for the time objectives, none for min-torque)"),
    ("wheel_speed_limit", "--wheel-speed-limit", "RAD_S",
     "drive-wheel speed limit (rad/s; default 15 for the time objectives, none for min-torque)"),
    ("weight", "--weight", "W", "w of time-energy, T + w int (M1^2 + M2^2) dt (required for it)"),
    ("friction", "--friction", "MU", "no-slip limit |lambda| <= MU (N1 + N2) (default none)"),
    ("track_offset", "--track-offset", "M", "distance d from A to the tracked point H "
                                            "(m, > 0; default l5 of each design)"),
)


def register(sub) -> None:
    parser = sub.add_parser(
        "sweep", help="optimal profiles over a grid of designs and conditions, on Dask",
        description="Solve one objective over the full grid of the --vary specifications, for one or "
                    "both layouts, on Dask distributed: an embedded LocalCluster with one worker "
                    "process per core, or an existing cluster (--scheduler). Each worker builds a "
                    "problem once per layout and geometry and re-solves it warm. Writes points.csv "
                    "(one row per point, appended as points finish), sweep.json and heat maps into "
                    "--out; run again with the same options to resume.",
        epilog="--vary FIELD=START:STOP:COUNT (evenly spaced, ends included) or FIELD=V1,V2,...; FIELD "
               "is a robot parameter (l2, m4, ...) or gamma, duration (T), torque_limit, "
               "wheel_speed_limit, weight, friction, amplitude, period, lead_in, lead_out, "
               "track_offset. Several --vary make a full grid. Example: twr-opt sweep --objective "
               "min-torque --layout both --vary l2=0.0:0.14:15 --vary gamma=0,pi/24 --out DIR")
    parser.add_argument("--objective", required=True, metavar="|".join(OBJECTIVES),
                        help="what each point optimises")
    parser.add_argument("--layout", default="both", metavar="dragging|propelling|both",
                        help="layout(s) (default both)")
    parser.add_argument("--vary", action="append", required=True, metavar="SPEC",
                        help="a varied field and its values (see below); repeat for a grid")
    for dest, flag, metavar, text in _NUMBERS:
        parser.add_argument(flag, dest=dest, metavar=metavar, default=None, help=text)
    parser.add_argument("--intervals", default="100", metavar="N", help="collocation intervals (default 100)")
    parser.add_argument("--scheme", default=DEFAULT_SCHEME, metavar="NAME",
                        help=f"collocation scheme: {', '.join(SCHEME_NAMES)} (default {DEFAULT_SCHEME})")
    add_params_option(parser)
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="address of an existing Dask scheduler (default: an embedded LocalCluster)")
    parser.add_argument("--workers", default=None, metavar="N",
                        help="worker processes of the embedded cluster (default one per core)")
    parser.add_argument("--out", default="results/sweep", metavar="DIR",
                        help="output directory, resumed if it holds this sweep (default results/sweep)")
    parser.add_argument("--retry-failed", action="store_true",
                        help="on resume, solve the failed points again (by default only points whose "
                             "worker raised or was lost are retried)")
    parser.add_argument("--cold", action="store_true",
                        help="solve every point from the paper's profile (no warm starts)")
    parser.add_argument("--no-figures", action="store_true", help="write the data only")
    parser.set_defaults(run=run)


def _number(text: str, flag: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{flag} must be a number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{flag} must be a positive number, got {text!r}")
    return value


def _integer(text: str | None, flag: str, minimum: int) -> int | None:
    return None if text is None else parse_integer(text, flag, minimum)


def definition_from_args(args) -> SweepDefinition:
    """The sweep the options describe (ValueError on any fault)."""
    if args.objective not in OBJECTIVES:
        raise ValueError(f"--objective must be one of {', '.join(OBJECTIVES)}, got {args.objective!r}")
    layouts = parse_layouts(args.layout)
    specs = [parse_vary(text) for text in args.vary]
    fixed = {dest: _number(getattr(args, dest), flag) for dest, flag, _, _ in _NUMBERS
             if getattr(args, dest) is not None}
    intervals = _integer(args.intervals, "--intervals", 2)
    return SweepDefinition.create(args.objective, specs, layouts=layouts, params=load_params(args),
                                  scheme=args.scheme, intervals=intervals, **fixed)


def format_summary(outcome) -> str:
    """Per layout: points, failures, and the best point."""
    lines = []
    rows = outcome.rows
    for layout in dict.fromkeys(r["layout"] for r in rows):
        mine = [r for r in rows if r["layout"] == layout]
        good = [r for r in mine if r["success"]]
        line = f"{layout:<11} {len(good)}/{len(mine)} solved"
        if good:
            best = min(good, key=lambda r: r["objective"])
            line += f", best objective {best['objective']:.6g} at id {best['id']} (index {best['index']})"
        lines.append(line)
    failures = {}
    for r in rows:
        if not r["success"]:
            failures[r["status"]] = failures.get(r["status"], 0) + 1
    if failures:
        lines.append("failed: " + ", ".join(f"{n} x {s}" for s, n in sorted(failures.items())))
    return "\n".join(lines)


def run(args) -> int:
    require_dask()
    definition = definition_from_args(args)
    workers = _integer(args.workers, "--workers", 1)
    if args.scheduler is not None and workers is not None:
        raise ValueError("--workers applies to the embedded cluster; a --scheduler has its own workers")
    SweepStore(args.out, definition).check()  # another sweep there: one line, before any work

    def report(message: str) -> None:
        print(f"twr-opt sweep: {message}", file=sys.stderr, flush=True)

    report(f"{definition.objective}, {definition.size} point(s): "
           + " x ".join([f"{len(definition.layouts)} layout(s)"]
                        + [f"{len(s.values)} {s.field}" for s in definition.specs])
           + f", {definition.scheme} N = {definition.intervals}")
    outcome = run_sweep(definition, args.out, scheduler=args.scheduler, workers=workers,
                        warm=not args.cold, retry_failed=args.retry_failed,
                        figures=not args.no_figures, report=report)
    rate = "" if outcome.solved == 0 else f", {outcome.rate:.3g} points/s after start-up"
    report(f"{outcome.solved} point(s) solved in {format_duration(outcome.elapsed)}{rate}; "
           f"wrote {outcome.out_dir}/points.csv" + (f" and {len(outcome.figures)} figure(s)"
                                                     if outcome.figures else ""))
    print(format_summary(outcome))
    return 0

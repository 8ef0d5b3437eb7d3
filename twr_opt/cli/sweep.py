"""``twr-opt sweep``: a grid of designs and conditions for one objective, on Dask.

Every option and every ``--vary`` is checked, and the output directory
examined, before a cluster starts or a problem is built: a fault is one line
on stderr and exit code 2. Dask is the optional ``sweep`` extra; without it
the command says how to install it (exit 2). Rows are written as points
finish; an interrupted sweep run again with the same options and ``--out``
solves only what is missing (``twr_opt.sweep.store``).

By default each point is refined until its limits hold between the nodes, as
``optimize`` does (on one fixed grid a min-time point breaks them: invalid);
``--mesh fixed`` re-solves one problem per geometry warm, faster. The exit code
is 0 when every point is solved and valid, 1 when any failed or is invalid
(written all the same, with its reasons in points.csv).
"""

from __future__ import annotations

from ..drive.params import DriveParams
from ..ocp import DEFAULT_LIMITS, OBJECTIVES, SCHEME_NAMES
from ..ocp.spec import AUTO_SCHEMES
from ..path.geometry import paper_path
from ..sweep.points import SweepDefinition
from ..sweep.progress import format_duration, sweep_summary
from ..sweep.runner import require_dask, run_sweep
from ..sweep.spec import parse_vary
from ..sweep.store import SweepStore
from . import common
from .scenario import add_drive_options, add_route_option, add_wheel_loads_option, load_route

__all__ = ["register", "run", "definition_from_args"]

_TORQUE, _SPEED = DEFAULT_LIMITS["torque_limit"], DEFAULT_LIMITS["wheel_speed_limit"]
_NUMBERS = (
    ("duration", "--duration", "S", "T of min-torque (s, default the paper profile's duration)"),
    ("torque_limit", "--torque-limit", "NM",
     f"|M1|, |M2| limit (N m; default {_TORQUE:g} for the time objectives, none for min-torque)"),
    ("wheel_speed_limit", "--wheel-speed-limit", "RAD_S",
     f"drive-wheel speed limit (rad/s; default {_SPEED:g} for the time objectives, none for min-torque)"),
    ("weight", "--weight", "W", "w of time-energy, T + w int (M1^2 + M2^2) dt (T + w E_battery with a "
                                "drive; required for it)"),
    ("track_offset", "--track-offset", "M", "distance d from A to the tracked point H "
                                            "(m, > 0; default l5 of each design)"),
)


_HELP = "optimal profiles over a grid of designs and conditions, on Dask"
_DESCRIPTION = """\
Solve one objective over the full grid of the --vary specifications, for one or both layouts, on
Dask distributed: an embedded LocalCluster with one worker process per core, or an existing cluster
(--scheduler). Each point is refined until its limits hold between the nodes (--mesh fixed: each
worker builds a problem once per layout and geometry and re-solves it warm). Writes points.csv (one
row per point, appended as points finish, with its verdict: valid, reasons), sweep.json and heat
maps (failed and invalid points blank) into --out; run again with the same options to resume.
Ctrl-C stops it; the points being solved are not recorded, a resume solves them. Exit 0 when every
point is solved and valid, 1 when any failed or is invalid.
"""
_EPILOG = """\
--vary FIELD=START:STOP:COUNT (evenly spaced, ends included) or FIELD=V1,V2,...; FIELD is a robot
parameter (l2, m4, ...) or gamma, duration (T), torque_limit, wheel_speed_limit, weight, friction,
lift_off, amplitude, period, lead_in, lead_out, track_offset, gear_ratio (with --drive; or
--gear-ratio). Several --vary make a full grid. Example: twr-opt sweep --objective min-torque
--layout both --vary l2=0.0:0.14:15 --vary gamma=0,pi/24 --out DIR
"""


def register(sub) -> None:
    parser = common.add_command(sub, "sweep", run, help=_HELP, description=_DESCRIPTION, epilog=_EPILOG)
    parser.add_argument("--objective", required=True, metavar="|".join(OBJECTIVES),
                        help="what each point optimises (min-energy needs --drive)")
    parser.add_argument("--layout", default="both", metavar="dragging|propelling|both",
                        help="layout(s) (default both)")
    parser.add_argument("--vary", action="append", metavar="SPEC",
                        help="a varied field and its values (see below); repeat for a grid")
    common.add_text_options(parser, _NUMBERS)
    common.add_traction_options(parser)
    add_drive_options(parser, "every point within its envelope, the energy its battery's")
    parser.add_argument("--gear-ratio", dest="gear_ratio", metavar="START:STOP:COUNT", default=None,
                        help="vary the drive's gear ratio (as --vary gear_ratio=START:STOP:COUNT)")
    add_wheel_loads_option(parser, "dynamic")
    add_route_option(parser)
    parser.add_argument("--intervals", default="100", metavar="N", help="collocation intervals (default 100)")
    parser.add_argument("--mesh", default="refined", metavar="refined|fixed",
                        help="refined (default): each point refined from --intervals until its limits hold "
                             "between the nodes, cold; fixed: one grid per geometry, points re-solved warm "
                             "(faster; a point that breaks a limit between the nodes is invalid)")
    parser.add_argument("--scheme", default=None, metavar="NAME",
                        help=f"collocation scheme: {', '.join(SCHEME_NAMES)} (default: the objective's, as "
                        f"optimize's: {', '.join(f'{k} {v}' for k, v in AUTO_SCHEMES.items())})")
    common.add_params_option(parser)
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="address of an existing Dask scheduler (default: an embedded LocalCluster)")
    parser.add_argument("--workers", default=None, metavar="N",
                        help="worker processes of the embedded cluster (default one per core)")
    common.add_output_options(parser, "results/sweep", ", resumed if it holds this sweep", figures=False)
    parser.add_argument("--retry-failed", action="store_true",
                        help="on resume, solve the failed points again (by default only points whose "
                             "worker raised or was lost are retried)")
    parser.add_argument("--cold", action="store_true",
                        help="solve every point from the paper's profile (no warm starts)")
    parser.add_argument("--no-figures", action="store_true", help="write the data only")


def _gear_ratio_spec(text: str):
    parts = text.split(":")
    if len(parts) != 3:
        raise ValueError(f"--gear-ratio must be START:STOP:COUNT, got {text!r}")
    try:
        return parse_vary(f"gear_ratio={text}")
    except ValueError as exc:
        raise ValueError(str(exc).replace("--vary 'gear_ratio=", "--gear-ratio '")) from None


def definition_from_args(args) -> SweepDefinition:
    """The sweep the options describe (ValueError on any fault)."""
    if args.objective not in OBJECTIVES:
        raise ValueError(f"--objective must be one of {', '.join(OBJECTIVES)}, got {args.objective!r}")
    layouts = common.parse_layouts(args.layout)
    specs = [parse_vary(text) for text in args.vary or ()]
    if args.gear_ratio is not None:
        specs.append(_gear_ratio_spec(args.gear_ratio))
    if not specs:
        raise ValueError("a sweep needs at least one --vary (or --gear-ratio)")
    numbers = common.read_numbers(args, _NUMBERS)
    (friction, lift_off), no_default = common.read_traction(args)
    params = common.load_params(args)
    drive = DriveParams.from_toml(args.drive) if args.drive is not None else None
    route = None
    if args.route is not None or args.route_tolerance is not None:
        route = load_route(args.route, numbers.get("track_offset") or params.l5, paper_path(),
                           args.route_tolerance)
    return SweepDefinition.create(args.objective, specs, layouts=layouts, params=params,
                                  scheme=args.scheme,
                                  intervals=common.parse_integer("--intervals", args.intervals, minimum=2),
                                  wheel_loads=args.wheel_loads, route=route, drive=drive,
                                  rms_current=args.rms_current, no_default=no_default,
                                  mesh=args.mesh.strip().lower(),
                                  friction=friction, lift_off=lift_off, **numbers)


def run(args) -> int:
    require_dask()
    definition = definition_from_args(args)
    workers = None if args.workers is None else common.parse_integer("--workers", args.workers, minimum=1)
    if args.scheduler is not None and workers is not None:
        raise ValueError("--workers applies to the embedded cluster; a --scheduler has its own workers")
    SweepStore(args.out, definition).check()  # another sweep there: one line, before any work
    report = common.stderr_progress("sweep")
    report(f"{definition.objective}, {definition.size} point(s): "
           + " x ".join([f"{len(definition.layouts)} layout(s)"]
                        + [f"{len(s.values)} {s.field}" for s in definition.specs])
           + f", {definition.scheme or 'the objective’s scheme'} N = {definition.intervals} "
           f"({definition.mesh} mesh), "
           f"{definition.wheel_loads} wheel loads, "
           f"limits {', '.join(definition.problem_limits) or 'none'}")
    outcome = run_sweep(definition, args.out, scheduler=args.scheduler, workers=workers,
                        warm=not args.cold, retry_failed=args.retry_failed,
                        figures=not args.no_figures, report=report)
    rate = "" if outcome.solved == 0 else f", {outcome.rate:.3g} points/s after start-up"
    report(f"{outcome.solved} point(s) solved in {format_duration(outcome.elapsed)}{rate}; "
           f"wrote {outcome.out_dir}/points.csv" + (f" and {len(outcome.figures)} figure(s)"
                                                     if outcome.figures else ""))
    print(sweep_summary(outcome.rows, definition.mesh))
    untrusted = sum(not (r["success"] and r.get("valid")) for r in outcome.rows)
    if untrusted:
        report(f"{untrusted} of {len(outcome.rows)} point(s) failed or invalid "
               "(points.csv: success, valid, reasons)")
    return 1 if untrusted else 0

"""``twr-opt paper``: the paper's case, both layouts and inclinations (Noga §6, Figs. 8-15).

Every value is checked before anything is computed, everything is computed
before anything is written, and the writing is all or nothing
(``output.paper_files``): an invalid option or a failure leaves ``--out`` as it was.

``--wheel-loads paper`` (the default) reproduces the paper; ``dynamic`` takes
the loads from the dynamics. ``--route FILE`` runs the paper's motion phases
along the designer's route (a segment's own ``gamma`` applies there). Every
case gets a verdict (``paper.verdict``); the exit code is 1, after writing,
if any case is invalid.
"""

from __future__ import annotations

import time
from dataclasses import replace

from ..output.paper_files import write_results
from ..output.records import N0_SOURCES
from ..output.tables import paper_table
from ..paper.case import (
    LOAD_MODEL_TEXT,
    VERDICT_SAMPLES,
    PaperSettings,
    case_verdict,
    check_feasible,
    run_paper,
)
from ..path.grade_label import grade_label, route_grades
from . import common
from .scenario import add_route_option, add_wheel_loads_option, load_route

__all__ = ["register", "run", "route_gammas"]

_DEFAULTS = PaperSettings()
_NUMBERS = (
    *common.path_option_specs(_DEFAULTS),
    ("speed", "--speed", "M_S", f"steady speed of A (m/s, default {_DEFAULTS.speed:g})"),
    ("take_off", "--take-off", "S", f"take-off duration (s, default {_DEFAULTS.take_off:g})"),
    ("braking", "--braking", "S", f"braking duration (s, default {_DEFAULTS.braking:g})"),
)
_HELP = "the paper's case: inverse kinematics and dynamics along the sine path"
_DESCRIPTION = """\
Solve the paper's case (Noga, section 6): the tracked point H follows a tangent line, one period of
A0*sin(2*pi*x/L) and another line; take-off, steady motion and braking. Writes one CSV per layout
and inclination, summary.json and PNG figures (cf. the paper's Figs. 8-15) into --out, prints a
table of peaks, RMS torques, energies and round-trip errors, the verdict of every case (no wheel or
caster lifts off, the friction each drive wheel needs within 1.0 or a route segment's own, the round
trip within 1 mm) and whether the paper's claim about the propelling system holds. Exits with 1, after
writing, if any case is invalid.
"""


def register(sub) -> None:
    parser = common.add_command(sub, "paper", run, help=_HELP, description=_DESCRIPTION)
    common.add_case_options(parser)
    common.add_text_options(parser, _NUMBERS)
    parser.add_argument("--samples", default=str(_DEFAULTS.samples), metavar="N",
                        help=f"points of the uniform time grid of the outputs (>= 3, default "
                             f"{_DEFAULTS.samples}); the verdict judges at least {VERDICT_SAMPLES}, a "
                             "coarser grid being every k-th of them")
    parser.add_argument("--friction", default=None, metavar="MU",
                        help="the floor's friction coefficient the verdict judges each drive wheel against "
                             "where a route segment sets none of its own (default: the ceiling 1.0)")
    add_wheel_loads_option(parser, "paper")
    add_route_option(parser)
    common.add_params_option(parser)
    common.add_output_options(parser, "results/paper")


_PATH_FLAGS = {"amplitude": "--amplitude", "period": "--period", "lead_in": "--lead-in",
               "lead_out": "--lead-out"}


def _settings(args) -> PaperSettings:
    numbers = common.read_numbers(args, _NUMBERS)
    given = [flag for dest, flag in _PATH_FLAGS.items() if dest in numbers]
    if args.route is not None and given:
        raise ValueError(f"--route replaces the paper's path: {given[0]} does not apply to it")
    return PaperSettings(layouts=common.parse_layouts(args.layout),
                         gammas=common.parse_inclinations(args.gamma, _DEFAULTS.gammas),
                         samples=common.parse_integer("--samples", args.samples, minimum=3),
                         wheel_loads=args.wheel_loads, **numbers)


def route_gammas(path, gammas: tuple[float, ...], given: bool) -> tuple[float, ...]:
    """The inclinations to run along ``path``: ``gammas``, unless a route sets its own
    ``gamma`` on every segment; then one case, keyed by the first segment's (the outputs
    name the route's grades, ``path.grade_label``; ``--gamma`` given as well is a ValueError)."""
    grades = route_grades(path)
    if grades is None:
        return gammas
    if given:
        raise ValueError("--gamma does not apply: the route sets gamma on every segment")
    return grades[:1]


def run(args) -> int:
    clock = time.perf_counter()
    settings = _settings(args)
    friction = common.parse_number("--friction", args.friction, positive=True, required=False)
    out_dir, params, progress = common.prepare(args, "paper")
    path = load_route(args.route, settings.track_offset or params.l5, settings.path(), args.route_tolerance)
    settings = replace(settings, gammas=route_gammas(path, settings.gammas, args.gamma is not None))
    check_feasible(params, settings, path)  # a bad setting: one error line, before any progress
    gammas = settings.gammas
    inclinations = grade_label(gammas[0], route_grades(path), f"x {len(gammas)} inclination(s)")
    progress(f"{len(settings.layouts)} layout(s) {inclinations}, "
             f"{LOAD_MODEL_TEXT[settings.wheel_loads]}, N0 {N0_SOURCES[params.n0_mode]}")
    results = run_paper(params, settings, progress=progress, path=path)
    if friction is not None:
        results = replace(results, cases=tuple(replace(c, verdict=case_verdict(c, friction))
                                               for c in results.cases))
    written = write_results(results, out_dir, figures=not args.no_figures, progress=progress,
                            friction=friction)
    invalid = [c for c in results.cases if not c.valid]
    common.report_written(progress, written, out_dir, clock,
                          f"; {len(invalid)} case(s) INVALID" if invalid else "")
    print(f"wheel loads: {settings.wheel_loads} ({LOAD_MODEL_TEXT[settings.wheel_loads]})")
    print(paper_table(results))
    for c in results.cases:
        where = f"{c.layout.value}, {grade_label(c.gamma, c.route_grades)}"
        print(f"{where}: valid ({', '.join(c.verdict.checks)} checked)" if c.valid else
              f"{where}: INVALID: " + "; ".join(c.verdict.reasons))
    print(results.claim().line())
    return 1 if invalid else 0

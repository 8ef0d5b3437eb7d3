"""``twr-opt paper``: the paper's case, both layouts and inclinations (Noga §6, Figs. 8-15).

Every value is checked before anything is computed, everything is computed
before anything is written, and the writing is all or nothing
(``output.paper_files``): an invalid option or a failure leaves ``--out`` as it was.
"""

from __future__ import annotations

import time

from ..output.paper_files import write_results
from ..output.records import N0_SOURCES
from ..output.tables import paper_table
from ..paper.case import PaperSettings, check_feasible, run_paper
from . import common

__all__ = ["register", "run"]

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
table of peaks, RMS torques, energies and round-trip errors, and whether the paper's claim about the
propelling system holds.
"""


def register(sub) -> None:
    parser = common.add_command(sub, "paper", run, help=_HELP, description=_DESCRIPTION)
    common.add_case_options(parser)
    common.add_text_options(parser, _NUMBERS)
    parser.add_argument("--samples", default=str(_DEFAULTS.samples), metavar="N",
                        help=f"points of the uniform time grid (>= 3, default {_DEFAULTS.samples})")
    common.add_params_option(parser)
    common.add_output_options(parser, "results/paper")


def _settings(args) -> PaperSettings:
    return PaperSettings(layouts=common.parse_layouts(args.layout),
                         gammas=common.parse_inclinations(args.gamma, _DEFAULTS.gammas),
                         samples=common.parse_integer("--samples", args.samples, minimum=3),
                         **common.read_numbers(args, _NUMBERS))


def run(args) -> int:
    clock = time.perf_counter()
    settings = _settings(args)
    out_dir, params, progress = common.prepare(args, "paper")
    check_feasible(params, settings)  # a bad setting: one error line, before any progress
    progress(f"{len(settings.layouts)} layout(s) x {len(settings.gammas)} inclination(s), "
             f"N0 {N0_SOURCES[params.n0_mode]}")
    results = run_paper(params, settings, progress=progress)
    written = write_results(results, out_dir, figures=not args.no_figures, progress=progress)
    common.report_written(progress, written, out_dir, clock)
    print(paper_table(results))
    print(results.claim().line())
    return 0

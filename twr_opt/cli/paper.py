"""``twr-opt paper``: the paper's case, both layouts and inclinations (Noga §6, Figs. 8-15).

Every value is checked before anything is computed, everything is computed
before anything is written, and the writing is all or nothing
(``twr_opt.output.paper_files``): an invalid option or a failure leaves ``--out`` as it was.
"""

from __future__ import annotations

import sys
import time

from ..output.paper_files import check_out_dir, write_results
from ..paper.case import PaperResults, PaperSettings, check_feasible, run_paper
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

__all__ = ["register", "run", "parse_angle", "format_table"]

_DEFAULTS = PaperSettings()
# Values are read as text and converted in ``run``, so that a bad value is one
# line on stderr (argparse's own errors print the usage as well).
_NUMBERS = (
    *path_option_specs(_DEFAULTS),
    ("speed", "--speed", "M_S", f"steady speed of A (m/s, default {_DEFAULTS.speed:g})"),
    ("take_off", "--take-off", "S", f"take-off duration (s, default {_DEFAULTS.take_off:g})"),
    ("braking", "--braking", "S", f"braking duration (s, default {_DEFAULTS.braking:g})"),
)
_NON_NEGATIVE = NON_NEGATIVE_PATH_OPTIONS


def register(sub) -> None:
    parser = sub.add_parser(
        "paper", help="the paper's case: inverse kinematics and dynamics along the sine path",
        description="Solve the paper's case (Noga, section 6): the tracked point H follows a tangent "
                    "line, one period of A0*sin(2*pi*x/L) and another line; take-off, steady motion "
                    "and braking. Writes one CSV per layout and inclination, summary.json and PNG "
                    "figures (cf. the paper's Figs. 8-15) into --out, prints a table of peaks, RMS "
                    "torques, energies and round-trip errors, and whether the paper's claim about "
                    "the propelling system holds.")
    parser.add_argument("--layout", default="both", metavar="dragging|propelling|both",
                        help="layout(s) to solve (default both)")
    parser.add_argument("--gamma", nargs="+", metavar="RAD", default=None,
                        help="inclination(s) of the motion plane in rad; 'pi/24' is accepted, "
                             "a negative one as --gamma=-pi/24 (default pi/24 and 0)")
    for dest, flag, metavar, text in _NUMBERS:
        parser.add_argument(flag, dest=dest, metavar=metavar, default=None, help=text)
    parser.add_argument("--samples", default=str(_DEFAULTS.samples), metavar="N",
                        help=f"points of the uniform time grid (>= 3, default {_DEFAULTS.samples})")
    add_params_option(parser)
    parser.add_argument("--out", default="results/paper", metavar="DIR",
                        help="output directory (default results/paper)")
    parser.add_argument("--no-figures", action="store_true", help="write the data only")
    parser.set_defaults(run=run)


def _settings(args) -> PaperSettings:
    layouts = parse_layouts(args.layout)
    values = {}
    for dest, flag, _, _ in _NUMBERS:
        text = getattr(args, dest)
        if text is None:
            continue
        value = parse_number(text, flag)
        if dest in _NON_NEGATIVE and value < 0:
            raise ValueError(f"{flag} must be >= 0, got {text!r}")
        if dest not in _NON_NEGATIVE and value <= 0:
            raise ValueError(f"{flag} must be positive, got {text!r}")
        values[dest] = value
    samples = parse_integer(args.samples, "--samples", 3)
    gammas = _DEFAULTS.gammas if args.gamma is None else tuple(parse_angle(g) for g in args.gamma)
    if len(set(gammas)) != len(gammas):
        raise ValueError(f"--gamma lists an inclination twice: {' '.join(args.gamma)}")
    return PaperSettings(layouts=layouts, gammas=gammas, samples=samples, **values)


def format_table(results: PaperResults) -> str:
    """The summary figures of every case, one row each."""
    head = (f"{'layout':<11} {'gamma[rad]':>10} {'T[s]':>7} {'|M1|max':>8} {'|M2|max':>8} "
            f"{'|lam1|max':>9} {'|lam2|max':>9} {'M1rms':>7} {'M2rms':>7} {'energy':>8} {'round trip':>10}")
    units = (f"{'':<11} {'':>10} {'':>7} {'[N m]':>8} {'[N m]':>8} {'[N]':>9} {'[N]':>9} "
             f"{'[N m]':>7} {'[N m]':>7} {'[J]':>8} {'[m]':>10}")
    lines = [head, units]
    for c in results.cases:
        pk, rms = c.peaks, c.rms
        rt = "-" if c.round_trip_error is None else f"{c.round_trip_error:.3e}"
        lines.append(f"{c.layout.value:<11} {c.gamma:>10.6g} {c.duration:>7.3f} {pk['M1']:>8.4f} "
                     f"{pk['M2']:>8.4f} {pk['lam1']:>9.4f} {pk['lam2']:>9.4f} {rms['M1']:>7.4f} "
                     f"{rms['M2']:>7.4f} {c.energy:>8.3f} {rt:>10}")
    return "\n".join(lines)


def run(args) -> int:
    clock = time.perf_counter()
    settings = _settings(args)
    out_dir = check_out_dir(args.out)
    params = load_params(args)
    check_feasible(params, settings)  # a bad setting: one error line, before any progress

    def progress(message: str) -> None:
        print(f"twr-opt paper: {message}", file=sys.stderr, flush=True)

    progress(f"{len(settings.layouts)} layout(s) x {len(settings.gammas)} inclination(s), "
             f"N0 {'derived' if params.n0_derived else 'from the table'}")
    results = run_paper(params, settings, progress=progress)
    written = write_results(results, out_dir, figures=not args.no_figures, progress=progress)
    progress(f"wrote {len(written)} files to {out_dir}/ ({time.perf_counter() - clock:.2f} s in all)")
    print(format_table(results))
    print(results.claim().line())
    return 0

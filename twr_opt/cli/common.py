"""What several sub-commands share: how a command is added, its options read, its progress shown.

Numbers are read as text and converted in ``run`` (``read_numbers``,
``parse_inclinations``, ``twr_opt.util.checks``), so that a bad value is one
line on stderr: argparse's own errors print the usage as well.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

from ..model.layout import Layout
from ..model.params import RobotParams
from ..ocp.spec import DEFAULT_TRACTION
from ..output.atomic import check_out_dir
from ..paper.case import NON_NEGATIVE_FIELDS, check_inclination
from ..util.checks import parse_angle, parse_integer, parse_number

__all__ = ["add_command", "add_params_option", "add_case_options", "add_output_options", "load_params",
           "parse_layouts", "parse_inclinations", "parse_integer", "parse_number", "add_text_options",
           "read_numbers", "path_option_specs", "stderr_progress", "prepare", "report_written",
           "add_traction_options", "read_traction"]

#: (dest, flag, metavar, help) of a number option read as text.
OptionSpec = tuple[str, str, str, str]


def add_command(sub, name: str, run: Callable, **parser_kwargs) -> argparse.ArgumentParser:
    """The parser of sub-command ``name`` (``help``, ``description``, ``epilog`` as for
    argparse), run by ``run(args)``."""
    parser = sub.add_parser(name, **parser_kwargs)
    parser.set_defaults(run=run)
    return parser


def path_option_specs(defaults) -> tuple[OptionSpec, ...]:
    """The tracked-point and path options, with the defaults of ``defaults`` (a PaperSettings)."""
    return (
        ("track_offset", "--track-offset", "M", "distance d from A to the tracked point H (m, > 0; "
                                                "default l5 of the parameters)"),
        ("amplitude", "--amplitude", "M", f"sine amplitude A0 (m, default {defaults.amplitude:g})"),
        ("period", "--period", "M", f"sine period L (m, default {defaults.period:g})"),
        ("lead_in", "--lead-in", "M", f"line before the sine (m, >= 0, default {defaults.lead_in:g})"),
        ("lead_out", "--lead-out", "M", f"line after the sine (m, >= 0, default {defaults.lead_out:g})"),
    )


def add_text_options(parser: argparse.ArgumentParser, specs: tuple[OptionSpec, ...]) -> None:
    """One option per spec, read as text (default None: not given)."""
    for dest, flag, metavar, text in specs:
        parser.add_argument(flag, dest=dest, metavar=metavar, default=None, help=text)


def read_numbers(args: argparse.Namespace, specs: tuple[OptionSpec, ...]) -> dict[str, float]:
    """``{dest: number}`` of the options of ``specs`` that were given: positive,
    or ``>= 0`` for ``NON_NEGATIVE_FIELDS`` (ValueError naming the flag)."""
    values = {}
    for dest, flag, _, _ in specs:
        text = getattr(args, dest)
        if text is not None:
            values[dest] = parse_number(flag, text, positive=dest not in NON_NEGATIVE_FIELDS,
                                        non_negative=dest in NON_NEGATIVE_FIELDS)
    return values


def parse_inclinations(texts: list[str] | None, default: tuple[float, ...],
                       flag: str = "--gamma") -> tuple[float, ...]:
    """Inclinations (rad) given as numbers or ``[k*]pi[/n]`` (``pi/24``), each once;
    ``default`` when none were given."""
    if texts is None:
        return default
    gammas = tuple(check_inclination(flag, parse_angle(flag, text)) for text in texts)
    if len(set(gammas)) != len(gammas):
        raise ValueError(f"{flag} lists an inclination twice: {' '.join(texts)}")
    return gammas


def parse_layouts(text: str) -> tuple[Layout, ...]:
    """``dragging``, ``propelling`` or ``both``."""
    choice = text.strip().lower()
    if choice == "both":
        return tuple(Layout)
    if choice in {x.value for x in Layout}:
        return (Layout(choice),)
    raise ValueError(f"--layout must be dragging, propelling or both, got {text!r}")


def add_case_options(parser: argparse.ArgumentParser) -> None:
    """``--layout`` and ``--gamma``: which layouts at which inclinations."""
    parser.add_argument("--layout", default="both", metavar="dragging|propelling|both",
                        help="layout(s) to solve (default both)")
    parser.add_argument("--gamma", nargs="+", action="extend", metavar="RAD", default=None,
                        help="inclination(s) of the motion plane in rad; 'pi/24' is accepted, "
                             "a negative one as --gamma=-pi/24, and the option repeated "
                             "(default pi/24 and 0)")


def add_output_options(parser: argparse.ArgumentParser, default: str, note: str = "",
                       figures: bool = True) -> None:
    """``--out DIR`` (``note`` added to its help) and, with ``figures``, ``--no-figures``."""
    parser.add_argument("--out", default=default, metavar="DIR",
                        help=f"output directory{note} (default {default})")
    if figures:
        parser.add_argument("--no-figures", action="store_true", help="write the data only")


def add_traction_options(parser: argparse.ArgumentParser) -> None:
    """``--friction MU|none`` and ``--lift-off N|none``: the per-wheel friction and
    no-lift-off limits (defaults ``ocp.spec.DEFAULT_TRACTION`` for all objectives but
    min-torque; ``none`` drops the limit)."""
    mu, lift = DEFAULT_TRACTION["friction"], DEFAULT_TRACTION["lift_off"]
    parser.add_argument("--friction", metavar="MU|none", default=None,
                        help=f"each drive wheel within friction MU: mu1, mu2 <= MU (default {mu:g}, none "
                             "for min-torque; 'none': no limit)")
    parser.add_argument("--lift-off", dest="lift_off", metavar="N|none", default=None,
                        help=f"no-lift-off margin: N1, N2, N3 >= N newtons (>= 0; default {lift:g}, none "
                             "for min-torque; 'none': no limit)")


def read_traction(args: argparse.Namespace) -> tuple[tuple[float | None, float | None], tuple[str, ...]]:
    """``((friction, lift_off), dropped)``: the numbers given (None where not), and the
    limits ``none`` asked to leave out (``"friction"``, ``"lift_off"``)."""
    values, dropped = [], []
    for name, flag, non_negative in (("friction", "--friction", False), ("lift_off", "--lift-off", True)):
        text = getattr(args, name)
        if text is not None and text.strip().lower() == "none":
            values.append(None)
            dropped.append(name)
        else:
            values.append(parse_number(flag, text, positive=not non_negative, non_negative=non_negative,
                                       required=False))
    return (values[0], values[1]), tuple(dropped)


def add_params_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--params FILE.toml`` (overrides on the paper's table)."""
    parser.add_argument("--params", metavar="FILE.toml",
                        help="TOML file of parameter overrides on the paper's table "
                             "(keys as in the table, optional n0 = 'table'|'derived')")


def load_params(args: argparse.Namespace) -> RobotParams:
    """The parameters of ``--params`` (the paper's table without it). A file that pins
    ``N0`` while its masses differ from the table's gets one warning line on stderr
    (``RobotParams.n0_stale``): the paper's load model then keeps a load that no
    longer matches the masses."""
    params = RobotParams.from_toml(args.params) if getattr(args, "params", None) else RobotParams.paper()
    if params.n0_stale:
        command = getattr(args, "command", None) or "twr-opt"
        print(f"twr-opt {command}: warning: N0 = {params.N0:g} N is pinned while the masses "
              f"(m1, m2, m4 = {params.m1:g}, {params.m2:g}, {params.m4:g} kg) differ from the table's: "
              "the paper's wheel loads (--wheel-loads paper) keep it as given; drop N0 from "
              f"{args.params} to let it follow the masses", file=sys.stderr, flush=True)
    return params


def prepare(args: argparse.Namespace, command: str) -> tuple[Path, RobotParams, Callable[[str], None]]:
    """What every writing command checks and loads before it computes: the output
    directory (a directory or nothing yet), the parameters, and its progress callback."""
    return check_out_dir(args.out), load_params(args), stderr_progress(command)


def report_written(progress: Callable[[str], None], written: list, out_dir: Path, clock: float,
                   note: str = "") -> None:
    """``wrote N files to DIR/ (x s in all)``, ``clock`` being the ``time.perf_counter()`` of the start."""
    progress(f"wrote {len(written)} files to {out_dir}/ ({time.perf_counter() - clock:.2f} s in all){note}")


def stderr_progress(command: str) -> Callable[[str], None]:
    """A progress callback printing ``twr-opt COMMAND: message`` lines on stderr."""
    def progress(message: str) -> None:
        print(f"twr-opt {command}: {message}", file=sys.stderr, flush=True)

    return progress

"""Options shared by several sub-commands."""

from __future__ import annotations

import argparse
import math
import re

from ..model.layout import Layout
from ..model.params import RobotParams

__all__ = ["add_params_option", "load_params", "parse_layouts", "parse_number", "parse_angle",
           "parse_integer", "path_option_specs", "NON_NEGATIVE_PATH_OPTIONS"]

NON_NEGATIVE_PATH_OPTIONS = {"lead_in", "lead_out"}
_ANGLE = re.compile(r"^\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)?)\s*\*?\s*pi\s*(?:/\s*(\d+(?:\.\d*)?|\.\d+))?\s*$")


def path_option_specs(defaults) -> tuple[tuple[str, str, str, str], ...]:
    """(dest, flag, metavar, help) of the tracked-point and path options, with
    the defaults of ``defaults`` (a PaperSettings)."""
    return (
        ("track_offset", "--track-offset", "M", "distance d from A to the tracked point H (m, > 0; "
                                                "default l5 of the parameters)"),
        ("amplitude", "--amplitude", "M", f"sine amplitude A0 (m, default {defaults.amplitude:g})"),
        ("period", "--period", "M", f"sine period L (m, default {defaults.period:g})"),
        ("lead_in", "--lead-in", "M", f"line before the sine (m, >= 0, default {defaults.lead_in:g})"),
        ("lead_out", "--lead-out", "M", f"line after the sine (m, >= 0, default {defaults.lead_out:g})"),
    )


def parse_number(text: str, flag: str) -> float:
    """A finite number given as text (ValueError naming the option otherwise)."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{flag} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{flag} must be finite, got {text!r}")
    return value


def parse_integer(text: str, flag: str, minimum: int) -> int:
    """An integer of at least ``minimum`` given as text."""
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"{flag} must be an integer, got {text!r}") from None
    if value < minimum:
        raise ValueError(f"{flag} must be at least {minimum}, got {value}")
    return value


def parse_angle(text: str, flag: str = "--gamma") -> float:
    """An angle in rad: a number, or ``[k*]pi[/n]`` such as ``pi/24``."""
    match = _ANGLE.match(text)
    if match:
        factor = match.group(1)
        factor = 1.0 if factor in ("", "+") else -1.0 if factor == "-" else float(factor)
        divisor = float(match.group(2)) if match.group(2) else 1.0
        if divisor == 0:
            raise ValueError(f"{flag} divides by zero: {text!r}")
        value = factor * math.pi / divisor
    else:
        value = parse_number(text, flag)
    if not abs(value) < math.pi / 2:
        raise ValueError(f"{flag} must lie in (-pi/2, pi/2) rad, got {text!r}")
    return value


def parse_layouts(text: str) -> tuple[Layout, ...]:
    """``dragging``, ``propelling`` or ``both``."""
    choice = text.strip().lower()
    if choice == "both":
        return tuple(Layout)
    if choice in {x.value for x in Layout}:
        return (Layout(choice),)
    raise ValueError(f"--layout must be dragging, propelling or both, got {text!r}")


def add_params_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", metavar="FILE.toml",
                        help="TOML file of parameter overrides on the paper's table "
                             "(keys as in the table, optional n0 = 'table'|'derived')")


def load_params(args: argparse.Namespace) -> RobotParams:
    return RobotParams.from_toml(args.params) if args.params else RobotParams.paper()

"""What every computing command offers the same way: ``--route FILE`` (the designer's route instead of
the paper's path) and ``--wheel-loads`` (the load model)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..model.loads import LOAD_MODELS
from ..path.geometry import Path as RobotPath
from ..path.route import Route
from .common import parse_number

__all__ = ["add_route_option", "load_route", "add_wheel_loads_option", "add_drive_options"]


def add_route_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--route FILE`` (TOML route file, or CSV of waypoints with columns x,y in m)."""
    parser.add_argument("--route", metavar="FILE", default=None,
                        help="the route of the tracked point H: a route file (.toml, see "
                             "examples/routes/) or a planner's CSV of waypoints (columns x,y in m; "
                             "optionally theta, the path's heading there in rad, the first and last "
                             "clamping the ends' headings, and kappa, not used), smoothed to a G2 path "
                             "within --route-tolerance of the straight lines between them, refused "
                             "where it cannot; default the paper's path")
    parser.add_argument("--route-tolerance", metavar="M", default=None,
                        help="how far the path fitted to a CSV of waypoints may run from the straight "
                             "lines between them (m, at least 0.001, default 0.01); a route file sets "
                             "its own (tolerance = ...)")


def load_route(text: str | None, track_offset: float, default: RobotPath,
               tolerance: str | None = None) -> RobotPath:
    """The route named by ``--route`` (checked trackable with H at ``track_offset`` m
    ahead of the axle), or ``default`` when none was given; ``tolerance`` the text of
    ``--route-tolerance`` (a CSV of waypoints only). Bad files are a ``ValueError`` naming
    the file, the segment and the field."""
    if text is None:
        if tolerance is not None:
            raise ValueError("--route-tolerance applies to a --route CSV of waypoints")
        return default
    path = Path(text)
    if not path.is_file():
        raise ValueError(f"--route: no such file: {text}")
    if path.suffix.lower() == ".csv":
        fit = {} if tolerance is None else {"tolerance": parse_number("--route-tolerance", tolerance,
                                                                      positive=True)}
        return Route.from_csv(path, track_offset=track_offset, **fit)
    if tolerance is not None:
        raise ValueError(f"--route-tolerance applies to a CSV of waypoints; the route file {text} "
                         "sets its own (tolerance = ... in [route])")
    if path.suffix.lower() == ".toml":
        return Route.from_toml(path, track_offset=track_offset)
    raise ValueError(f"--route: {text}: expected a .toml route file or a .csv of waypoints")


def add_wheel_loads_option(parser: argparse.ArgumentParser, default: str) -> None:
    """Add ``--wheel-loads dynamic|paper`` with the command's ``default``."""
    parser.add_argument("--wheel-loads", dest="wheel_loads", default=default, metavar="|".join(LOAD_MODELS),
                        help="wheel loads: 'dynamic' from the robot's dynamics (masses where they are, "
                             "the caster at its contact, load transfer), or 'paper', eqs. (18)/(24) as "
                             f"printed (default {default})")


def add_drive_options(parser: argparse.ArgumentParser, what: str) -> None:
    """``--drive FILE`` (``what`` says what the drive does to the command's motions) and
    ``--rms-current``."""
    parser.add_argument("--drive", metavar="FILE", default=None,
                        help=f"a drive file (.toml, [drive] table, see examples/drives/): {what}")
    parser.add_argument("--rms-current", dest="rms_current", action="store_true",
                        help="also hold each motor's RMS current to the drive's continuous rating")

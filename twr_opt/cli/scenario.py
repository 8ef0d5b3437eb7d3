"""What every computing command offers the same way: ``--route FILE`` (the designer's route instead of
the paper's path) and ``--wheel-loads`` (the load model)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..model.loads import LOAD_MODELS
from ..path.geometry import Path as RobotPath
from ..path.route import Route

__all__ = ["add_route_option", "load_route", "add_wheel_loads_option", "add_drive_options"]


def add_route_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--route FILE`` (TOML route file, or CSV of waypoints with columns x,y in m)."""
    parser.add_argument("--route", metavar="FILE", default=None,
                        help="the route of the tracked point H: a route file (.toml, see "
                             "examples/routes/) or a planner's CSV of waypoints (columns x,y in m, "
                             "smoothed to a G2 path within 1 cm of the straight lines between them, "
                             "refused where it cannot); default the paper's path")


def load_route(text: str | None, track_offset: float, default: RobotPath) -> RobotPath:
    """The route named by ``--route`` (checked trackable with H at ``track_offset`` m
    ahead of the axle), or ``default`` when none was given. Bad files are a
    ``ValueError`` naming the file, the segment and the field."""
    if text is None:
        return default
    path = Path(text)
    if not path.is_file():
        raise ValueError(f"--route: no such file: {text}")
    if path.suffix.lower() == ".csv":
        return Route.from_csv(path, track_offset=track_offset)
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

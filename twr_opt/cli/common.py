"""Options shared by several sub-commands."""

from __future__ import annotations

import argparse

from ..params import RobotParams

__all__ = ["add_params_option", "load_params"]


def add_params_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", metavar="FILE.toml",
                        help="TOML file of parameter overrides on the paper's table "
                             "(keys as in the table, optional n0 = 'table'|'derived')")


def load_params(args: argparse.Namespace) -> RobotParams:
    return RobotParams.from_toml(args.params) if args.params else RobotParams.paper()

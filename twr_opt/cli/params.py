"""``twr-opt params``: the parameter table with units and derived quantities."""

from __future__ import annotations

from ..output.tables import params_table
from . import common

__all__ = ["register", "run"]


def register(sub) -> None:
    parser = common.add_command(sub, "params", run, help="print the robot parameters",
                                description="Print the parameter table with units and derived quantities.")
    common.add_params_option(parser)


def run(args) -> int:
    print(params_table(common.load_params(args)))
    return 0

"""``twr-opt params``: the parameter table with units and derived quantities."""

from __future__ import annotations

from ..model.params import PARAM_NAMES, RobotParams
from .common import add_params_option, load_params


def register(sub) -> None:
    parser = sub.add_parser("params", help="print the robot parameters",
                            description="Print the parameter table with units and derived quantities.")
    add_params_option(parser)
    parser.set_defaults(run=run)


def format_table(p: RobotParams) -> str:
    lines = [f"{'name':<6} {'value':>12}  {'unit':<8} meaning"]
    for name in PARAM_NAMES:
        lines.append(f"{name:<6} {getattr(p, name):>12.6g}  {p.unit(name):<8} {p.doc(name)}")
    n0_mode = "derived from masses and g" if p.n0_derived else "the paper's table (made with g = 10)"
    lines += [
        "",
        "derived:",
        f"  total mass m1 + m2 + m4      {p.mass:.6g} kg",
        f"  h1 = l1 / r                  {p.h1:.6g}",
        f"  static wheel load N0(1-l2/l) {p.static_wheel_load:.6g} N",
        f"  N0 source                    {n0_mode}",
    ]
    return "\n".join(lines)


def run(args) -> int:
    print(format_table(load_params(args)))
    return 0

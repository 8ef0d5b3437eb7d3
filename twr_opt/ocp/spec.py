"""What each objective needs and which limits exist: one vocabulary for the problem,
the command line and the sweeps.

A limit is named the same everywhere: the keyword of
``VelocityProfileProblem.solve``, the sweep field and, with dashes, the
command-line flag (``torque_limit``, ``--torque-limit``). An objective says
whether it takes a duration or a weight and which limits it cannot do
without; the time objectives need a torque and a wheel-speed limit (without
them the fastest motion is unbounded) or a drive, whose voltage and peak
current bound both; callers that offer defaults for the boxes take
``DEFAULT_LIMITS``, the paper min-time instance. ``drive`` and
``current_rms`` take their numbers from a ``DriveParams`` (``twr_opt.drive``),
not from a value of their own.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from ..model.params import RobotParams
from ..util.checks import check_number

__all__ = ["Objective", "Limit", "OBJECTIVES", "OBJECTIVE_SPECS", "LIMITS", "DEFAULT_LIMITS", "DRIVE_LIMITS",
           "DEFAULT_TRACTION", "objective_spec", "problem_limits", "solve_values", "with_default_limits",
           "check_case", "AUTO_SCHEMES", "auto_scheme", "battery_in_objective"]


@dataclass(frozen=True)
class Limit:
    """A limit on the motion: its name, unit and what it bounds."""

    name: str
    unit: str
    bounds: str


@dataclass(frozen=True)
class Objective:
    """An objective: its formula and what a solve of it must be given.

    ``fixed_duration``: the duration ``T`` (s) is given, not found;
    ``weighted``: a weight ``w`` (1/(N^2 m^2)) is given;
    ``required_limits``: limits the problem cannot do without (a drive
    stands in for the torque and wheel-speed boxes);
    ``battery``: the energy in the objective is the battery's (needs a drive).
    """

    name: str
    formula: str
    fixed_duration: bool
    weighted: bool
    required_limits: tuple[str, ...]
    battery: bool = False


#: The limits a problem may have, by the name used everywhere (solve keyword, sweep field, CLI flag).
LIMITS: dict[str, Limit] = {
    "torque_limit": Limit("torque_limit", "N m", "|M1|, |M2| <= torque_limit"),
    "wheel_speed_limit": Limit("wheel_speed_limit", "rad/s", "|dalpha1|, |dalpha2| <= wheel_speed_limit"),
    "friction": Limit("friction", "-", "mu1, mu2 <= friction: each drive wheel rolls without slipping"),
    "lift_off": Limit("lift_off", "N", "N1, N2, N3 >= lift_off: no wheel or caster lifts off (margin >= 0)"),
    "drive": Limit("drive", "-", "|V_i| <= voltage and |I_i| <= current_peak of the drive"),
    "current_rms": Limit("current_rms", "A", "RMS of I_i over the run <= current_continuous of the drive"),
}
# Limits whose numbers come from the drive, not from a value of their own.
DRIVE_LIMITS = ("drive", "current_rms")
# The paper min-time instance: what the time objectives use unless told otherwise.
DEFAULT_LIMITS: dict[str, float] = {"torque_limit": 2.0, "wheel_speed_limit": 15.0}
#: What the main job (``twr-opt compare``) holds its fast motions to unless told otherwise, so that
#: the model's assumptions hold: each drive wheel within friction 0.8 (rubber on dry concrete,
#: the lower end of 0.8-1.0), and every wheel and the caster loaded by at least 1 N (about 3 % of
#: the caster's static load on the paper's robot).
DEFAULT_TRACTION: dict[str, float] = {"friction": 0.8, "lift_off": 1.0}

_TIMED = ("torque_limit", "wheel_speed_limit")
OBJECTIVE_SPECS: dict[str, Objective] = {
    "min-torque": Objective("min-torque", "int (M1^2 + M2^2) dt at a given T", True, False, ()),
    "min-time": Objective("min-time", "T", False, False, _TIMED),
    "time-energy": Objective("time-energy", "T + w int (M1^2 + M2^2) dt (with a drive: T + w E_battery)",
                             False, True, _TIMED),
    "min-energy": Objective("min-energy", "battery energy int P_battery dt at a given T", True, False,
                            ("drive",), battery=True),
}
#: The objectives' names: min-torque, min-time, time-energy, min-energy.
OBJECTIVES = tuple(OBJECTIVE_SPECS)


#: The collocation scheme of the NLP where the caller names none. Min-torque: trapezoidal (its
#: points are the nodes, where the model is exact; within 1e-4 of the converged objective at
#: N = 200). Min-time and time-energy: radau-3 (the trapezoidal rule lets the torques zig-zag
#: between bang-bang arcs and the wheel speed bulge between the nodes). Min-energy:
#: hermite-simpson (the trapezoidal rule lets the battery power zig-zag between the nodes, its
#: quadrature missing the exact energy by 10 % at N = 100; Hermite-Simpson and radau-3 by 0.13 %,
#: the smoothing of max(P, 0)).
AUTO_SCHEMES = {"min-torque": "trapezoidal", "min-time": "radau-3", "time-energy": "radau-3",
                "min-energy": "hermite-simpson"}


def battery_in_objective(objective: Objective, limits: Iterable[str]) -> bool:
    """The battery energy is (part of) what ``objective`` minimises: min-energy, and
    time-energy with a drive (its energy is then the battery's)."""
    return objective.battery or (objective.weighted and "drive" in limits)


def effort_in_objective(objective: Objective, limits: Iterable[str]) -> bool:
    """``int (M1^2 + M2^2) dt`` is (part of) what ``objective`` minimises: min-torque, and
    time-energy without a drive."""
    return objective.name == "min-torque" or (objective.weighted and "drive" not in limits)


def auto_scheme(objective: str, scheme: str | None) -> str:
    """``scheme`` where one is given, else the objective's ``AUTO_SCHEMES``."""
    return AUTO_SCHEMES[objective_spec(objective).name] if scheme is None else scheme


def objective_spec(name: str) -> Objective:
    """The objective called ``name``, or a ``ValueError`` listing the choices."""
    if name not in OBJECTIVE_SPECS:
        raise ValueError(f"unknown objective {name!r}: choose one of {', '.join(OBJECTIVES)}")
    return OBJECTIVE_SPECS[name]


def problem_limits(objective: Objective, limits: Iterable[str] | None = None) -> tuple[str, ...]:
    """The limits a problem is built with: ``limits`` (names of ``LIMITS``), by
    default those the objective requires; a required one missing is refused."""
    if isinstance(limits, str):  # iterated, it would be its letters
        raise ValueError(f"limits must be a list of names, e.g. [{limits!r}], got the string {limits!r}")
    names = objective.required_limits if limits is None else tuple(dict.fromkeys(limits))
    for name in names:
        if name not in LIMITS:
            raise ValueError(f"unknown limit {name!r}: choose from {', '.join(LIMITS)}")
    if "current_rms" in names and "drive" not in names:
        names = ("drive", *names)  # the RMS rating is the drive's
    required = objective.required_limits
    if "drive" in names and set(required) <= set(_TIMED):
        required = ()  # the drive's voltage and current bound the torque and the speed
    missing = [n for n in required if n not in names]
    if missing:
        raise ValueError(f"{objective.name} needs {' and '.join(n.replace('_', ' ') for n in missing)}")
    return tuple(n for n in LIMITS if n in names)


def solve_values(objective: Objective, limits: tuple[str, ...], duration=None, weight=None,
                 limit_values: Mapping[str, object] | None = None) -> dict[str, float]:
    """The checked numbers of one solve: ``duration``/``weight`` where the
    objective takes them, one positive number per limit of the problem.

    Returns a dict with keys among ``"duration"``, ``"weight"`` and the limit
    names; anything given that the problem does not take is a ``ValueError``.
    """
    limit_values = dict(limit_values or {})
    values: dict[str, float] = {}
    if objective.fixed_duration:
        values["duration"] = check_number("duration", duration, positive=True)
    elif duration is not None:
        raise ValueError(f"{objective.name} finds the duration; do not give one")
    if objective.weighted:
        values["weight"] = check_number("weight", weight, positive=True)
    elif weight is not None:
        raise ValueError(f"weight applies to the time-energy objective only, not {objective.name}")
    for name, value in limit_values.items():
        if name not in LIMITS:
            raise ValueError(f"unknown limit {name!r}: choose from {', '.join(LIMITS)}")
        if name in DRIVE_LIMITS:
            raise ValueError(f"{name} takes its numbers from the drive (solve(drive=...))")
        if name not in limits and value is not None:
            raise ValueError(f"this problem was built without a {name.replace('_', ' ')}")
    for name in limits:
        if name == "lift_off":  # a margin: zero allowed
            values[name] = check_number(name, limit_values.get(name), non_negative=True)
        elif name not in DRIVE_LIMITS:
            values[name] = check_number(name, limit_values.get(name), positive=True)
    return values


def with_default_limits(objective: Objective, limit_values: Mapping[str, float | None]) -> dict:
    """``limit_values`` with ``DEFAULT_LIMITS`` filled in for the limits the
    objective requires and the caller left out (None or absent)."""
    out = {k: v for k, v in limit_values.items() if v is not None}
    for name in objective.required_limits:
        if name in DRIVE_LIMITS:
            continue
        out.setdefault(name, DEFAULT_LIMITS[name])
    return out


def check_case(gamma, params, design, vary_design: bool) -> tuple[float, object]:
    """The inclination (rad, in (-pi/2, pi/2)) and the design (``params``, a
    ``RobotParams``, or the problem's ``design`` when None) of one solve; another
    design only where the problem was built with ``vary_design``."""
    gamma = check_number("gamma", gamma)
    if abs(gamma) >= math.pi / 2:
        raise ValueError(f"gamma must lie in (-pi/2, pi/2), got {gamma!r}")
    if params is not None and not vary_design:
        raise ValueError("this problem fixes the design at build; build it with vary_design=True "
                         "to solve other RobotParams")
    params = design if params is None else params
    if not isinstance(params, RobotParams):
        raise ValueError("params must be a RobotParams")
    return gamma, params

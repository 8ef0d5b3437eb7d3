"""``--vary`` specifications: which field of a sweep takes which values.

A specification is ``FIELD=START:STOP:COUNT`` (``COUNT`` evenly spaced
values, both ends included) or ``FIELD=V1,V2,...`` (the values as listed).
``FIELD`` is a ``RobotParams`` field (``l2``, ``m4``, ...) or one of
``SWEEP_FIELDS``: ``gamma`` (rad; ``pi/24`` style values accepted),
``duration`` (alias ``T``, s), ``torque_limit`` (N m), ``wheel_speed_limit``
(rad/s), ``weight``, ``friction`` (mu, per wheel), ``lift_off`` (the least
wheel load, N, >= 0), the path's ``amplitude``, ``period``, ``lead_in``,
``lead_out`` (m), ``track_offset`` (d, m) and the drive's ``gear_ratio``
(with a drive).
Dashes are read as underscores in the sweep fields (``torque-limit``).

Everything a specification can get wrong is a ``ValueError`` naming the
specification, raised by ``parse_vary`` before any work starts: an unknown
field, a missing ``=``, a non-numeric or non-finite value, ``COUNT`` < 1 or
not an integer, an empty range (no values, or a range whose values
coincide), a value listed twice, a value out of its field's domain. Whether a
field fits the objective, and whether two specifications name the same
field, is checked by ``check_specs``; whether it fits the drive and the
route, by ``points.SweepDefinition.create``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..drive.params import DriveParams
from ..model.params import PARAM_NAMES
from ..ocp.spec import objective_spec
from ..output.units import column_units
from ..paper.case import NON_NEGATIVE_FIELDS as PATH_NON_NEGATIVE
from ..paper.case import check_inclination
from ..path.grade_label import grades_everywhere
from ..util.checks import parse_angle, parse_integer, parse_number

__all__ = ["VarySpec", "parse_vary", "check_specs", "SWEEP_FIELDS", "PATH_FIELDS", "FIELD_UNITS",
           "canonical_field", "NON_NEGATIVE_FIELDS", "check_scenario"]

PATH_FIELDS = ("amplitude", "period", "lead_in", "lead_out")
# Fields of a sweep point that are not robot parameters, with their units.
SWEEP_FIELDS = ("gamma", "duration", "torque_limit", "wheel_speed_limit", "weight", "friction", "lift_off",
                *PATH_FIELDS, "track_offset", "gear_ratio")
FIELD_UNITS = column_units(SWEEP_FIELDS)
#: Sweep fields that may be 0 (the others are positive).
NON_NEGATIVE_FIELDS = (*PATH_NON_NEGATIVE, "lift_off")
_ALIASES = {"T": "duration"}
_MAX_COUNT = 100_000


@dataclass(frozen=True)
class VarySpec:
    """One varied field and its values, in the order given.

    Attributes
    ----------
    field : str
        Canonical name (``T`` is stored as ``duration``).
    values : tuple of float
        At least one, no two equal.
    text : str
        The specification as the user wrote it (for messages and the manifest).
    """

    field: str
    values: tuple[float, ...]
    text: str

    @property
    def is_param(self) -> bool:
        """True for a ``RobotParams`` field."""
        return self.field in PARAM_NAMES

    def describe(self) -> dict:
        return {"field": self.field, "values": list(self.values), "text": self.text}


def canonical_field(name: str) -> str:
    """The canonical name of a sweep field, or a ValueError listing the known ones."""
    name = name.strip()
    if name in PARAM_NAMES:
        return name
    if name in _ALIASES:
        return _ALIASES[name]
    normal = name.replace("-", "_").lower()
    if normal in SWEEP_FIELDS:
        return normal
    if normal == "layout":
        raise ValueError("layout is not a --vary field: use --layout both")
    raise ValueError(f"unknown field {name!r}: choose a robot parameter ({', '.join(PARAM_NAMES)}) "
                     f"or one of {', '.join(SWEEP_FIELDS)} (T = duration)")


def _number(text: str, field: str, spec: str) -> float:
    """One value of a specification, checked against its field's domain."""
    try:
        if field == "gamma":
            return check_inclination(field, parse_angle(field, text))
        if field in PARAM_NAMES:  # checked on the whole design (RobotParams), see points.py
            return parse_number(field, text)
        return parse_number(field, text, positive=field not in NON_NEGATIVE_FIELDS,
                            non_negative=field in NON_NEGATIVE_FIELDS)
    except ValueError as exc:
        raise ValueError(f"--vary {spec!r}: {exc}") from None


def parse_vary(text: str) -> VarySpec:
    """Parse one ``--vary`` specification (module notes); ValueError on any fault."""
    if "=" not in text:
        raise ValueError(f"--vary {text!r}: expected FIELD=START:STOP:COUNT or FIELD=V1,V2,...")
    name, _, body = text.partition("=")
    if not name.strip():
        raise ValueError(f"--vary {text!r}: no field name before '='")
    try:
        field = canonical_field(name)
    except ValueError as exc:
        raise ValueError(f"--vary {text!r}: {exc}") from None
    body = body.strip()
    if not body:
        raise ValueError(f"--vary {text!r}: no values after '='")
    if ":" in body:
        parts = body.split(":")
        if len(parts) != 3 or not all(p.strip() for p in parts):
            raise ValueError(f"--vary {text!r}: a range is START:STOP:COUNT")
        start, stop = (_number(p, field, text) for p in parts[:2])
        try:
            count = parse_integer("COUNT", parts[2])
        except ValueError as exc:
            raise ValueError(f"--vary {text!r}: {exc}") from None
        if count < 1:
            raise ValueError(f"--vary {text!r}: COUNT must be at least 1, got {count} (an empty range)")
        if count > _MAX_COUNT:
            raise ValueError(f"--vary {text!r}: COUNT {count} is more than {_MAX_COUNT}")
        if count == 1 and start != stop:
            raise ValueError(f"--vary {text!r}: COUNT 1 needs START == STOP (which end did you mean?)")
        if count > 1 and start == stop:
            raise ValueError(f"--vary {text!r}: an empty range (START == STOP with COUNT {count})")
        values = tuple(float(v) for v in np.linspace(start, stop, count))
        if len(set(values)) != len(values):
            raise ValueError(f"--vary {text!r}: the range is too narrow for {count} distinct values")
    else:
        items = body.split(",")
        if not all(item.strip() for item in items):
            raise ValueError(f"--vary {text!r}: an empty value in the list")
        values = tuple(_number(item, field, text) for item in items)
        seen = set()
        for item, value in zip(items, values, strict=True):
            if value in seen:
                raise ValueError(f"--vary {text!r}: the value {item.strip()} is listed twice")
            seen.add(value)
    return VarySpec(field=field, values=values, text=text)


def check_specs(specs: list[VarySpec], objective: str) -> None:
    """The specifications together: each field once, each fitting the objective.

    ``duration`` is the fixed ``T`` of min-torque; ``weight`` belongs to
    time-energy; ``l3`` enters nothing of the model (it is the alternative
    reading of the tracked point: vary ``track_offset`` instead).
    """
    rules = objective_spec(objective)
    seen: dict[str, str] = {}
    for spec in specs:
        if spec.field in seen:
            raise ValueError(f"--vary {spec.text!r}: {spec.field} is already varied by "
                             f"--vary {seen[spec.field]!r}")
        seen[spec.field] = spec.text
        if spec.field == "duration" and not rules.fixed_duration:
            raise ValueError(f"--vary {spec.text!r}: {objective} finds the duration itself; "
                             "duration applies to min-torque only")
        if spec.field == "weight" and not rules.weighted:
            raise ValueError(f"--vary {spec.text!r}: weight applies to the time-energy objective only")
        if spec.field == "l3":
            raise ValueError(f"--vary {spec.text!r}: l3 enters nothing of the model (it is the other "
                             "reading of |AH|); vary track_offset instead")
    if "l5" in seen and "track_offset" in seen:
        raise ValueError(f"--vary {seen['l5']!r}: l5 only sets the default track offset d, which "
                         f"--vary {seen['track_offset']!r} already sets; vary one of them")


def check_scenario(specs: list[VarySpec], objective, fixed: dict, drive=None, rms_current: bool = False,
                   route=None) -> dict:
    """The specifications and fixed values against the drive and the route (ValueError
    on a fault); returns ``fixed``. When the route sets the grade of every segment the
    solve's gamma applies nowhere: it may not be given, and it stays None (the worker solves
    with none, and ``points.csv`` leaves its ``gamma`` column empty: ``path.grade_label``).

    ``objective`` is an ``ocp.spec.Objective``, ``drive`` a ``DriveParams`` or
    None, ``route`` a ``Path`` or None.
    """
    varied = {s.field: s for s in specs}
    if drive is not None and not isinstance(drive, DriveParams):
        raise ValueError("drive must be a DriveParams")
    if objective.battery and drive is None:
        raise ValueError(f"{objective.name} is the battery's energy: give a drive (--drive FILE)")
    if rms_current and drive is None:
        raise ValueError("the RMS-current limit is the drive's continuous rating: give a drive")
    if "gear_ratio" in varied and drive is None:
        raise ValueError(f"--vary {varied['gear_ratio'].text!r}: the gear ratio is the drive's; give a drive")
    if fixed.get("gear_ratio") is not None:
        raise ValueError("a fixed gear ratio is the drive file's own: vary gear_ratio, or edit the drive")
    if route is None:
        return fixed
    geometric = [n for n in PATH_FIELDS if n in varied or fixed.get(n) is not None]
    if geometric:
        raise ValueError(f"{geometric[0]} shapes the paper's path; not with a route")
    if grades_everywhere(route):
        if "gamma" in varied or fixed.get("gamma") is not None:
            raise ValueError("gamma: the route sets the grade of every segment; it applies nowhere")
    return fixed

"""The grid of a sweep: its definition, its points, what each point solves.

A ``SweepDefinition`` holds everything the results depend on: objective,
layouts, the ``--vary`` specifications, the base design, the fixed values
and the transcription. Its points are the full grid, layout-major, the
specifications in the order given, the last one fastest (``index``). Each
point has a stable ``id``: a hash of its layout and varied values, so the
same point of the same definition has the same id in every run (resume
relies on it), whatever the grid order or the order of the ``--vary`` options.

Resolution of a point (``SweepDefinition.inputs``):

- A fixed value the user did not give takes the default ``twr-opt optimize`` uses:
  ``gamma = pi/24`` (none on a route that sets the grade of every segment: ``gamma`` is then
  None, empty in ``points.csv``); for the fixed-duration objectives ``T`` = the duration of the
  paper's profile on the point's path (resolved by the worker that builds the problem, and
  recorded); the torque and wheel-speed limits of ``ocp.DEFAULT_LIMITS`` for the time objectives
  without a drive (none for min-torque unless given); the friction and lift-off limits of
  ``ocp.spec.DEFAULT_TRACTION`` for all objectives but min-torque
  (``studies.optimization.TRACTION_OBJECTIVES``; ``no_default`` drops them); the paper's path
  (``PaperSettings``: A0 = 1 m, L = 2.45 m, 0.5 m lines), or the route given.
- The load model (``wheel_loads``), the route and the drive are the sweep's,
  the same at every point; a varied ``gear_ratio`` is the drive's ratio at
  the point (the drive's numbers are parameters of the problem: one problem
  serves every ratio, re-solved warm). A point's ``N0`` follows its masses
  unless the base design pins it (``RobotParams.replace``).
- The track offset ``d`` is explicit in every point: ``--track-offset`` or
  a varied ``track_offset``, else the ``l5`` of the point's design. Varying
  ``l5`` therefore moves the tracked point (a new geometry per value), which
  is the only thing ``l5`` means in the model.
- Varying a wheel-1 field (``m1``, ``Ix1``, ``Iz1``, ``f1``) moves its wheel-2
  twin along when the base design has them equal and the twin is not varied
  itself (the paper's ``m1 = m2``): vary the twin too for an asymmetric design.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field

from ..drive.params import DriveParams
from ..model.layout import Layout
from ..model.loads import parse_load_model
from ..model.params import PARAM_NAMES, RobotParams
from ..ocp import OBJECTIVES, Scheme
from ..ocp.path_model import path_nodes
from ..ocp.problem import MAX_INTERVALS
from ..ocp.spec import DEFAULT_TRACTION, objective_spec, problem_limits, with_default_limits
from ..output.optimize_files import drive_record
from ..output.records import params_record, route_record
from ..paper.case import PaperSettings, check_inclination
from ..path.geometry import Path, paper_path
from ..path.grade_label import grades_everywhere
from ..studies.optimization import MESHES, TRACTION_OBJECTIVES, VALUE_LIMITS
from ..util.checks import check_integer, check_number
from .spec import NON_NEGATIVE_FIELDS, PATH_FIELDS, SWEEP_FIELDS, VarySpec, check_scenario, check_specs

__all__ = ["SweepDefinition", "SweepPoint", "PointInputs", "FIXED_DEFAULTS", "INPUT_FIELDS",
           "MAX_POINTS"]

_PAPER = PaperSettings()
FIXED_DEFAULTS = {"gamma": _PAPER.gammas[0]} | {name: getattr(_PAPER, name) for name in PATH_FIELDS}
# Every point records these (empty where they do not apply), then its varied design fields.
INPUT_FIELDS = SWEEP_FIELDS
MAX_POINTS = 100_000
_TWINS = {"m1": "m2", "Ix1": "Ix2", "Iz1": "Iz2", "f1": "f2"}


@dataclass(frozen=True)
class SweepPoint:
    """One point of the grid.

    ``varied`` pairs each varied field (in the order of the specifications)
    with its value here; ``index`` is the position in the grid.
    """

    id: str
    index: int
    layout: Layout
    varied: tuple[tuple[str, float], ...]

    @staticmethod
    def make_id(layout: Layout, varied) -> str:
        # Sorted by field: the same point whatever the order of the --vary options.
        key = json.dumps([layout.value, sorted([k, repr(float(v))] for k, v in varied)],
                         separators=(",", ":"))
        return hashlib.sha1(key.encode()).hexdigest()[:12]


@dataclass(frozen=True)
class PointInputs:
    """Everything one point solves, resolved (module notes).

    ``duration`` is None when the worker takes the paper profile's duration;
    ``torque_limit``, ``wheel_speed_limit``, ``weight``, ``friction``,
    ``lift_off`` are None where the problem has no such value; ``amplitude``
    ... ``lead_out`` None on a route, ``gamma`` on one that grades every segment;
    ``gear_ratio`` and ``drive`` (the sweep's drive at this point's ratio) None without a drive.
    """

    layout: Layout
    params: RobotParams
    gamma: float | None
    duration: float | None
    torque_limit: float | None
    wheel_speed_limit: float | None
    weight: float | None
    friction: float | None
    lift_off: float | None
    amplitude: float | None
    period: float | None
    lead_in: float | None
    lead_out: float | None
    track_offset: float
    gear_ratio: float | None = None
    drive: DriveParams | None = None

    def values(self) -> dict[str, float | None]:
        """The ``INPUT_FIELDS`` of this point."""
        return {name: getattr(self, name) for name in INPUT_FIELDS}


@dataclass(frozen=True)
class SweepDefinition:
    """What a sweep computes (module notes). Build it with ``create``.

    Attributes
    ----------
    objective : str
    layouts : tuple of Layout
    specs : tuple of VarySpec
    params : RobotParams
        The base design.
    fixed : dict
        The fixed values of the ``INPUT_FIELDS`` (None: default or absent).
    scheme : str or None
        The collocation scheme; None: the objective's, as ``optimize`` takes it (``ocp.spec.AUTO_SCHEMES``;
        min-time on the cone program where it applies).
    intervals : int
    wheel_loads : {"dynamic", "paper"}
    route : Path or None
        The route of H (a ``path.route.Route``); None: the paper's path of the point.
    drive : DriveParams or None
    rms_current : bool
        The problems also hold the RMS current to the drive's continuous rating.
    mesh : {"refined", "fixed"}
        ``refined`` (the default): each point refined from ``intervals`` until its
        limits hold between the nodes (``studies.refined_mesh``), cold; ``fixed``:
        one problem per geometry on ``intervals``, re-solved warm (faster; on one
        grid a min-time point breaks its limits between the nodes: invalid).
    """

    objective: str
    layouts: tuple[Layout, ...]
    specs: tuple[VarySpec, ...]
    params: RobotParams
    fixed: dict = field(default_factory=dict)
    scheme: str | None = None
    intervals: int = 100
    wheel_loads: str = "dynamic"
    route: Path | None = None
    drive: DriveParams | None = None
    rms_current: bool = False
    mesh: str = "refined"

    @classmethod
    def create(cls, objective: str, specs, layouts=tuple(Layout), params: RobotParams | None = None,
               scheme: str | None = None, intervals: int = 100, wheel_loads: str = "dynamic",
               route: Path | None = None, drive: DriveParams | None = None, rms_current: bool = False,
               no_default: tuple[str, ...] = (), mesh: str = "refined", **fixed) -> SweepDefinition:
        """Check everything and fill in the defaults; ValueError on any fault.

        ``fixed`` takes the ``INPUT_FIELDS`` as keywords (None or absent:
        default); ``no_default`` names limits not to default (``friction``,
        ``lift_off``). Every design and path of the grid is built here once, so
        an impossible combination (``l2 >= l``) fails now, not on a worker.
        """
        if objective not in OBJECTIVES:
            raise ValueError(f"unknown objective {objective!r}: choose one of {', '.join(OBJECTIVES)}")
        spec = objective_spec(objective)
        wheel_loads = parse_load_model(wheel_loads)
        if mesh not in MESHES:
            raise ValueError(f"mesh must be one of {', '.join(MESHES)}, got {mesh!r}")
        specs = tuple(specs)
        if not specs:
            raise ValueError("a sweep needs at least one --vary")
        check_specs(list(specs), objective)
        if wheel_loads == "dynamic" and any(s.field == "N0" for s in specs):
            raise ValueError("--vary N0: the dynamic wheel loads follow the masses and leave N0 out (every "
                             "point would be the same); vary the masses, or take --wheel-loads paper")
        layouts = tuple(dict.fromkeys(Layout.parse(x) for x in layouts))
        if not layouts:
            raise ValueError("a sweep needs at least one layout")
        # None: the objective's, as optimize takes it (min-time: the cone program where it applies).
        scheme = None if scheme is None else Scheme.parse(scheme).name
        intervals = check_integer("intervals", intervals, minimum=2)
        if intervals > MAX_INTERVALS:
            raise ValueError(f"intervals must be an integer <= {MAX_INTERVALS} (beyond, the build alone "
                             f"takes minutes and gigabytes), got {intervals}")
        params = RobotParams.paper() if params is None else params
        unknown = sorted(set(fixed) - set(INPUT_FIELDS))
        if unknown:
            raise ValueError(f"unknown fixed value(s): {', '.join(unknown)}")
        varied = {s.field: s for s in specs}
        fixed = check_scenario(list(specs), spec, fixed, drive, rms_current, route)
        values = {name: fixed.get(name) for name in INPUT_FIELDS}
        for name, value in values.items():
            if value is not None and name in varied:
                raise ValueError(f"{name} is given as a fixed value ({value:g}) and varied by "
                                 f"--vary {varied[name].text!r}: choose one")
        if values["duration"] is not None and not spec.fixed_duration:
            raise ValueError(f"{objective} finds the duration itself; a duration applies to min-torque only")
        if values["weight"] is not None and not spec.weighted:
            raise ValueError("a weight applies to the time-energy objective only")
        if spec.weighted and values["weight"] is None and "weight" not in varied:
            raise ValueError("time-energy needs a weight (--weight W or --vary weight=...)")
        if "l5" in varied and values["track_offset"] is not None:
            raise ValueError(f"--vary {varied['l5'].text!r}: l5 only sets the default track offset d, "
                             f"which --track-offset {values['track_offset']:g} fixes; vary one of them")
        graded = route is not None and grades_everywhere(route)  # no gamma applies: the route's grades
        for name, default in FIXED_DEFAULTS.items():
            on_route = route is not None and name in PATH_FIELDS or graded and name == "gamma"
            if values[name] is None and name not in varied and not on_route:
                values[name] = default
        limits = {name: values[name] for name in VALUE_LIMITS}
        if drive is None:
            limits = with_default_limits(spec, limits)
        if objective in TRACTION_OBJECTIVES:
            for name, value in DEFAULT_TRACTION.items():
                if limits.get(name) is None and name not in no_default:
                    limits[name] = value
        for name, value in limits.items():
            if name not in varied:
                values[name] = value
        for name, value in values.items():
            if value is None:
                continue
            if name == "gamma":
                values[name] = check_inclination(name, value)
            else:
                values[name] = check_number(name, value, positive=name not in NON_NEGATIVE_FIELDS,
                                            non_negative=name in NON_NEGATIVE_FIELDS)
        definition = cls(objective=objective, layouts=layouts, specs=specs, params=params,
                         fixed=values, scheme=scheme, intervals=int(intervals), wheel_loads=wheel_loads,
                         route=route, drive=drive, rms_current=bool(rms_current), mesh=mesh)
        definition._check_grid()
        return definition

    # ------------------------------------------------------------------ the grid
    @property
    def varied_fields(self) -> tuple[str, ...]:
        return tuple(s.field for s in self.specs)

    @property
    def size(self) -> int:
        return len(self.layouts) * math.prod(len(s.values) for s in self.specs)

    @property
    def vary_design(self) -> bool:
        """Whether one problem serves designs that differ between points of one geometry
        (``l5`` only moves the tracked point, a new geometry); never on a refined mesh,
        where each point builds its own."""
        return self.mesh == "fixed" and any(s.is_param and s.field != "l5" for s in self.specs)

    @property
    def problem_limits(self) -> tuple[str, ...]:
        """The limits the problems are built with (fixed per sweep: one structure for all points)."""
        given = [name for name in VALUE_LIMITS if self.fixed[name] is not None or name in self.varied_fields]
        given += ["drive"] * (self.drive is not None) + ["current_rms"] * self.rms_current
        return problem_limits(objective_spec(self.objective), given)

    @property
    def has(self) -> dict[str, bool]:
        """``{limit name: whether the problems have it}`` for every name of ``VALUE_LIMITS``."""
        return {name: name in self.problem_limits for name in VALUE_LIMITS}

    def points(self) -> list[SweepPoint]:
        """Every point, in grid order (module notes)."""
        out = []
        combos = itertools.product(*(s.values for s in self.specs))
        for index, (layout, combo) in enumerate(itertools.product(self.layouts, list(combos))):
            varied = tuple(zip(self.varied_fields, combo, strict=True))
            out.append(SweepPoint(SweepPoint.make_id(layout, varied), index, layout, varied))
        return out

    def inputs(self, point: SweepPoint) -> PointInputs:
        """What ``point`` solves, every value resolved (module notes)."""
        varied = dict(point.varied)
        design = {k: v for k, v in varied.items() if k in PARAM_NAMES}
        params = self._design(design)
        values = {name: varied.get(name, self.fixed[name]) for name in INPUT_FIELDS}
        if values["track_offset"] is None:
            values["track_offset"] = params.l5
        drive = self.drive
        if drive is not None:
            if values["gear_ratio"] is None:
                values["gear_ratio"] = drive.gear_ratio
            drive = dataclasses.replace(drive, gear_ratio=values["gear_ratio"])
        return PointInputs(layout=point.layout, params=params, drive=drive, **values)

    def path(self, inputs: PointInputs) -> Path:
        """The path of H at a point: the route, or the paper's path of its dimensions."""
        if self.route is not None:
            return self.route
        return paper_path(inputs.amplitude, inputs.period, inputs.lead_in, inputs.lead_out)

    def _design(self, design: dict[str, float]) -> RobotParams:
        base = self.params
        changes = dict(design)
        for one, two in _TWINS.items():
            if one in design and two not in design and getattr(base, one) == getattr(base, two):
                changes[two] = design[one]
        return base.replace(**changes) if changes else base

    def _check_grid(self) -> None:
        if self.size > MAX_POINTS:
            raise ValueError(f"the grid has {self.size} points, more than {MAX_POINTS}")
        design_specs = [s for s in self.specs if s.is_param]
        for combo in itertools.product(*(s.values for s in design_specs)):
            design = dict(zip((s.field for s in design_specs), combo, strict=True))
            try:
                self._design(design)
            except ValueError as exc:
                shown = ", ".join(f"{k}={v:g}" for k, v in design.items())
                raise ValueError(f"the design {shown} is invalid: {exc}") from None
        if self.route is not None:
            path_nodes(self.route.breakpoints, self.intervals)  # at least one interval per segment
            return
        path_specs = [s for s in self.specs if s.field in PATH_FIELDS]
        for combo in itertools.product(*(s.values for s in path_specs)):
            geometry = {name: self.fixed[name] for name in PATH_FIELDS}
            geometry |= dict(zip((s.field for s in path_specs), combo, strict=True))
            path = paper_path(**geometry)  # ValueError names the field
            path_nodes(path.breakpoints, self.intervals)  # at least one interval per segment

    # ------------------------------------------------------------------ solving
    def structure_key(self, inputs: PointInputs) -> tuple:
        """What one built problem serves: layout, geometry and structure.

        Points with equal keys share a problem on a worker and re-solve it
        warm; the design is part of the key only when it is fixed at build.
        """
        design = (self.params if self.vary_design else inputs.params).vector()
        return (inputs.layout.value, inputs.amplitude, inputs.period, inputs.lead_in, inputs.lead_out,
                inputs.track_offset, self.objective, self.scheme, self.intervals,
                self.problem_limits, self.vary_design, tuple(design.tolist()), self.wheel_loads,
                self.route_key, self.mesh)

    @property
    def route_key(self) -> str:
        """A fingerprint of the route ("" for the paper's path): problems of two routes never mix."""
        if self.route is None:
            return ""
        text = json.dumps(route_record(self.route), sort_keys=True, default=str)
        return hashlib.sha1(text.encode()).hexdigest()[:16]

    def submission_order(self, points: list[SweepPoint]) -> list[SweepPoint]:
        """The points in the order to solve them, for warm starts: a
        boustrophedon, so that each point's predecessor differs from it by one
        step of one field; layout and geometry outermost (one problem per
        run), then the other fields by number of values, fewest outermost.
        (A field of few values, such as ``gamma=0,pi/24``, tends to take big
        steps, which a warm start crosses least well; outermost, it steps
        least often.)"""
        geometric = {"track_offset", "l5", *PATH_FIELDS}
        dims = sorted(range(len(self.specs)), key=lambda k: (self.specs[k].field not in geometric,
                                                             len(self.specs[k].values)))
        sizes = [len(self.layouts)] + [len(self.specs[k].values) for k in dims]
        strides = [1] * (len(self.specs) + 1)
        for k in range(len(self.specs) - 1, -1, -1):
            strides[k] = strides[k + 1] * len(self.specs[k].values)
        strides = [strides[0]] + [strides[k + 1] for k in dims]  # grid-index stride of each dim

        def snake(level: int) -> list[int]:
            if level == len(sizes):
                return [0]
            inner = snake(level + 1)
            out = []
            for i in range(sizes[level]):
                block = inner if i % 2 == 0 else inner[::-1]
                out.extend(i * strides[level] + j for j in block)
            return out

        by_index = {p.index: p for p in points}
        return [by_index[i] for i in snake(0) if i in by_index]

    def describe(self) -> dict:
        """A JSON-ready record of the definition (the manifest's identity)."""
        return {"objective": self.objective, "layouts": [x.value for x in self.layouts],
                "vary": [s.describe() for s in self.specs],
                **params_record(self.params),
                "fixed": dict(self.fixed), "scheme": self.scheme, "intervals": self.intervals,
                "vary_design": self.vary_design, "limits": self.has, "size": self.size,
                "problem_limits": list(self.problem_limits), "wheel_loads": self.wheel_loads,
                "route": None if self.route is None else route_record(self.route),
                "drive": drive_record(self.drive), "rms_current": self.rms_current, "mesh": self.mesh}

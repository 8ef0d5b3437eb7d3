"""Robot parameters: the paper's table as a validated, frozen dataclass.

The fields are named as in the paper's table (Noga, §6) plus the gravity
``g``. ``N0`` is the reference wheel load of eqs. (18)/(24); see
``RobotParams.paper`` for the two ways of setting it.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["RobotParams", "PARAM_NAMES"]


def _f(unit: str, doc: str):
    return field(metadata={"unit": unit, "doc": doc})


@dataclass(frozen=True)
class RobotParams:
    """Parameters of the two-wheeled robot (the paper's table).

    Wheel 2 carries the same mass and inertias as wheel 1 unless ``m2``,
    ``Ix2``, ``Iz2``, ``f2`` are given: the derived model allows asymmetry,
    the paper's printed eqs. (19)/(25) do not.
    """

    m1: float = _f("kg", "drive wheel 1 mass")
    m4: float = _f("kg", "chassis mass")
    Ix1: float = _f("kg m^2", "wheel 1 inertia about its vertical (steer) axis")
    Iz1: float = _f("kg m^2", "wheel 1 inertia about its spin axis")
    Iz4: float = _f("kg m^2", "chassis inertia about the vertical through S")
    N0: float = _f("N", "reference wheel load, eqs. (18)/(24)")
    f1: float = _f("m", "rolling-resistance arm of wheel 1")
    l: float = _f("m", "distance A to bracket joint D")
    l1: float = _f("m", "half track (A to each wheel)")
    l2: float = _f("m", "distance A to chassis centre of mass S")
    l3: float = _f("m", "alternative distance A to tracked point H")
    l4: float = _f("m", "bracket trail D to caster centre F")
    l5: float = _f("m", "distance A to tracked point H (default)")
    r: float = _f("m", "drive wheel radius")
    r3: float = _f("m", "caster radius")
    hS: float = _f("m", "height of S above the motion plane")
    g: float = _f("m/s^2", "acceleration due to gravity")
    m2: float | None = field(default=None, metadata={
        "unit": "kg", "doc": "wheel 2 mass (default m1)"})
    Ix2: float | None = field(default=None, metadata={
        "unit": "kg m^2", "doc": "wheel 2 steer inertia (default Ix1)"})
    Iz2: float | None = field(default=None, metadata={
        "unit": "kg m^2", "doc": "wheel 2 spin inertia (default Iz1)"})
    f2: float | None = field(default=None, metadata={
        "unit": "m", "doc": "wheel 2 rolling-resistance arm (default f1)"})
    n0_derived: bool = field(default=False, metadata={
        "unit": "", "doc": "True if N0 was derived from the masses and g"})

    def __post_init__(self):
        for name, twin in (("m2", "m1"), ("Ix2", "Ix1"), ("Iz2", "Iz1"), ("f2", "f1")):
            if getattr(self, name) is None:
                object.__setattr__(self, name, getattr(self, twin))
        for name in PARAM_NAMES:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ValueError(f"parameter {name!r} must be a number, got {value!r}")
            value = float(value)
            object.__setattr__(self, name, value)
            if not math.isfinite(value):
                raise ValueError(f"parameter {name!r} must be finite, got {value!r}")
            if name in _NON_NEGATIVE:
                if value < 0:
                    raise ValueError(f"parameter {name!r} must be >= 0, got {value!r}")
            elif value <= 0:
                raise ValueError(f"parameter {name!r} must be positive, got {value!r}")
        if self.l2 >= self.l:
            raise ValueError(f"parameter 'l2' ({self.l2}) must be smaller than 'l' ({self.l}): "
                             "S must lie between the axle and the caster")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def paper(cls, n0: str = "table", **overrides) -> RobotParams:
        """The paper's table.

        Parameters
        ----------
        n0 : {"table", "derived"}
            ``"table"`` keeps the table's ``N0 = 43.35 N`` (made with g = 10)
            with ``g = 9.81`` in the gravity terms, for reproduction;
            ``"derived"`` sets ``N0 = 0.5 (m1 + m2 + m4) g``, consistent.
        **overrides
            Any field, by name.
        """
        values = dict(m1=1.5, m4=5.67, Ix1=0.00255, Iz1=0.0051, Iz4=0.154, N0=43.35,
                      f1=0.01, l=0.217, l1=0.163, l2=0.07, l3=0.133, l4=0.025,
                      l5=0.27, r=0.0825, r3=0.035, hS=0.1, g=9.81)
        return cls.from_mapping(values | overrides, n0=n0)

    @classmethod
    def from_mapping(cls, values: dict, n0: str = "table") -> RobotParams:
        """Build from a mapping of field names; unknown keys are a ValueError."""
        if n0 not in ("table", "derived"):
            raise ValueError(f"n0 must be 'table' or 'derived', got {n0!r}")
        known = {f.name for f in dataclasses.fields(cls)} - {"n0_derived"}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown parameter field(s): {', '.join(unknown)}")
        values = dict(values)
        if n0 == "derived":
            values.pop("N0", None)

            def number(key):
                try:
                    return float(values[key])
                except KeyError:
                    raise ValueError(f"parameter {key!r} is missing") from None
                except (TypeError, ValueError):
                    raise ValueError(f"parameter {key!r} must be a number, got {values[key]!r}") from None

            m1, m4, g = number("m1"), number("m4"), number("g")
            m2 = number("m2") if values.get("m2") is not None else m1
            values["N0"] = 0.5 * (m1 + m2 + m4) * g
        missing = [f.name for f in dataclasses.fields(cls)
                   if f.default is dataclasses.MISSING and f.name not in values]
        if missing:
            raise ValueError(f"parameter(s) missing: {', '.join(missing)}")
        return cls(**values, n0_derived=(n0 == "derived"))

    @classmethod
    def from_toml(cls, path: str | Path) -> RobotParams:
        """Load a TOML file of field overrides on the paper's table.

        The optional key ``n0 = "table" | "derived"`` selects the ``N0`` mode.
        """
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text())
        except FileNotFoundError:
            raise ValueError(f"parameter file not found: {path}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"parameter file {path} is not valid TOML: {exc}") from None
        n0 = data.pop("n0", "table")
        return cls.paper(n0=n0, **data)

    def replace(self, **changes) -> RobotParams:
        """A copy with some fields changed (validated again).

        A derived ``N0`` is derived again from the new masses and ``g``;
        giving ``N0`` makes it a set value. Unknown fields are a ValueError.
        """
        values = {n: getattr(self, n) for n in PARAM_NAMES} | changes
        n0 = "derived" if self.n0_derived and "N0" not in changes else "table"
        return type(self).from_mapping(values, n0=n0)

    # ------------------------------------------------------------------ derived
    @property
    def mass(self) -> float:
        """Total mass m1 + m2 + m4 (kg)."""
        return self.m1 + self.m2 + self.m4

    @property
    def h1(self) -> float:
        """h1 = l1 / r, dimensionless (eq. 15)."""
        return self.l1 / self.r

    @property
    def static_wheel_load(self) -> float:
        """Static load of each drive wheel on level ground, N0 (1 - l2/l) (N), eq. (18)."""
        return self.N0 * (1.0 - self.l2 / self.l)

    def vector(self) -> np.ndarray:
        """The numeric parameter vector in the order of ``PARAM_NAMES``."""
        return np.array([getattr(self, n) for n in PARAM_NAMES], dtype=float)

    @staticmethod
    def unit(name: str) -> str:
        return _FIELDS[name].metadata["unit"]

    @staticmethod
    def doc(name: str) -> str:
        return _FIELDS[name].metadata["doc"]


_FIELDS = {f.name: f for f in dataclasses.fields(RobotParams)}
PARAM_NAMES: tuple[str, ...] = tuple(n for n in _FIELDS if n != "n0_derived")
# Zero is meaningful for these: ideal rolling (f), S on the axle (l2, a sweep
# end point), S on the plane (hS).
_NON_NEGATIVE = {"f1", "f2", "hS", "l2"}

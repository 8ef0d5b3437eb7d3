"""Robot parameters: the paper's table as a validated, frozen dataclass.

The fields are named as in the paper's table (Noga, §6) plus the gravity
``g`` and an optional caster mass ``m3``. ``N0`` is the reference wheel load
of eqs. (18)/(24), used by the paper's load model only; ``n0_mode`` says
where its value comes from (``RobotParams.paper``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..util.checks import check_number, read_toml

__all__ = ["RobotParams", "PARAM_NAMES", "N0_MODES", "TABLE_G"]

# The table's N0 = 43.35 N is 0.5 (m1 + m2 + m4) g with g = 10 (docs/conventions.md).
TABLE_G = 10.0
# How N0 is set: "table" 0.5 (m1 + m2 + m4) TABLE_G, "derived" 0.5 (m1 + m2 + m4) g,
# "set" a value given by the caller (it does not follow the masses).
N0_MODES = ("table", "derived", "set")
_TABLE_MASSES = (1.5, 1.5, 5.67)  # m1, m2, m4 of the paper's table (kg)


def _f(unit: str, doc: str):
    return field(metadata={"unit": unit, "doc": doc})


@dataclass(frozen=True)
class RobotParams:
    """Parameters of the two-wheeled robot (the paper's table).

    Wheel 2 carries the same mass and inertias as wheel 1 unless ``m2``,
    ``Ix2``, ``Iz2``, ``f2`` are given: the derived model allows asymmetry,
    the paper's printed eqs. (19)/(25) do not. The caster is massless unless
    ``m3 > 0`` (a point mass at its centre F, height ``r3``; the dynamic load
    model only).

    ``n0_mode`` (one of ``N0_MODES``) records how ``N0`` was set; a mode other
    than ``"set"`` must agree with its formula (checked). Build through
    ``paper``, ``from_mapping`` or ``from_toml``, which compute it.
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
    m3: float = field(default=0.0, metadata={
        "unit": "kg", "doc": "caster mass, a point at F at height r3 (default 0: massless)"})
    n0_mode: str = field(default="set", metadata={
        "unit": "", "doc": "how N0 was set: 'table' (masses, g = 10), 'derived' (masses, g), 'set'"})

    def __post_init__(self):
        if self.n0_mode not in N0_MODES:
            raise ValueError(f"n0_mode must be one of {N0_MODES}, got {self.n0_mode!r}")
        for name, twin in (("m2", "m1"), ("Ix2", "Ix1"), ("Iz2", "Iz1"), ("f2", "f1")):
            if getattr(self, name) is None:
                object.__setattr__(self, name, getattr(self, twin))
        for name in PARAM_NAMES:
            lower = name in _NON_NEGATIVE
            value = check_number(f"parameter {name!r}", getattr(self, name), positive=not lower,
                                 non_negative=lower)
            object.__setattr__(self, name, value)
        if self.l2 >= self.l:
            raise ValueError(f"parameter 'l2' ({self.l2}) must be smaller than 'l' ({self.l}): "
                             "S must lie between the axle and the caster")
        if self.n0_mode != "set":
            expected = _n0_formula(self.n0_mode, self.m1, self.m2, self.m4, self.g)
            if abs(self.N0 - expected) > 1e-12 * expected:
                raise ValueError(f"parameter 'N0' ({self.N0}) disagrees with n0_mode "
                                 f"{self.n0_mode!r} ({expected}); use n0_mode='set' for a given value")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def paper(cls, n0: str = "table", **overrides) -> RobotParams:
        """The paper's table.

        Parameters
        ----------
        n0 : {"table", "derived"}
            How ``N0`` follows the masses when ``overrides`` does not give it:
            ``"table"`` ``N0 = 0.5 (m1 + m2 + m4) TABLE_G`` with the table's
            ``g = 10`` (43.35 N for the table's masses, as printed), while the
            gravity terms use ``g = 9.81``: reproduction; ``"derived"``
            ``N0 = 0.5 (m1 + m2 + m4) g``, consistent.
        **overrides
            Any field, by name. Giving ``N0`` sets it (``n0_mode = "set"``):
            it then stays put when the masses change (``n0_stale`` tells).
        """
        values = dict(m1=1.5, m4=5.67, Ix1=0.00255, Iz1=0.0051, Iz4=0.154,
                      f1=0.01, l=0.217, l1=0.163, l2=0.07, l3=0.133, l4=0.025,
                      l5=0.27, r=0.0825, r3=0.035, hS=0.1, g=9.81)
        return cls.from_mapping(values | overrides, n0=n0)

    @classmethod
    def from_mapping(cls, values: dict, n0: str = "table") -> RobotParams:
        """Build from a mapping of field names; unknown keys are a ValueError.

        ``N0`` in ``values`` is a set value (``n0 = "table"`` only; with
        ``"derived"`` it is a ValueError); without it, ``N0`` follows the
        masses by the ``n0`` formula (``paper``).
        """
        if n0 not in ("table", "derived"):
            raise ValueError(f"n0 must be 'table' or 'derived', got {n0!r}")
        known = {f.name for f in dataclasses.fields(cls)} - {"n0_mode"}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown parameter field(s): {', '.join(unknown)}")
        values = dict(values)
        if "N0" in values:
            if n0 == "derived":
                raise ValueError("parameter 'N0' is given and n0 = 'derived' derives it: "
                                 "give one of them")
            mode = "set"
        else:
            def number(key):
                try:
                    value = float(values[key])
                except KeyError:
                    raise ValueError(f"parameter {key!r} is missing") from None
                except (TypeError, ValueError):
                    raise ValueError(f"parameter {key!r} must be a number, got {values[key]!r}") from None
                if isinstance(values[key], bool):
                    raise ValueError(f"parameter {key!r} must be a number, got {values[key]!r}")
                if not math.isfinite(value):
                    raise ValueError(f"parameter {key!r} must be finite, got {value!r}")
                return value

            m1, m4 = number("m1"), number("m4")
            m2 = number("m2") if values.get("m2") is not None else m1
            g = number("g") if n0 == "derived" else TABLE_G
            values["N0"] = _n0_formula(n0, m1, m2, m4, g)
            mode = n0
        missing = [f.name for f in dataclasses.fields(cls)
                   if f.default is dataclasses.MISSING and f.name not in values]
        if missing:
            raise ValueError(f"parameter(s) missing: {', '.join(missing)}")
        return cls(**values, n0_mode=mode)

    @classmethod
    def from_toml(cls, path: str | Path) -> RobotParams:
        """Load a TOML file of field overrides on the paper's table.

        The optional key ``n0 = "table" | "derived"`` selects how ``N0``
        follows the masses; a key ``N0`` sets it instead (``paper``).
        """
        data = read_toml(path, "parameter file")
        n0 = data.pop("n0", "table")
        return cls.paper(n0=n0, **data)

    def replace(self, **changes) -> RobotParams:
        """A copy with some fields changed (validated again).

        An ``N0`` that follows the masses (``n0_mode`` "table" or "derived")
        follows the new ones; a set ``N0`` stays; giving ``N0`` sets it.
        Unknown fields are a ValueError.
        """
        values = {n: getattr(self, n) for n in PARAM_NAMES} | changes
        if self.n0_mode == "set" or "N0" in changes:
            return type(self).from_mapping(values, n0="table")
        values.pop("N0")
        return type(self).from_mapping(values, n0=self.n0_mode)

    # ------------------------------------------------------------------ derived
    @property
    def mass(self) -> float:
        """Mass of the paper's bodies m1 + m2 + m4 (kg): wheels and chassis."""
        return self.m1 + self.m2 + self.m4

    @property
    def total_mass(self) -> float:
        """m1 + m2 + m4 + m3 (kg), the caster included."""
        return self.mass + self.m3

    @property
    def n0_derived(self) -> bool:
        """True if ``N0 = 0.5 (m1 + m2 + m4) g`` (``n0_mode == "derived"``)."""
        return self.n0_mode == "derived"

    @property
    def n0_pinned(self) -> bool:
        """True if ``N0`` is a set value that does not follow the masses."""
        return self.n0_mode == "set"

    @property
    def n0_stale(self) -> bool:
        """True if ``N0`` is set (pinned) while ``m1, m2, m4`` differ from the table's.

        The paper's load model (eqs. 18/24) then keeps a load that no longer
        matches the masses; a caller may warn.
        """
        return self.n0_pinned and (self.m1, self.m2, self.m4) != _TABLE_MASSES

    @property
    def h1(self) -> float:
        """h1 = l1 / r, dimensionless (eq. 15)."""
        return self.l1 / self.r

    @property
    def static_wheel_load(self) -> float:
        """Static load of each drive wheel on level ground, N0 (1 - l2/l) (N), eq. (18)."""
        return self.N0 * (1.0 - self.l2 / self.l)

    def vector(self) -> np.ndarray:
        """The numeric parameter vector in the order of ``PARAM_NAMES`` (a copy of its own)."""
        return self._vector.copy()

    @cached_property
    def _vector(self) -> np.ndarray:  # once a design: every solve reads it
        return np.array([getattr(self, n) for n in PARAM_NAMES], dtype=float)

    @staticmethod
    def unit(name: str) -> str:
        return _FIELDS[name].metadata["unit"]

    @staticmethod
    def doc(name: str) -> str:
        return _FIELDS[name].metadata["doc"]


def _n0_formula(mode: str, m1: float, m2: float, m4: float, g: float) -> float:
    """N0 = 0.5 (m1 + m2 + m4) g, with g = TABLE_G in the "table" mode (N)."""
    return 0.5 * (m1 + m2 + m4) * (TABLE_G if mode == "table" else g)


_FIELDS = {f.name: f for f in dataclasses.fields(RobotParams)}
# The numeric fields in the order of ``RobotParams.vector()`` and of every model function's ``params``.
PARAM_NAMES: tuple[str, ...] = tuple(n for n in _FIELDS if n != "n0_mode")
# Zero is meaningful for these: ideal rolling (f), S on the axle (l2, a sweep
# end point), S on the plane (hS), a massless caster (m3).
_NON_NEGATIVE = {"f1", "f2", "hS", "l2", "m3"}

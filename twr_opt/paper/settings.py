"""The settings of the paper's case (§6): the path, the motion phases, the grid, the load model.

Defaults from docs/conventions.md; ``paper.case`` runs them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..model.layout import Layout
from ..model.loads import parse_load_model
from ..path.geometry import Path, paper_path
from ..util.checks import check_integer, check_number

__all__ = ["PaperSettings", "check_inclination", "NON_NEGATIVE_FIELDS"]


def check_inclination(name: str, value) -> float:
    """``value`` as an inclination of the motion plane (rad, finite, ``|gamma| < pi/2``),
    or a ``ValueError`` naming ``name``."""
    value = check_number(name, value)
    if not abs(value) < math.pi / 2:
        raise ValueError(f"{name} must lie in (-pi/2, pi/2) rad, got {value:g}")
    return value


#: Settings that may be 0 (a path without its tangent lines); the other numbers are positive.
NON_NEGATIVE_FIELDS = ("lead_in", "lead_out")


@dataclass(frozen=True)
class PaperSettings:
    """Settings of the paper's case (§6; defaults from docs/conventions.md).

    Parameters
    ----------
    amplitude, period : float
        ``A0`` and ``L`` of the sine (m).
    lead_in, lead_out : float
        Lengths of the tangent lines before and after the sine (m, >= 0).
    track_offset : float or None
        ``d = |AH|`` (m, > 0); ``None`` takes ``params.l5``.
    speed : float
        Steady speed of A (m/s).
    take_off, braking : float
        Ramp durations (s).
    samples : int
        Points of the uniform time grid (>= 3).
    layouts : tuple of Layout
    gammas : tuple of float
        Inclinations of the motion plane (rad, ``|gamma| < pi/2``).
    round_trip_tol : float
        CVODES tolerance of the round trip (see ``round_trip``).
    wheel_loads : {"paper", "dynamic"}
        The load model (module notes); ``"paper"`` reproduces the paper.
    """

    amplitude: float = 1.0
    period: float = 2.45
    lead_in: float = 0.5
    lead_out: float = 0.5
    track_offset: float | None = None
    speed: float = 0.3
    take_off: float = 1.0
    braking: float = 1.0
    samples: int = 2001
    layouts: tuple[Layout, ...] = (Layout.DRAGGING, Layout.PROPELLING)
    gammas: tuple[float, ...] = (math.pi / 24, 0.0)
    round_trip_tol: float = 1e-13
    wheel_loads: str = "paper"

    def __post_init__(self):
        object.__setattr__(self, "wheel_loads", parse_load_model(self.wheel_loads))
        for name in ("amplitude", "period", "speed", "take_off", "braking", "round_trip_tol",
                     "track_offset", "lead_in", "lead_out"):
            value = check_number(name, getattr(self, name), positive=name not in NON_NEGATIVE_FIELDS,
                                 non_negative=name in NON_NEGATIVE_FIELDS, required=name != "track_offset")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "samples", check_integer("samples", self.samples, minimum=3))
        layouts = tuple(Layout.parse(x) for x in self.layouts)
        if not layouts or len(set(layouts)) != len(layouts):
            raise ValueError(f"layouts must be distinct and at least one, got {self.layouts!r}")
        object.__setattr__(self, "layouts", layouts)
        gammas = tuple(check_inclination("gamma", g) for g in self.gammas)
        if not gammas or len(set(gammas)) != len(gammas):
            raise ValueError(f"gammas must be distinct and at least one, got {self.gammas!r}")
        object.__setattr__(self, "gammas", gammas)

    def path(self) -> Path:
        """The paper's path with these dimensions."""
        return paper_path(self.amplitude, self.period, self.lead_in, self.lead_out)

    def describe(self) -> dict:
        """A JSON-ready record of the settings."""
        return {"amplitude": self.amplitude, "period": self.period, "lead_in": self.lead_in,
                "lead_out": self.lead_out, "track_offset": self.track_offset, "speed": self.speed,
                "take_off": self.take_off, "braking": self.braking, "samples": int(self.samples),
                "layouts": [x.value for x in self.layouts], "gammas": list(self.gammas),
                "round_trip_tol": self.round_trip_tol, "wheel_loads": self.wheel_loads}

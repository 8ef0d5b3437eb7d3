"""Optimal velocity profiles along a path: transcription, problem, results."""

from .collocation import DEFAULT_SCHEME, SCHEME_NAMES, Collocation, Scheme
from .path_dynamics import PathDynamics
from .problem import OBJECTIVES, VelocityProfileProblem
from .result import OptimalProfile, Overshoot

__all__ = ["Collocation", "Scheme", "SCHEME_NAMES", "DEFAULT_SCHEME",
           "PathDynamics", "VelocityProfileProblem",
           "OBJECTIVES", "OptimalProfile", "Overshoot"]

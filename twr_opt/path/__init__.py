"""Paths and motion along them: geometry, routes, tracking with H, motion phases, inverse kinematics.

Builds on ``model`` only.
"""

from .clothoid import Clothoid
from .geometry import CircularArc, CurvatureJump, Line, Path, Segment, SineArc, paper_path
from .inverse_kinematics import Trajectory, inverse_kinematics
from .phases import PhaseProfile
from .route import Route
from .spline import CubicSegment
from .tracking import (
    GeometryProfile,
    NotTrackableError,
    PathTracking,
    RouteProfile,
    Trackability,
    check_trackable,
    route_profile,
)

__all__ = ["Segment", "Line", "SineArc", "CircularArc", "Clothoid", "CubicSegment", "Path", "CurvatureJump",
           "paper_path", "Route", "PathTracking", "GeometryProfile", "check_trackable", "Trackability",
           "NotTrackableError", "route_profile", "RouteProfile", "PhaseProfile", "Trajectory",
           "inverse_kinematics"]

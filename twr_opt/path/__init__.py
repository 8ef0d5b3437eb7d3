"""Paths and motion along them: geometry, tracking with H, motion phases, inverse kinematics.

Builds on ``model`` only.
"""

from .geometry import CircularArc, CurvatureJump, Line, Path, Segment, SineArc, paper_path
from .inverse_kinematics import Trajectory, inverse_kinematics
from .phases import PhaseProfile
from .tracking import GeometryProfile, PathTracking

__all__ = ["Segment", "Line", "SineArc", "CircularArc", "Path", "CurvatureJump", "paper_path",
           "PathTracking", "GeometryProfile", "PhaseProfile", "Trajectory", "inverse_kinematics"]

"""twr_opt: kinematics, dynamics and optimal motion of two-wheeled mobile robots.

After S. Noga, *Kinematics and dynamics of some selected two-wheeled mobile
robots*. Conventions: ``docs/conventions.md`` and the README.

The curated top level: what notebooks and scripts use, from the subpackages'
public names (``twr_opt.model``, ``twr_opt.path``, ``twr_opt.ocp``); the rest
lives in its layer (``docs/conventions.md``, "Layers").

- the robot: ``Robot``, ``RobotParams``, ``PARAM_NAMES``, ``Layout``,
  ``InverseDynamics``, ``ForwardDynamics``;
- paths and motion along them: ``paper_path``, ``Path``, ``Line``, ``SineArc``,
  ``CircularArc``, ``Route``, ``PathTracking``, ``inverse_kinematics``,
  ``Trajectory``;
- optimal velocity profiles: ``VelocityProfileProblem``, ``PathDynamics``,
  ``OptimalProfile``, ``OBJECTIVES``, ``LIMITS``, ``DEFAULT_LIMITS``.
"""

from .model import PARAM_NAMES, ForwardDynamics, InverseDynamics, Layout, Robot, RobotParams
from .ocp import DEFAULT_LIMITS, LIMITS, OBJECTIVES, OptimalProfile, PathDynamics, VelocityProfileProblem
from .path import (
    CircularArc,
    Line,
    Path,
    PathTracking,
    Route,
    SineArc,
    Trajectory,
    inverse_kinematics,
    paper_path,
)

__all__ = [
    # the robot
    "Robot", "RobotParams", "PARAM_NAMES", "Layout", "InverseDynamics", "ForwardDynamics",
    # paths and motion along them
    "paper_path", "Path", "Line", "SineArc", "CircularArc", "Route", "PathTracking",
    "inverse_kinematics", "Trajectory",
    # optimal velocity profiles
    "VelocityProfileProblem", "PathDynamics", "OptimalProfile", "OBJECTIVES", "LIMITS", "DEFAULT_LIMITS",
]
__version__ = "0.1.0"

"""The robot model: parameters, layouts, kinematics and Lagrangian dynamics as CasADi functions.

Lowest layer: imports nothing else of ``twr_opt``. Conventions:
``docs/conventions.md``.
"""

from .layout import Layout
from .params import PARAM_NAMES, RobotParams
from .robot import ForwardDynamics, InverseDynamics, Robot

__all__ = ["Layout", "RobotParams", "PARAM_NAMES", "Robot", "InverseDynamics", "ForwardDynamics"]

"""twr_opt: kinematics, dynamics and optimal motion of two-wheeled mobile robots.

After S. Noga, *Kinematics and dynamics of some selected two-wheeled mobile
robots*. Conventions: ``docs/conventions.md`` and the README.
"""

from .model.layout import Layout
from .model.params import PARAM_NAMES, RobotParams
from .model.robot import ForwardDynamics, InverseDynamics, Robot

__all__ = ["Layout", "RobotParams", "PARAM_NAMES", "Robot", "InverseDynamics", "ForwardDynamics"]
__version__ = "0.1.0"

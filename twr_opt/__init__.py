"""twr_opt: kinematics, dynamics and optimal motion of two-wheeled mobile robots.

After S. Noga, *Kinematics and dynamics of some selected two-wheeled mobile
robots*. Conventions: ``MODEL.md`` and the README.
"""

from .layout import Layout
from .params import PARAM_NAMES, RobotParams
from .robot import ForwardDynamics, InverseDynamics, Robot

__all__ = ["Layout", "RobotParams", "PARAM_NAMES", "Robot", "InverseDynamics", "ForwardDynamics"]
__version__ = "0.1.0"

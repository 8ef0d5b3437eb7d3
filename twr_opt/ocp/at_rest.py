"""The robot held at rest along its path: what every motion needs at its ends and where it is slow.

Every profile starts and ends at rest, and a slow one passes close to rest
anywhere; a limit below what holding the robot needs somewhere on the path
refuses a problem before any solve (``VelocityProfileProblem``, ``ConicMinTime``).
"""

from __future__ import annotations

import numpy as np

from ..drive.envelope import holding_message
from .path_dynamics import PathDynamics

__all__ = ["RestLoads", "HOLD_SAMPLES", "holding_torque_refusal"]

HOLD_SAMPLES = 401  # evenly spaced in p, the grid's nodes added


class RestLoads:
    """The full model at rest (``dp = ddp = 0``) at ``p`` (``HOLD_SAMPLES`` and the nodes),
    kept for the last slope and design asked: a sweep re-solves one of them many times."""

    def __init__(self, dynamics: PathDynamics, p_nodes):
        self.dynamics = dynamics
        self.p = np.unique(np.r_[np.linspace(0.0, dynamics.p_end, HOLD_SAMPLES), np.asarray(p_nodes)])
        self._last: tuple | None = None

    def __call__(self, gamma: float, params: np.ndarray) -> dict[str, np.ndarray]:
        """``PathDynamics.evaluate`` at rest at ``p``, on the slope ``gamma`` (rad), for ``params``."""
        key = (float(gamma), np.asarray(params, dtype=float).tobytes())
        if self._last is None or self._last[0] != key:
            zero = np.zeros_like(self.p)
            self._last = (key, self.dynamics.evaluate(self.p, zero, zero, gamma, params))
        return self._last[1]


def holding_torque_refusal(p: np.ndarray, out: dict, values: dict) -> tuple[str, str] | None:
    """``(status, message)`` when holding the robot at rest somewhere on the path needs
    more torque than ``values``' torque limit, or than its drive (``drive_params``) gives;
    else None. ``out``: the loads at rest at the samples ``p`` (``RestLoads``)."""
    need = np.maximum(np.abs(out["M1"]), np.abs(out["M2"]))
    k = int(np.argmax(need))
    if "torque_limit" in values and need[k] > values["torque_limit"]:
        return "infeasible_torque_limit", (f"torque limit {values['torque_limit']:g} N m is below the "
                                           f"{need[k]:.4g} N m needed to hold the robot at rest at "
                                           f"p = {p[k]:.4g} (gravity and rolling resistance)")
    if "drive_params" in values:
        message = holding_message(values["drive_params"], need[k], f"rest at p = {p[k]:.4g}")
        if message is not None:
            return "infeasible_drive", message
    return None

"""Audit of the derived model against the paper's printed eqs. (19)/(25)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.layout import Layout
from ..model.params import RobotParams
from ..model.robot import Robot
from .equations import build_paper_residuals

__all__ = ["AuditResult", "audit_layout", "random_states"]


@dataclass(frozen=True)
class AuditResult:
    """Largest relative residual of the printed equations over ``n_states``."""

    layout: Layout
    n_states: int
    max_relative_residual: float
    max_absolute_residual: float


def random_states(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """States over the full circle with rates of realistic size, |gamma| <= pi/6."""
    rng = np.random.default_rng(seed)
    return dict(beta=rng.uniform(-np.pi, np.pi, n), dbeta=rng.uniform(-3, 3, n),
                ddbeta=rng.uniform(-10, 10, n), dalpha=rng.uniform(-10, 10, n),
                ddalpha=rng.uniform(-20, 20, n), gamma=rng.uniform(-np.pi / 6, np.pi / 6, n))


def audit_layout(params: RobotParams, layout: Layout | str, n: int = 1000,
                 seed: int = 0) -> AuditResult:
    """Residuals of eq. (19) or (25) at the derived inverse dynamics.

    The relative residual of a line divides by the largest term magnitude of
    the problem (torques and multipliers, at least 1), per state.
    """
    robot = Robot(params, layout, wheel_loads="paper")  # eqs. (18)/(24), as printed
    s = random_states(n, seed)
    out = robot.inverse_dynamics(**s)
    residual_fn = build_paper_residuals(robot.layout).map(n)
    res = np.asarray(residual_fn(s["beta"][None], s["dbeta"][None], s["ddbeta"][None],
                                 s["dalpha"][None], s["ddalpha"][None], s["gamma"][None],
                                 out.M1[None], out.M2[None], out.lam1[None], out.lam2[None],
                                 np.tile(params.vector()[:, None], (1, n))))
    scale = np.maximum(1.0, np.max(np.abs([out.M1, out.M2, out.lam1, out.lam2]), axis=0))
    return AuditResult(robot.layout, n, float(np.max(np.abs(res) / scale)),
                       float(np.max(np.abs(res))))

"""Inverse kinematics along a path with the paper's motion phases (§6.1).

The state ``(p, x_A, y_A, beta, psi, alpha1, alpha2, alpha3)`` is integrated
in time with CVODES: ``dp/dt = v_A(t)/c(p, beta)``, A moves along its
heading (eq. 1), the heading turns so that H stays on the path, the bracket
and the wheels turn by eqs. (4)-(5) or (9)-(10). ``x_A, y_A`` come from eq. (1),
not from the path, so ``H = A + d e(beta)`` lying on the path is a check.
Accelerations come from the exact expressions (AD), never from differences.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import casadi as ca
import numpy as np

from ..model.symbols import e
from .phases import PhaseProfile
from .tracking import PathTracking

__all__ = ["Trajectory", "inverse_kinematics", "KINEMATIC_COLUMNS"]

KINEMATIC_COLUMNS = ("t", "p", "x_A", "y_A", "x_H", "y_H", "beta", "dbeta", "ddbeta", "psi", "dpsi",
                     "alpha1", "alpha2", "alpha3", "dalpha1", "dalpha2", "dalpha3", "v_A", "dv_A")


@dataclass(frozen=True)
class Trajectory:
    """Time histories of the motion, arrays of shape (n,), SI units.

    ``t`` (s), ``p`` path parameter, positions (m), angles (rad), rates
    (rad/s), ``ddbeta`` (rad/s^2), ``v_A`` (m/s), ``dv_A`` (m/s^2); ``dp``
    and ``ddp`` the path-parameter rate and acceleration.
    """

    t: np.ndarray
    p: np.ndarray
    x_A: np.ndarray
    y_A: np.ndarray
    x_H: np.ndarray
    y_H: np.ndarray
    beta: np.ndarray
    dbeta: np.ndarray
    ddbeta: np.ndarray
    psi: np.ndarray
    dpsi: np.ndarray
    alpha1: np.ndarray
    alpha2: np.ndarray
    alpha3: np.ndarray
    dalpha1: np.ndarray
    dalpha2: np.ndarray
    dalpha3: np.ndarray
    v_A: np.ndarray
    dv_A: np.ndarray
    dp: np.ndarray
    ddp: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def columns(self) -> dict[str, np.ndarray]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def inverse_kinematics(tracking: PathTracking, speed: float = 0.3, take_off: float = 1.0,
                       braking: float = 1.0, n: int = 2001, tol: float = 1e-12
                       ) -> tuple[Trajectory, PhaseProfile]:
    """Inverse kinematics of the paper's case.

    Parameters
    ----------
    tracking : PathTracking
        Path, robot and tracked point.
    speed, take_off, braking : float
        Steady speed of A (m/s) and ramp durations (s).
    n : int
        Samples on a uniform time grid (the paper's figures: >= 2000).
    tol : float
        CVODES relative and absolute tolerance.

    Returns
    -------
    Trajectory, PhaseProfile
    """
    if n < 2:
        raise ValueError(f"the number of samples must be at least 2, got {n}")
    distance = float(tracking.geometry(n=max(n, 2001), tol=tol).s_A[-1])
    profile = PhaseProfile(distance, speed, take_off, braking)
    g = tracking.functions["geometry"]

    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 8)  # p, x_A, y_A, beta, psi, alpha1, alpha2, alpha3
    p, beta, psi = x[0], x[3], x[4]
    v, _ = profile.expressions(t)
    dbeta_dp, c, dpsi_dp, da1, da2, da3, _, _ = g(p, beta, psi)
    dp = v / c
    ode = ca.vertcat(dp, v * e(beta), dp * ca.vertcat(dbeta_dp, dpsi_dp, da1, da2, da3))
    grid = np.linspace(0.0, profile.duration, n)
    integrator = ca.integrator("inverse_kinematics", "cvodes", {"t": t, "x": x, "ode": ode}, 0.0,
                               grid[1:], {"abstol": tol, "reltol": tol, "max_num_steps": 200000})
    start = tracking.path.start - tracking.d * np.array([np.cos(tracking.initial_heading),
                                                        np.sin(tracking.initial_heading)])
    x0 = np.array([0.0, start[0], start[1], tracking.initial_heading, 0, 0, 0, 0])
    xs = np.hstack([x0[:, None], np.asarray(integrator(x0=x0)["xf"])])
    p_s, xA, yA, beta_s, psi_s, a1, a2, a3 = xs

    v_s, a_s, _ = profile.evaluate(grid)
    geo = [np.asarray(o).ravel() for o in g.map(n)(p_s[None], beta_s[None], psi_s[None])]
    dbeta_dp_s, c_s, dpsi_dp_s, da1_s, da2_s, da3_s, ddbeta_dp2_s, dc_dp_s = geo
    dp_s = v_s / c_s
    # d/dt (v / c) with c = c(p(t)) along the solution.
    ddp_s = (a_s - dc_dp_s * dp_s**2) / c_s
    d = tracking.d
    return Trajectory(
        t=grid, p=p_s, x_A=xA, y_A=yA,
        x_H=xA + d * np.cos(beta_s), y_H=yA + d * np.sin(beta_s),
        beta=beta_s, dbeta=dbeta_dp_s * dp_s, ddbeta=ddbeta_dp2_s * dp_s**2 + dbeta_dp_s * ddp_s,
        psi=psi_s, dpsi=dpsi_dp_s * dp_s,
        alpha1=a1, alpha2=a2, alpha3=a3,
        dalpha1=da1_s * dp_s, dalpha2=da2_s * dp_s, dalpha3=da3_s * dp_s,
        v_A=v_s, dv_A=a_s, dp=dp_s, ddp=ddp_s), profile

"""A time-optimal reference by TOPP-RA, fed the same path and dynamics.

TOPP-RA (Pham and Pham, 2018; the ``toppra`` package, a test-only
dependency) finds the time-optimal parameterisation of a fixed path under
constraints of the second-order form ``a(s) sdd + b(s) sd^2 + c(s) = w``,
``F w <= g``. Our robot on its path is exactly that (docs/conventions.md): the path is
a one-dimensional "joint" ``q = p`` (the identity, ``q' = 1``, ``q'' = 0``),
the inverse dynamics ``inv_dyn(q, qd, qdd) -> (M1, M2)`` is
``PathDynamics.function`` at ``(p, dp, ddp)`` with the exact heading
``beta_of(p)``, and the torque limit is ``|M_i| <= torque_limit``. The wheel
rates are linear in ``dp`` (``dalpha_i = dalpha_i/dp (p) dp``), so the
wheel-speed limit is a path-velocity limit
``dp <= wheel_speed_limit / max_i |dalpha_i/dp|(p)``
(``JointVelocityConstraintVarying``).

TOPP-RA takes the path acceleration constant between its grid points and
imposes the constraints at the grid points (``"interpolation"`` also at the
end of each step, its more accurate discretisation); the duration is
``sum 2 ds / (sd_k + sd_k+1)`` over the grid. Here it is a reference for
``VelocityProfileProblem`` with the min-time objective, not a solver of the
toolkit: ``import toppra`` happens inside ``topp_min_time``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .path_dynamics import PathDynamics

__all__ = ["ToppReference", "topp_min_time", "TOPP_INSTALL_HINT"]

TOPP_INSTALL_HINT = "the TOPP-RA reference needs the toppra package: pip install 'toppra>=0.6.2'"
_DISCRETISATIONS = ("interpolation", "collocation")


@dataclass(frozen=True)
class ToppReference:
    """TOPP-RA's time-optimal profile, or why there is none.

    Attributes
    ----------
    success : bool
    status : str
        TOPP-RA's return code.
    duration : float
        Optimal ``T`` (s); NaN on failure.
    gridpoints : int
        Number of grid points of ``p`` used (uniform on ``[0, p_end]``).
    discretization : str
    setup_time : float
        Wall time (s) of the constraint coefficients and the algorithm's set-up
        (``inv_dyn`` is called three times per grid point).
    solve_time : float
        Wall time (s) of ``compute_parameterization`` (the two passes).
    p : ndarray (n,)
        Grid points.
    dp : ndarray (n,)
        Path velocity at the grid points (1/s); empty on failure.
    ddp : ndarray (n - 1,)
        Path acceleration on each step (1/s^2), constant over the step.
    t : ndarray (n,)
        Time at the grid points (s).
    """

    success: bool
    status: str
    duration: float
    gridpoints: int
    discretization: str
    setup_time: float
    solve_time: float
    p: np.ndarray = field(repr=False)
    dp: np.ndarray = field(repr=False)
    ddp: np.ndarray = field(repr=False)
    t: np.ndarray = field(repr=False)

    @property
    def total_time(self) -> float:
        """Set-up and solve (s): what a user waits for."""
        return self.setup_time + self.solve_time


def _import_toppra():
    try:
        import toppra
        import toppra.algorithm
        import toppra.constraint
    except ImportError as exc:
        raise ValueError(f"{TOPP_INSTALL_HINT} ({exc})") from None
    return toppra


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


def topp_min_time(dynamics: PathDynamics, gamma: float, torque_limit: float,
                  wheel_speed_limit: float, gridpoints: int = 1001, params: np.ndarray | None = None,
                  discretization: str = "interpolation") -> ToppReference:
    """Rest-to-rest time-optimal motion along ``dynamics``' path by TOPP-RA.

    Parameters
    ----------
    dynamics : PathDynamics
    gamma : float
        Inclination (rad).
    torque_limit : float
        ``|M1|, |M2| <= torque_limit`` (N m).
    wheel_speed_limit : float
        ``|dalpha1|, |dalpha2| <= wheel_speed_limit`` (rad/s).
    gridpoints : int
        Grid points of ``p``, uniform on ``[0, p_end]`` (>= 3).
    params : ndarray, optional
        Robot parameter vector (``RobotParams.vector()``); default the tracking's.
    discretization : {"interpolation", "collocation"}
        TOPP-RA's discretisation of the torque constraint.

    Raises
    ------
    ValueError
        Invalid arguments, or ``toppra`` not installed (with the install hint).
    """
    toppra = _import_toppra()
    if not (isinstance(gamma, (int, float, np.integer, np.floating)) and np.isfinite(gamma)
            and abs(gamma) < np.pi / 2):
        raise ValueError(f"gamma must be a finite angle in (-pi/2, pi/2), got {gamma!r}")
    torque_limit = _positive("torque_limit", torque_limit)
    wheel_speed_limit = _positive("wheel_speed_limit", wheel_speed_limit)
    if isinstance(gridpoints, bool) or not isinstance(gridpoints, (int, np.integer)) or gridpoints < 3:
        raise ValueError(f"gridpoints must be an integer >= 3, got {gridpoints!r}")
    if discretization not in _DISCRETISATIONS:
        raise ValueError(f"discretization must be one of {', '.join(_DISCRETISATIONS)}, "
                         f"got {discretization!r}")
    params = dynamics.tracking.params.vector() if params is None else np.asarray(params, dtype=float)
    constraint = toppra.constraint

    clock = time.perf_counter()
    grid = np.linspace(0.0, dynamics.p_end, int(gridpoints))
    torques = _torque_function(dynamics, float(gamma), params)

    def inv_dyn(q, qd, qdd):
        return np.asarray(torques(q[0], qd[0], qdd[0])).ravel()

    # |M_i| <= limit as F w <= g with w = (M1, M2).
    F = np.vstack([np.eye(2), -np.eye(2)])
    g = np.full(4, torque_limit)
    scheme = (constraint.DiscretizationType.Interpolation if discretization == "interpolation"
              else constraint.DiscretizationType.Collocation)
    torque = constraint.SecondOrderConstraint(inv_dyn, lambda _q: F, lambda _q: g, dof=1,
                                   discretization_scheme=scheme)
    # The wheel rates per unit of dp on a fine grid (the velocity limit is
    # asked for at the grid points only; np.interp is exact there).
    rates = dynamics.evaluate(grid, np.ones_like(grid), np.zeros_like(grid), float(gamma), params)
    dp_max = wheel_speed_limit / np.maximum(np.abs(rates["dalpha1"]), np.abs(rates["dalpha2"]))

    def vlim(s):
        v = float(np.interp(s, grid, dp_max))
        return np.array([[-v, v]])

    speed = constraint.JointVelocityConstraintVarying(vlim)
    knots = grid[[0, len(grid) // 2, -1]]
    path = toppra.SplineInterpolator(knots, knots[:, None])  # q(p) = p: one joint, linear
    algorithm = toppra.algorithm.TOPPRA([torque, speed], path, gridpoints=grid,
                                        solver_wrapper="seidel")
    setup_time = time.perf_counter() - clock
    clock = time.perf_counter()
    sdd, sd, _ = algorithm.compute_parameterization(0.0, 0.0)
    solve_time = time.perf_counter() - clock
    status = str(algorithm.problem_data.return_code.value)
    ok = (sd is not None and algorithm.problem_data.return_code.name == "Ok"
          and np.all(np.isfinite(sd)))
    if not ok:
        empty = np.array([])
        return ToppReference(False, status, float("nan"), int(gridpoints), discretization,
                             setup_time, solve_time, grid, empty, empty, empty)
    sd = np.asarray(sd, dtype=float)
    steps = 2.0 * np.diff(grid) / (sd[:-1] + sd[1:])  # constant sdd on each step
    t = np.r_[0.0, np.cumsum(steps)]
    return ToppReference(True, status, float(t[-1]), int(gridpoints), discretization, setup_time,
                         solve_time, grid, sd, np.asarray(sdd, dtype=float), t)


def _torque_function(dynamics: PathDynamics, gamma: float, params: np.ndarray) -> ca.Function:
    """``(p, dp, ddp) -> [M1; M2]`` with the exact heading ``beta_of(p)`` and bracket
    angle ``psi_of(p)`` (splines)."""
    p, dp, ddp = ca.MX.sym("p"), ca.MX.sym("dp"), ca.MX.sym("ddp")
    beta, psi = dynamics.splines["beta"](p), dynamics.splines["psi"](p)
    out = dynamics.function(p, dp, ddp, beta, psi, gamma, ca.DM(params))
    return ca.Function("topp_inv_dyn", [p, dp, ddp], [ca.vertcat(out[0], out[1])],
                       ["p", "dp", "ddp"], ["M"])

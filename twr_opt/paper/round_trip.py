"""Round trip: the inverse-dynamics torques fed back to the forward dynamics.

One CVODES integrator carries two systems side by side:

- the *reference* kinematics, the same ODE as ``inverse_kinematics``
  (``dp/dt = v_A(t)/c(p, beta)``, ``dbeta/dt = dbeta/dp * dp/dt``), which
  fixes the reference motion at every instant, and from it the torques
  ``M1, M2`` of the inverse dynamics (eqs. 19/25, derived);
- the *simulated* robot ``q = (x_A, y_A, beta, alpha)`` with rates
  ``(dbeta, dalpha)``, driven open loop by those torques through the forward
  dynamics, A moving along its heading (eq. 1).

Both use the load model of the case (``wheel_loads``): the paper's, eqs.
(18)/(24), or the loads from the dynamics, which place the caster's contact
by the bracket angle ``psi``; then both systems carry ``psi`` as a state too,
the reference by the same ODE as ``inverse_kinematics`` (``dpsi/dp`` of the
geometry), the simulated robot by its own rates (eqs. 4/9). The inclination
is ``gamma`` where the path sets none, or a ``Route`` segment's own, taken at
the reference's path parameter for both systems.

If the inverse and the forward dynamics agree, the simulated point
``H = A + d e(beta)`` stays on the path up to the integration error, which
the open-loop motion may amplify: on an inclined plane the propelling robot
heading uphill is unstable in heading (its centre of mass ahead of the axle
tips it downhill, growth rate ``sqrt(m4 g l2 sin(gamma) cos(beta) / I)``,
about 1.3/s with the paper's table at ``gamma = pi/24``), so its round trip
needs a tight tolerance. The dragging robot's heading is unstable on any curve, level or
not (its centre of mass behind the axle), at a rate proportional to the speed: 0.39/s at
0.3 m/s with the paper's table, twice that at 0.6 m/s. Over a long route either would carry
an integration error of 1e-13 past any tolerance (a 92 s warehouse route: 13.6 m), so the
simulated robot restarts from the reference's state (H on the path, the reference's heading,
rates and bracket angle) every ``WINDOW_S`` seconds: each window checks the torques anew, the
amplification within one stays bounded. A model that disagrees with itself still leaves the
path by centimetres within a window (a robot 10 % heavier: by more than 1 cm).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.params import RobotParams
from ..model.robot import Robot
from ..path.geometry import Path
from ..path.phases import PhaseProfile
from ..path.route import Route
from ..path.tracking import PathTracking
from ..util.checks import check_number

__all__ = ["RoundTrip", "RoundTripResult", "WINDOW_S", "distance_to_path"]

#: Seconds of motion after which the simulated robot restarts from the reference's state: the
#: paper's run (19.1 s) takes two windows; at a growth rate of 1.3/s one amplifies an error by 4e5.
WINDOW_S = 10.0


@dataclass(frozen=True)
class RoundTripResult:
    """Open-loop simulation under the inverse-dynamics torques.

    Arrays of shape (n,) on the time grid ``t`` (s): the simulated
    ``x_A, y_A`` (m), ``beta`` (rad), ``dbeta`` (rad/s), ``alpha`` and
    ``dalpha`` (formative wheel, rad, rad/s), ``psi`` (rad, the bracket; in
    the dynamic load model, else the reference's), the simulated tracked point
    ``x_H, y_H`` (m) and its ``path_distance`` from the path (m).

    ``max_path_distance`` (m) is the figure of merit; ``max_heading_error``
    (rad) the largest ``|beta_sim - beta_ref|``; ``reference_mismatch`` the
    largest difference between the path parameter of the integrated reference
    and the trajectory the torques were computed for (so the torques fed are
    those of the trajectory up to it). ``tol`` the CVODES tolerance,
    ``steps`` its step count (all windows), ``solve_time`` (s); ``window`` (s) the longest
    stretch simulated from one restart, ``restarts`` the times (s) the simulated robot was
    put back on the reference's state.
    """

    gamma: float
    t: np.ndarray
    x_A: np.ndarray
    y_A: np.ndarray
    beta: np.ndarray
    dbeta: np.ndarray
    alpha: np.ndarray
    dalpha: np.ndarray
    psi: np.ndarray
    x_H: np.ndarray
    y_H: np.ndarray
    path_distance: np.ndarray
    max_path_distance: float
    max_heading_error: float
    reference_mismatch: float
    tol: float
    steps: int
    solve_time: float
    window: float
    restarts: tuple[float, ...]


class RoundTrip:
    """The round-trip integrator of one robot on one path and time law.

    Built once; ``gamma`` is a parameter of the integrator, so each
    inclination is one more call, not one more build.

    Parameters
    ----------
    tracking : PathTracking
        Path, robot parameters, layout and tracked point ``d``.
    profile : PhaseProfile
        The time law ``v_A(t)`` of the reference motion.
    t : array of shape (n,)
        Output grid (s), starting at 0.
    tol : float
        CVODES relative and absolute tolerance.
    plant : RobotParams, optional
        Parameters of the simulated robot, if not those the torques were
        computed for (``tracking.params``): a model-mismatch study, and the
        proof that the check has teeth.
    wheel_loads : {"paper", "dynamic"}
        The load model of both systems (``Robot``).
    window : float
        Seconds of motion simulated from one restart (``WINDOW_S``): a window ends at the
        first grid time at least this long after it began.
    """

    def __init__(self, tracking: PathTracking, profile: PhaseProfile, t: np.ndarray,
                 tol: float = 1e-13, plant: RobotParams | None = None, wheel_loads: str = "paper",
                 window: float = WINDOW_S):
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size < 2 or t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ValueError("the round-trip grid must be increasing, start at 0 and have >= 2 points")
        if not check_number("round-trip tolerance", tol, positive=True) < 1e-3:
            raise ValueError(f"round-trip tolerance must be in (0, 1e-3), got {tol!r}")
        self.tracking, self.profile, self.t, self.tol = tracking, profile, t, float(tol)
        self.robot = Robot(tracking.params, tracking.layout, wheel_loads=wheel_loads)
        self.wheel_loads = self.robot.wheel_loads
        self.plant = self.robot if plant is None else Robot(plant, tracking.layout, wheel_loads=wheel_loads)
        self.window = check_number("round-trip window", window, positive=True)
        self.windows = _windows(t, self.window)
        dae = self._build()
        options = {"abstol": self.tol, "reltol": self.tol, "max_num_steps": 1_000_000}
        self.integrators = [ca.integrator(f"round_trip_{k}", "cvodes", dae, t[i0], t[i0 + 1:i1 + 1], options)
                            for k, (i0, i1) in enumerate(self.windows)]

    def _build(self) -> dict:
        r, r_plant = self.tracking.params.r, self.plant.params.r
        inverse = self.robot.bound("inverse_dynamics")
        forward = self.plant.bound("forward_dynamics")
        geometry = self.tracking.functions["geometry"]
        dynamic = self.wheel_loads == "dynamic"

        t, gamma0 = ca.SX.sym("t"), ca.SX.sym("gamma")
        # p, beta_ref, psi_ref | x_A, y_A, beta, dbeta, alpha, dalpha, psi
        x = ca.SX.sym("x", 10)
        p, beta_ref, psi_ref = x[0], x[1], x[2]
        beta, dbeta, dalpha, psi = x[5], x[6], x[8], x[9]  # x_A, y_A, alpha are cyclic
        gamma = _grade(self.tracking.path, p, gamma0)

        # Reference: the ODE of inverse_kinematics.
        v, a = self.profile.expressions(t)
        dbeta_dp, c, dpsi_dp, _, _, _, ddbeta_dp2, dc_dp = geometry(p, beta_ref, psi_ref)
        dp = v / c
        ddp = (a - dc_dp * dp**2) / c
        dbeta_ref = dbeta_dp * dp
        ddbeta_ref = ddbeta_dp2 * dp**2 + dbeta_dp * ddp
        args = (beta_ref, dbeta_ref, ddbeta_ref, v / r, a / r, gamma) + ((psi_ref,) if dynamic else ())
        M1, M2, *_ = inverse(*args)

        # Simulation: open loop under M1, M2.
        ddbeta, ddalpha, *_ = forward(beta, dbeta, dalpha, M1, M2, gamma, *((psi,) if dynamic else ()))
        dpsi = self.plant.bound("rates")(beta, dbeta, r_plant * dalpha, psi)[0] if dynamic else dpsi_dp * dp
        ode = ca.vertcat(dp, dbeta_ref, dpsi_dp * dp,
                         r_plant * dalpha * ca.cos(beta), r_plant * dalpha * ca.sin(beta),
                         dbeta, ddbeta, dalpha, ddalpha, dpsi)
        return {"t": t, "x": x, "p": gamma0, "ode": ode}

    def _restart(self, x: np.ndarray, t: float) -> np.ndarray:
        """The state ``x`` with the simulated robot put back on the reference's at time ``t``:
        H at ``P(p)``, the reference's heading, its rates and bracket angle (``alpha`` kept)."""
        p, beta, psi = (float(v) for v in x[:3])
        dbeta_dp, c, *_ = (float(v) for v in self.tracking.functions["geometry"](p, beta, psi))
        v = float(self.profile.evaluate(np.array([t]))[0][0])
        H = self.tracking.path.sample(np.array([p]))["P"][0]
        A = H - self.tracking.d * np.array([np.cos(beta), np.sin(beta)])
        dalpha = v / self.plant.params.r
        return np.array([p, beta, psi, A[0], A[1], beta, dbeta_dp * v / c, x[7], dalpha, psi])

    def run(self, gamma: float, p_reference: np.ndarray | None = None) -> RoundTripResult:
        """Simulate at inclination ``gamma`` (rad).

        ``p_reference`` (n,), the path parameter of the trajectory the torques
        were computed for, only serves to report ``reference_mismatch``.
        """
        tracking = self.tracking
        beta0 = tracking.initial_heading
        start = tracking.path.start - tracking.d * np.array([np.cos(beta0), np.sin(beta0)])
        # The same initial state as the reference: at rest, aligned, H at the path start.
        x0 = np.array([0.0, beta0, 0.0, start[0], start[1], beta0, 0.0, 0.0, 0.0, 0.0])
        clock = time.perf_counter()
        blocks, state, steps = [x0[:, None]], x0, 0
        for (i0, _), integrator in zip(self.windows, self.integrators, strict=True):
            if i0 > 0:
                state = self._restart(blocks[-1][:, -1], self.t[i0])
            try:
                blocks.append(np.asarray(integrator(x0=state, p=float(gamma))["xf"]))
            except RuntimeError as exc:
                first = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
                raise ValueError(f"the round-trip simulation failed at gamma = {gamma:g}, "
                                 f"t = {self.t[i0]:g} s ({first})") from None
            steps += int(integrator.stats().get("nsteps", 0))
        solve_time = time.perf_counter() - clock
        xs = np.hstack(blocks)
        p, beta_ref, _, x_A, y_A, beta, dbeta, alpha, dalpha, psi = xs
        d = tracking.d
        x_H, y_H = x_A + d * np.cos(beta), y_A + d * np.sin(beta)
        distance, _ = distance_to_path(tracking.path, np.column_stack([x_H, y_H]), p)
        mismatch = float("nan") if p_reference is None else float(np.max(np.abs(p - p_reference)))
        return RoundTripResult(
            gamma=float(gamma), t=self.t, x_A=x_A, y_A=y_A, beta=beta, dbeta=dbeta,
            alpha=alpha, dalpha=dalpha, psi=psi, x_H=x_H, y_H=y_H, path_distance=distance,
            max_path_distance=float(np.max(distance)),
            max_heading_error=float(np.max(np.abs(beta - beta_ref))),
            reference_mismatch=mismatch, tol=self.tol, steps=steps, solve_time=solve_time,
            window=max(float(self.t[i1] - self.t[i0]) for i0, i1 in self.windows),
            restarts=tuple(float(self.t[i0]) for i0, _ in self.windows[1:]))


def _windows(t: np.ndarray, window: float) -> list[tuple[int, int]]:
    """Index pairs ``(i0, i1)`` of the grid ``t``: each window from ``t[i0]`` to ``t[i1]``, the
    first grid time at least ``window`` after ``t[i0]`` (or the last), one after another."""
    windows, i0 = [], 0
    while i0 < t.size - 1:
        i1 = min(int(np.searchsorted(t, t[i0] + window, side="left")), t.size - 1)
        windows.append((i0, max(i1, i0 + 1)))
        i0 = windows[-1][1]
    return windows


def _grade(path: Path, p, gamma):
    """The inclination at ``p`` (SX): a ``Route`` segment's own, else ``gamma``."""
    own = getattr(path, "gammas", None) if isinstance(path, Route) else None
    if not own or all(g is None for g in own):
        return gamma
    grade = gamma if own[-1] is None else ca.SX(own[-1])
    for k in range(len(own) - 2, -1, -1):  # a joint belongs to the segment after it
        grade = ca.if_else(p < float(path.breakpoints[k + 1]), gamma if own[k] is None else own[k], grade)
    return grade


def distance_to_path(path: Path, points: np.ndarray, p_guess: np.ndarray,
                     iterations: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) of ``points`` (n, 2) from ``path`` and the foot parameters (n,).

    Newton steps on ``(X - P(p)) . P'(p) = 0`` from ``p_guess`` (a nearby
    parameter, e.g. the reference's), kept within ``[0, p_end]`` (the path is
    finite: beyond an end the distance is to the end point).
    """
    points = np.asarray(points, dtype=float)
    p = np.clip(np.asarray(p_guess, dtype=float).copy(), 0.0, path.p_end)
    for _ in range(iterations):
        g = path.sample(p)
        delta = points - g["P"]
        f = np.sum(delta * g["dP"], axis=1)
        df = -np.sum(g["dP"] ** 2, axis=1) + np.sum(delta * g["ddP"], axis=1)
        # Far from the foot df may lose its sign; fall back to a Gauss-Newton step.
        df = np.where(df < 0, df, -np.sum(g["dP"] ** 2, axis=1))
        p = np.clip(p - f / df, 0.0, path.p_end)
    return np.linalg.norm(points - path.sample(p)["P"], axis=1), p

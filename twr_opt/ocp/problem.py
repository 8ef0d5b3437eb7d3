"""Optimal velocity profiles along a fixed path: min-torque, min-time, time-energy.

Formulation. The state is ``(p, dp/dt)``, the control ``d2p/dt2``. The
heading is not a state: following the path with ``H`` fixes ``beta(p)`` by
the geometry (docs/conventions.md), so every output of the inverse dynamics is
``A(p) ddp + B(p) dp^2 + Cc(p) cos(gamma) + Cs(p) sin(gamma)`` with
coefficient functions of the path and the design only (``path_model.py``).
The interval boundaries sit at fixed values of ``p``, evenly spaced within
each path segment, and the interval *durations* are the decision variables:
the grid follows the path, not the clock. (With a uniform time grid the
nodes slide along the path as the speed profile changes; on a slope the
min-torque optimum lingers where holding the robot is cheap, and IPOPT then
needed hundreds of iterations or failed.)

Min-torque may also wait at rest at either end of the path, for durations
that are variables too (``dwell``; the wait costs the holding torques). On a
slope the optimum does wait, seconds at the start where holding the robot is
cheap; without the wait a grid fixed in ``p`` can only crawl through its first
interval instead, and the objective converged at first order in ``N``.

At the nodes the coefficients are numbers computed by the full model, so the
trapezoidal scheme, whose points are the nodes, sees the dynamics exactly and
its NLP is small and cheap. Points inside an interval (Hermite-Simpson,
Legendre, Radau) have a variable ``p``: there the coefficients are polynomials
in ``p`` per interval, of the least degree that meets ``MODEL_TOLERANCE``;
each result reports what that missed (``model_error``).

The structure (objective, scheme, grid, which limits exist) is fixed when the
problem is built; the numbers sweeps change (``gamma``, ``T``, limit values,
weight, friction coefficient, robot parameters) are parameters, so one
problem is solved again and again, warm.
"""

from __future__ import annotations

import time
from functools import cached_property

import casadi as ca
import numpy as np

from ..model.params import RobotParams
from ..path.inverse_kinematics import inverse_kinematics
from .collocation import DEFAULT_SCHEME, Collocation, Scheme
from .histories import motion_histories
from .path_dynamics import PathDynamics
from .path_model import PathModel, path_nodes
from .result import OptimalProfile, Overshoot

__all__ = ["VelocityProfileProblem", "OBJECTIVES"]

OBJECTIVES = ("min-torque", "min-time", "time-energy")

# bound_relax_factor 0: IPOPT's default lets a bound slip by 1e-8, and an inactive
# wait then ends a hair below zero, giving the motion time the problem does not have.
IPOPT_DEFAULTS = {"print_level": 0, "sb": "yes", "tol": 1e-9, "acceptable_tol": 1e-6,
                  "bound_relax_factor": 0.0, "max_iter": 300, "mu_strategy": "adaptive"}
# Warm starts from the previous optimum: as it is (pushes 1e-9, barrier 1e-7) for
# the time objectives; a little inside the bounds at a moderate barrier for
# min-torque, where a small change of gamma moves the wait: 14 iterations the
# first way, 4-5 the second (the time objectives: 2-3 against 4-6; bench_ocp.py).
_WARM = {push: {"warm_start_init_point": "yes", "warm_start_bound_push": push,
                "warm_start_bound_frac": push, "warm_start_slack_bound_push": push,
                "warm_start_slack_bound_frac": push, "warm_start_mult_bound_push": push,
                "mu_init": mu} for push, mu in ((1e-9, 1e-7), (1e-3, 1e-2))}
# Degrees tried for the per-interval polynomials of the dynamics, and what they
# must meet (PathModel.check, relative): degree 5 does at N = 200 on the paper's path.
MODEL_DEGREES = range(4, 13)
MODEL_TOLERANCE = 1e-9
_H_MIN = 1e-4  # s, shortest interval: keeps the durations away from zero


class VelocityProfileProblem:
    """A velocity-profile optimisation, built once, solved many times.

    Parameters
    ----------
    dynamics : PathDynamics
        The robot on its path.
    objective : {"min-torque", "min-time", "time-energy"}
        ``int (M1^2 + M2^2) dt`` at fixed ``T``; ``T``; or ``T + w int (M1^2 + M2^2) dt``.
    scheme : str
        Collocation scheme (``collocation.SCHEME_NAMES``).
    intervals : int
        ``N``.
    torque_limit, wheel_speed_limit, friction : bool
        Whether the problem has ``|M_i| <= torque_limit``,
        ``|dalpha_i| <= wheel_speed_limit`` and ``|lambda| <= mu (N1 + N2)``.
        The time objectives have the first two by default (and need them).
    vary_design : bool
        Accept ``solve(params=...)``: another design on the same path and
        tracked point, re-solved warm (design sweeps); its coefficient
        functions are computed on its first solve. Otherwise the design is
        ``dynamics.tracking.params`` and another is refused.
    """

    def __init__(self, dynamics: PathDynamics, objective: str, scheme: str = DEFAULT_SCHEME,
                 intervals: int = 100, torque_limit: bool | None = None,
                 wheel_speed_limit: bool | None = None, friction: bool = False,
                 vary_design: bool = False):
        if objective not in OBJECTIVES:
            raise ValueError(f"unknown objective {objective!r}: choose one of {', '.join(OBJECTIVES)}")
        if not (isinstance(intervals, (int, np.integer)) and intervals >= 2):
            raise ValueError(f"intervals must be an integer >= 2, got {intervals!r}")
        timed = objective != "min-torque"
        torque_limit = timed if torque_limit is None else bool(torque_limit)
        wheel_speed_limit = timed if wheel_speed_limit is None else bool(wheel_speed_limit)
        if timed and not (torque_limit and wheel_speed_limit):
            raise ValueError(f"{objective} needs a torque limit and a wheel-speed limit")
        self.dynamics, self.objective = dynamics, objective
        self.scheme = Scheme.parse(scheme)
        self.intervals = int(intervals)
        self.has = {"torque": torque_limit, "wheel_speed": wheel_speed_limit, "friction": bool(friction)}
        self.params = dynamics.tracking.params
        self.vary_design = bool(vary_design)
        t0 = time.perf_counter()
        self._build()
        self._solvers: dict[tuple, ca.Function] = {}
        self._solver(IPOPT_DEFAULTS)
        self.build_time = time.perf_counter() - t0
        self._last: dict | None = None

    # ------------------------------------------------------------------ build
    def _build(self) -> None:
        opti = self.opti = ca.Opti()
        dyn, N = self.dynamics, self.intervals
        # ---- the grid follows the path: nodes at fixed p, the path's joints among them
        self.p_nodes = path_nodes(dyn.tracking.path.breakpoints, N)
        outputs = ("M1", "M2") + (("dalpha1", "dalpha2") if self.has["wheel_speed"] else ()) \
            + (("lam1", "lam2", "N1", "N2") if self.has["friction"] else ())
        # Whether the scheme has evaluation points inside the intervals (at a variable p).
        self._interior = self.scheme.family != "trapezoidal"
        self._designs: dict[bytes, dict] = {}
        self.model = self._path_model(outputs)
        # ---- parameters (declaration order = order in opti.p)
        self.p_gamma = opti.parameter()
        self.p_node_model = opti.parameter(self.model.n_columns, N + 1)
        self.p_model = opti.parameter(self.model.rows, N) if self._interior else None
        self.p_T = opti.parameter() if self.objective == "min-torque" else None
        self.p_torque = opti.parameter() if self.has["torque"] else None
        self.p_speed = opti.parameter() if self.has["wheel_speed"] else None
        self.p_mu = opti.parameter() if self.has["friction"] else None
        self.p_weight = opti.parameter() if self.objective == "time-energy" else None
        # ---- variables: interval durations, states (p, dp/dt) and the control d2p/dt2
        h = self.h = opti.variable(1, N)
        # Min-torque may wait at rest at the start and the end (where holding the robot
        # is cheap, on a slope it does, for seconds): with the nodes at fixed p only
        # a wait of its own represents that, not a crawl through the first interval.
        self.dwell = opti.variable(2) if self.objective == "min-torque" else None
        T = self.T = ca.sum2(h) + (ca.sum1(self.dwell) if self.dwell is not None else 0)
        x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 1)
        ode = ca.Function("path_ode", [x, u], [ca.vertcat(x[1], u)], ["x", "u"], ["xdot"])
        col = self.collocation = Collocation(opti, self.scheme, N, ode, h)
        out = self._outputs(col.interval, col.fraction, col.x, col.u)
        self.effort = col.integral(out["M1"] ** 2 + out["M2"] ** 2)
        if self.dwell is not None:
            hold = self.model.at_nodes(self.p_node_model, np.array([0, N]), 0.0, 0.0, self.p_gamma)
            self.effort = self.effort + ca.dot(self.dwell, (hold["M1"] ** 2 + hold["M2"] ** 2).T)
        torques_at_points = {"M1": out["M1"], "M2": out["M2"]}
        # Limits hold at the evaluation points and at the nodes they miss.
        extra = col.boundary_points()
        if extra is not None and any(self.has.values()):
            xb, ub = extra
            nodes = np.arange(xb.shape[1])
            out_b = self.model.at_nodes(self.p_node_model, nodes, xb[1, :], ub[0, :], self.p_gamma)
            out = {k: ca.horzcat(out[k], out_b[k]) for k in out}
        M1, M2 = out["M1"], out["M2"]
        # ---- objective
        if self.objective == "min-torque":
            opti.minimize(self.effort)
        elif self.objective == "min-time":
            opti.minimize(T)
        else:
            opti.minimize(T + self.p_weight * self.effort)
        # ---- rest to rest (the nodes' p, p(0) = 0 and p(T) = p_end among them, are bounds below)
        opti.subject_to(col.X[1, 0] == 0)
        opti.subject_to(col.X[1, -1] == 0)
        # never backwards; each time once, the ends excluded (fixed by the conditions above)
        opti.subject_to(ca.vec(col.interior_states()[1, :]) >= 0)
        if self.objective == "min-torque":
            opti.subject_to(T == self.p_T)
        if self.has["torque"]:
            opti.subject_to(opti.bounded(-self.p_torque, ca.vec(ca.horzcat(M1, M2)), self.p_torque))
        if self.has["wheel_speed"]:
            wheels = ca.vec(ca.horzcat(out["dalpha1"], out["dalpha2"]))
            opti.subject_to(opti.bounded(-self.p_speed, wheels, self.p_speed))
        if self.has["friction"]:
            opti.subject_to(ca.vec(out["lam1"] ** 2 + out["lam2"] ** 2
                                   - self.p_mu**2 * (out["N1"] + out["N2"]) ** 2) <= 0)
        # ---- the NLP, taken out of Opti so that cold and warm solvers share it
        self._nlp = {"x": opti.x, "p": opti.p, "f": opti.f, "g": opti.g}
        self._bounds = ca.Function("bounds", [opti.p], [opti.lbg, opti.ubg])
        # h >= _H_MIN as simple bounds, not constraints: IPOPT keeps every iterate inside
        # them, so a failed solve still ends at positive durations that _diagnose can read.
        def index(expr):  # positions of plain variables in opti.x
            return np.asarray(ca.Function("index", [opti.x], [ca.vec(expr)])(np.arange(opti.nx)),
                              dtype=float).ravel().astype(int)

        self._lbx, self._ubx = np.full(opti.nx, -np.inf), np.full(opti.nx, np.inf)
        self._lbx[index(h)] = _H_MIN
        if self.dwell is not None:
            self._lbx[index(self.dwell)] = 0.0
        # The nodes' p as equal bounds: IPOPT takes fixed variables out of the problem.
        self._lbx[index(col.X[0, :])] = self._ubx[index(col.X[0, :])] = self.p_nodes
        if self.scheme.family == "hermite-simpson":
            # The midpoints stay between their nodes' p: dp >= 0 at the points alone let
            # the cubic of p run back past p = 0 (off the path) in a slow first interval
            # on a slope. (The same bounds on the Gauss points cost robustness: IPOPT
            # needed up to 300 iterations on the benchmark set, and they were not needed.)
            k = np.arange(N)
            self._lbx[index(col.Xm[0, :])] = self.p_nodes[k]
            self._ubx[index(col.Xm[0, :])] = self.p_nodes[k + 1]
        self._pack = ca.Function("pack", [par for _, par in self._named_parameters()], [opti.p])
        extract = {"X": col.X, "U": col.U, "h": h, "T": T, "effort": self.effort, "f": opti.f,
                   "dwell": self.dwell if self.dwell is not None else ca.DM.zeros(2), **torques_at_points}
        if self.scheme.family == "hermite-simpson":
            extract["Xm"] = col.Xm
        elif self.scheme.family != "trapezoidal":
            extract["Xc"] = col.Xc
        self._extract_names = list(extract)
        self._extract = ca.Function("extract", [opti.x, opti.p], list(extract.values()))

    def _solver(self, options: dict) -> ca.Function:
        key = tuple(sorted((k, str(v)) for k, v in options.items()))
        if key not in self._solvers:
            self._solvers[key] = ca.nlpsol("velocity_profile", "ipopt", self._nlp,
                                           {"expand": True, "print_time": False, "ipopt": options})
        return self._solvers[key]

    # ------------------------------------------------------------------ guess
    @cached_property
    def paper_guess(self):
        """The paper's profile (take-off, 0.3 m/s, braking): ``(duration, Trajectory)``."""
        traj, _ = inverse_kinematics(self.dynamics.tracking, n=2001)
        return traj.duration, traj

    def _guess_from(self, t, p, dp, ddp, T: float):
        """Initial primal vector from a profile sampled at times ``t`` (duration ``T``)."""
        col, opti = self.collocation, self.opti
        # Node times where the profile passes the fixed p nodes.
        t_nodes = np.interp(self.p_nodes, p, t)
        t_nodes[0], t_nodes[-1] = 0.0, T
        h = np.maximum(np.diff(t_nodes), 10 * _H_MIN)
        h *= T / h.sum()
        col.set_initial(opti, lambda tq: np.vstack([np.interp(tq, t, p), np.interp(tq, t, dp)]),
                        lambda tq: np.interp(tq, t, ddp)[None, :], h)
        # The nodes' p are fixed: start them exactly there.
        opti.set_initial(col.X[0, :], self.p_nodes[None, :])
        opti.set_initial(self.h, h[None, :])
        return np.asarray(opti.value(opti.x, opti.initial())).ravel()

    # ------------------------------------------------------------------ solve
    def solve(self, gamma: float = 0.0, duration: float | None = None,
              torque_limit: float | None = None, wheel_speed_limit: float | None = None,
              weight: float | None = None, friction: float | None = None,
              params: RobotParams | None = None, warm: bool = False,
              guess: OptimalProfile | None = None, ipopt: dict | None = None) -> OptimalProfile:
        """Solve for one set of parameter values.

        Parameters
        ----------
        gamma : float
            Inclination (rad).
        duration : float
            ``T`` (s), min-torque only.
        torque_limit, wheel_speed_limit : float
            N m and rad/s, where the problem has them.
        weight : float
            ``w`` of time-energy (1/(N^2 m^2)).
        friction : float
            ``mu``, where the problem has the no-slip limit.
        params : RobotParams, optional
            Another design on the same path and tracked point.
        warm : bool
            Start from the last successful solution (primal and dual).
        guess : OptimalProfile, optional
            Start from this solution (another grid or scheme), sampled densely.
        ipopt : dict, optional
            IPOPT options on top of the defaults (a new combination builds a new solver).
        """
        values = self._check_values(gamma, duration, torque_limit, wheel_speed_limit, weight,
                                    friction, params)
        refused = self._precheck(values)
        if refused is not None:
            return refused
        values |= self._design_model(values["params"])
        pvec = np.asarray(self._pack(*[values[k] for k, _ in self._named_parameters()]),
                          dtype=float).ravel()
        lbg, ubg = (np.asarray(b).ravel() for b in self._bounds(pvec))
        options = dict(IPOPT_DEFAULTS) | (ipopt or {})
        args = {"p": pvec, "lbg": lbg, "ubg": ubg, "lbx": self._lbx, "ubx": self._ubx}
        if warm and self._last is not None:
            solver = self._solver(options | _WARM[1e-3 if self.dwell is not None else 1e-9])
            args |= {"x0": self._last["x"], "lam_g0": self._last["lam_g"], "lam_x0": self._last["lam_x"]}
        else:
            solver = self._solver(options)
            args["x0"] = self._initial_guess(values, guess)
        t0 = time.perf_counter()
        sol = solver(**args)
        solve_time = time.perf_counter() - t0
        stats = solver.stats()
        status = stats.get("return_status", "unknown")
        iterations = int(stats.get("iter_count", -1))
        x = np.asarray(sol["x"]).ravel()
        if not stats.get("success", False):
            return self._failure(status, self._diagnose(x, pvec, values), values, iterations, solve_time)
        self._last = {"x": x, "lam_g": np.asarray(sol["lam_g"]).ravel(),
                      "lam_x": np.asarray(sol["lam_x"]).ravel()}
        return self._result(x, pvec, status, iterations, solve_time, values)

    def _path_model(self, outputs) -> PathModel:
        """The path model, its polynomials of the least degree that meets
        MODEL_TOLERANCE for the design at build (only schemes with points
        inside the intervals use them)."""
        params = self.params.vector()
        polynomials = None
        for degree in MODEL_DEGREES:
            model = PathModel(self.dynamics, self.p_nodes, outputs, degree=degree)
            if not self._interior:
                break
            polynomials = model.polynomials(params)
            if model.check(params, polynomials) <= MODEL_TOLERANCE:
                break
        self.model = model
        self._design_model(params, polynomials)  # the build design's, checked above: keep them
        return model

    def _design_model(self, params: np.ndarray, polynomials: np.ndarray | None = None) -> dict:
        """The path model's numbers for a design, computed once per design."""
        key = np.asarray(params, dtype=float).tobytes()
        if key not in self._designs:
            if len(self._designs) >= 16:  # a sweep walks through designs: keep the latest
                self._designs.pop(next(iter(self._designs)))
            numbers = {"node_model": self.model.node_values(params)}
            if self._interior:
                numbers["model"] = self.model.polynomials(params) if polynomials is None else polynomials
            self._designs[key] = numbers
        return self._designs[key]

    def _named_parameters(self):
        named = (("gamma", self.p_gamma), ("node_model", self.p_node_model), ("model", self.p_model),
                 ("T", self.p_T), ("torque", self.p_torque), ("speed", self.p_speed),
                 ("mu", self.p_mu), ("weight", self.p_weight))
        # Opti keeps only the parameters the problem uses (a Legendre min-torque
        # problem has no node outputs, for instance).
        return [(key, par) for key, par in named if par is not None and ca.depends_on(self.opti.p, par)]

    def _outputs(self, interval, fraction, x, u) -> dict:
        """Model outputs at evaluation points: exact node values where a point
        is a node, the interval's polynomials where it lies inside."""
        at_node = (fraction == 0.0) | (fraction == 1.0)
        inner = np.flatnonzero(~at_node).tolist()
        nodes = np.flatnonzero(at_node).tolist()
        parts = [(nodes, self.model.at_nodes(self.p_node_model, interval[nodes] + (fraction[nodes] == 1.0),
                                             x[1, nodes], u[0, nodes], self.p_gamma))]
        if inner:
            parts.append((inner, self.model.inside(self.p_model, interval[inner], x[0, inner], x[1, inner],
                                                   u[0, inner], self.p_gamma)))
        order = np.argsort(np.concatenate([np.asarray(i, dtype=int) for i, _ in parts])).tolist()
        return {k: ca.horzcat(*[o[k] for _, o in parts])[:, order] for k in parts[0][1]}

    def _check_values(self, gamma, duration, torque_limit, wheel_speed_limit, weight, friction,
                      params) -> dict:
        def number(name, value, positive=True):
            if value is None:
                raise ValueError(f"{name} is required for this problem")
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
                    or not np.isfinite(value) or (positive and value <= 0):
                raise ValueError(f"{name} must be a {'positive ' if positive else ''}finite number, "
                                 f"got {value!r}")
            return float(value)

        values = {"gamma": number("gamma", gamma, positive=False)}
        if abs(values["gamma"]) >= np.pi / 2:
            raise ValueError(f"gamma must lie in (-pi/2, pi/2), got {gamma!r}")
        if params is not None and not self.vary_design:
            raise ValueError("this problem fixes the design at build; build it with vary_design=True "
                             "to solve other RobotParams")
        params = params or self.params
        if not isinstance(params, RobotParams):
            raise ValueError("params must be a RobotParams")
        values["params"] = params.vector()
        if self.objective == "min-torque":
            values["T"] = number("duration", duration)
        elif duration is not None:
            raise ValueError(f"{self.objective} finds the duration; do not give one")
        for key, name, value in (("torque", "torque_limit", torque_limit),
                                 ("wheel_speed", "wheel_speed_limit", wheel_speed_limit),
                                 ("friction", "friction", friction)):
            if self.has[key]:
                values["speed" if key == "wheel_speed" else ("mu" if key == "friction" else key)] = \
                    number(name, value)
            elif value is not None:
                raise ValueError(f"this problem was built without a {name.replace('_', ' ')}")
        if self.objective == "time-energy":
            values["weight"] = number("weight", weight)
        elif weight is not None:
            raise ValueError("weight applies to the time-energy objective only")
        return values

    def _limits_of(self, values) -> dict:
        names = {"torque": "torque_limit", "speed": "wheel_speed_limit", "mu": "friction",
                 "weight": "weight", "T": "duration"}
        return {names[k]: v for k, v in values.items() if k in names}

    def _precheck(self, values) -> OptimalProfile | None:
        """Refuse at once what no speed profile can meet: holding the robot at
        rest somewhere on the path needs more torque than the limit."""
        if not self.has["torque"]:
            return None
        p = np.linspace(0.0, self.dynamics.p_end, 401)
        out = self.dynamics.evaluate(p, 0 * p, 0 * p, values["gamma"], values["params"])
        need = np.maximum(np.abs(out["M1"]), np.abs(out["M2"]))
        k = int(np.argmax(need))
        if need[k] > values["torque"]:
            msg = (f"torque limit {values['torque']:g} N m is below the {need[k]:.4g} N m needed "
                   f"to hold the robot at rest at p = {p[k]:.4g} (gravity and rolling resistance)")
            return self._failure("infeasible_torque_limit", msg, values, 0, 0.0)
        return None

    def _initial_guess(self, values, guess: OptimalProfile | None) -> np.ndarray:
        if guess is not None:
            if not guess.success:
                raise ValueError("cannot start from a failed solve")
            T = guess.duration
            t = np.linspace(0.0, T, 20 * self.intervals + 1)
            g = guess.sample(t)
            return self._guess_from(t, g["p"], g["dp"], g["ddp"], T)
        T0, traj = self.paper_guess
        T = values.get("T", T0)
        s = T0 / T  # the paper's profile stretched to the duration asked for
        return self._guess_from(traj.t / s, traj.p, s * traj.dp, s**2 * traj.ddp, T)

    def _unpack(self, x, pvec) -> dict:
        return {k: np.asarray(v) for k, v in zip(self._extract_names, self._extract(x, pvec), strict=True)}

    def _states(self, parts) -> dict:
        return {k: parts[k] for k in ("X", "U", "Xm", "Xc") if k in parts}

    def _diagnose(self, x, pvec, values) -> str:
        """Which limit binds where, at the last iterate of a failed solve."""
        parts = self._unpack(x, pvec)
        h = parts["h"].ravel()
        if not np.all(np.isfinite(h)) or np.any(h <= 0):
            return "the solver stopped at an unusable iterate"
        col = self.collocation
        motion_t = col.point_times(h)
        xs, us = col.dense(self._states(parts), motion_t, h)
        t = motion_t + max(float(np.ravel(parts["dwell"])[0]), 0.0)  # after the wait at the start
        out = self.dynamics.evaluate(xs[0], xs[1], us[0], values["gamma"], values["params"])
        worst = []
        if self.has["torque"]:
            m = np.maximum(np.abs(out["M1"]), np.abs(out["M2"]))
            k = int(np.argmax(m))
            worst.append((m[k] / values["torque"], f"torque {m[k]:.4g} N m (limit {values['torque']:g}) "
                          f"at t = {t[k]:.4g} s, p = {xs[0, k]:.4g}"))
        if self.has["wheel_speed"]:
            w = np.maximum(np.abs(out["dalpha1"]), np.abs(out["dalpha2"]))
            k = int(np.argmax(w))
            worst.append((w[k] / values["speed"], f"wheel speed {w[k]:.4g} rad/s "
                          f"(limit {values['speed']:g}) at t = {t[k]:.4g} s, p = {xs[0, k]:.4g}"))
        if not worst:
            return f"the solver did not converge (T = {h.sum():.4g} s)"
        worst.sort(reverse=True)
        return "at the last iterate: " + "; ".join(w for _, w in worst)

    def _failure(self, status, message, values, iterations, solve_time) -> OptimalProfile:
        return OptimalProfile(success=False, status=status, message=message,
                              objective_name=self.objective, scheme=self.scheme.name,
                              intervals=self.intervals, iterations=iterations, solve_time=solve_time,
                              objective=float("nan"), duration=float("nan"),
                              gamma=values["gamma"], limits=self._limits_of(values))

    def _result(self, x, pvec, status, iterations, solve_time, values) -> OptimalProfile:
        col = self.collocation
        parts = self._unpack(x, pvec)
        h = parts["h"].ravel()
        states = self._states(parts)
        gamma, params = values["gamma"], values["params"]
        # The waits at rest (an inactive one ends a hair above its bound: none), and
        # the node times of the motion between them.
        dwell = np.asarray(parts["dwell"], dtype=float).ravel()
        start, end = (float(w) if w > 1e-9 * float(parts["T"].item()) else 0.0 for w in dwell)
        moving = float(h.sum())
        T = start + moving + end
        node_times = start + np.r_[0.0, np.cumsum(h)]

        def motion(t):
            """(p, dp, ddp) at the times t."""
            xs, us = col.dense(states, t - start, h)  # clipped to the motion: at rest outside
            slack = 1e-12 * T  # the point times and the node times round differently
            at_rest = (t < start - slack) | (t > start + moving + slack)
            xs[1, at_rest], us[0, at_rest] = 0.0, 0.0
            return xs[0], xs[1], us[0]

        def sampler(t):
            t = np.asarray(t, dtype=float)
            return motion_histories(self.dynamics, t, *motion(t), gamma, params)

        points = start + col.point_times(h)
        grid = np.unique(np.r_[[0.0] if start else [], node_times, points, [T] if end else []])
        histories = sampler(grid)
        # What the NLP's torques (interpolated coefficient functions) missed of the full model.
        at_points = np.clip(np.searchsorted(grid, points), 0, grid.size - 1)  # the grid holds them
        model_error = float(max(np.max(np.abs(parts[k].ravel() - histories[k][at_points]))
                                for k in ("M1", "M2")))
        # Dense check between the nodes: the limits where the NLP did not look.
        fine_t = np.unique(np.concatenate([np.linspace(a, a + hk, 21) for a, hk in
                                           zip(node_times[:-1], h, strict=True)]))
        fine = self.dynamics.evaluate(*motion(fine_t), gamma, params)  # the loads, not the geometry
        friction = 0.0
        if self.has["friction"]:
            friction = float(max(0.0, np.max(np.hypot(fine["lam1"], fine["lam2"])
                                              - values["mu"] * (fine["N1"] + fine["N2"]))))
        overshoot = Overshoot(torque=_excess(fine, ("M1", "M2"), values.get("torque")),
                              wheel_speed=_excess(fine, ("dalpha1", "dalpha2"), values.get("speed")),
                              friction=friction)
        objective = float(parts["f"].item())
        message = (f"{self.objective}: objective {objective:.6g}, T = {T:.4g} s, "
                   f"{iterations} iterations, {solve_time * 1e3:.0f} ms")
        return OptimalProfile(success=True, status=status, message=message,
                              objective_name=self.objective, scheme=self.scheme.name,
                              intervals=self.intervals, iterations=iterations, solve_time=solve_time,
                              objective=objective, duration=T, gamma=gamma,
                              limits=self._limits_of(values), histories=histories,
                              overshoot=overshoot, energy_integral=float(parts["effort"].item()),
                              model_error=model_error, p_nodes=self.p_nodes, node_times=node_times,
                              dwell=(start, end), _sampler=sampler)


def _excess(h, keys, limit) -> float:
    if limit is None:
        return 0.0
    return float(max(0.0, max(np.max(np.abs(h[k])) for k in keys) - limit))

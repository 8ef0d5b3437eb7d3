"""``VelocityProfileProblem``: an optimal velocity profile along a fixed path, built once, solved many times.

Objectives (``spec.py``): min-torque, min-time, time-energy. The NLP
(``transcription.py``) has the path dynamics as numbers (``path_model.py``):
at the nodes the coefficients are computed by the full model, so the
trapezoidal scheme, whose points are the nodes, sees the dynamics exactly and
its NLP is small and cheap. Points inside an interval (Hermite-Simpson,
Legendre, Radau) have a variable ``p``: there the coefficients are polynomials
in ``p`` per interval, of the least degree that meets ``MODEL_TOLERANCE``;
each result reports what that missed (``model_error``).

The structure (objective, scheme, grid, which limits exist) is fixed when the
problem is built; the numbers sweeps change (``gamma``, ``T``, limit values,
weight, robot parameters) are parameters, so one problem is solved again and
again, warm (at a fixed duration by Newton's method where the active set holds,
``warm_newton.py``). A warm start that fails is repeated cold, and a cold solve
that does not converge is repeated as ``fallbacks.py`` says, here and nowhere else
(``OptimalProfile.start`` says how; its iterations and time are all the attempts').
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable
from functools import cached_property

import numpy as np

from ..drive.params import DriveParams
from ..model.params import RobotParams
from ..path.inverse_kinematics import inverse_kinematics
from ..util.checks import check_integer
from ..util.in_place import InPlaceCall
from ..util.latest import Latest
from .at_rest import RestLoads, end_refusal
from .collocation import DEFAULT_SCHEME, Scheme
from .conditions import ROUTE_ONLY_FRICTION
from .drive_smoothing import SHARPEN_MAX_ITER, from_wider, sharpened
from .fallbacks import FALLBACKS, RETRIED, STALLED, EasierStart, with_cost
from .interrupt import StopOnInterrupt, interruptible
from .least_time import LeastTime
from .oracle import ipopt_solver, nlp_oracle
from .path_dynamics import PathDynamics, refuse_wheel_reversal
from .path_model import PathModel, check_nodes, path_nodes
from .postprocess import diagnose, failure, profile_of
from .result import OptimalProfile
from .spec import auto_scheme, battery_in_objective, check_case, objective_spec, problem_limits, solve_values
from .transcription import DRIVE_EPS, H_MIN, Transcription, model_outputs
from .warm_newton import NEWTON_STATUS, WarmNewton, newton_applies
from .warm_start import warm_start_options

__all__ = ["VelocityProfileProblem", "IPOPT_DEFAULTS", "MAX_INTERVALS"]

# bound_relax_factor 0: IPOPT's default lets a bound slip by 1e-8, and an inactive
# wait then ends a hair below zero, giving the motion time the problem does not have.
IPOPT_DEFAULTS = {"print_level": 0, "sb": "yes", "tol": 1e-9, "acceptable_tol": 1e-6,
                  "bound_relax_factor": 0.0, "max_iter": 300, "mu_strategy": "adaptive"}

# Degrees tried for the per-interval polynomials of the dynamics, and what they
# must meet (PathModel.check, relative): degree 5 does at N = 200 on the paper's path.
MODEL_DEGREES = range(4, 13)
MODEL_TOLERANCE = 1e-9
_CHECKED_AT_REST = ("torque_limit", "drive_params", "friction", "lift_off", "wheel_speed_limit")  # at_rest
_DESIGNS_KEPT = 16  # a sweep walks through designs: keep the latest path models
# Beyond this a build takes minutes and gigabytes (100 000 intervals: 130 s, 2.9 GB): ``intervals_for``.
MAX_INTERVALS = 20_000


class VelocityProfileProblem:
    """A velocity-profile optimisation, built once, solved many times.

    Parameters
    ----------
    dynamics : PathDynamics
        The robot on its path.
    objective : {"min-torque", "min-time", "time-energy"}
        ``int (M1^2 + M2^2) dt`` at fixed ``T``; ``T``; or ``T + w int (M1^2 + M2^2) dt``.
    scheme : str, optional
        Collocation scheme (``collocation.SCHEME_NAMES``); by default
        ``DEFAULT_SCHEME``, hermite-simpson for min-energy (``spec.AUTO_SCHEMES``).
    intervals : int
        ``N``.
    limits : iterable of str, optional
        The limits the problem has, names of ``spec.LIMITS`` (``torque_limit``,
        ``wheel_speed_limit``, ``friction``); by default those the objective
        requires (the time objectives need the first two).
    nodes : array (N+1,), optional
        The grid in ``p`` itself (increasing, from 0 to the path's end, every
        path joint among them), for a grid refined where it is needed
        (``refine.py``); ``intervals`` is then ``len(nodes) - 1``.
    forward : array of bool (N,), optional
        Intervals held forward at the dense check's samples (``Collocation.forward_rows``).
    vary_design : bool
        Accept ``solve(params=...)``: another design on the same path and
        tracked point, re-solved warm (design sweeps); its coefficient
        functions are computed on its first solve. Otherwise the design is
        ``dynamics.tracking.params`` and another is refused.
    """

    def __init__(self, dynamics: PathDynamics, objective: str, scheme: str | None = None,
                 intervals: int = 100, limits: Iterable[str] | None = None, vary_design: bool = False,
                 nodes=None, forward=None):
        self.spec = objective_spec(objective)
        self.objective = self.spec.name
        if nodes is not None:
            nodes = check_nodes(nodes, dynamics.tracking.path.breakpoints)
            intervals = nodes.size - 1
        self.intervals = check_integer("intervals", intervals, minimum=2, maximum=MAX_INTERVALS)
        self.limits = asked = problem_limits(self.spec, limits)
        if dynamics.conditions.has_frictions and "friction" not in self.limits:
            # The route's own friction limits need the limit; elsewhere it is off (ROUTE_ONLY_FRICTION).
            self.limits = problem_limits(self.spec, (*self.limits, "friction"))
            self._route_friction_only = True
        else:
            self._route_friction_only = False
        self.dynamics = refuse_wheel_reversal(dynamics)  # before any solving
        if scheme is None:
            scheme = auto_scheme(self.objective, None) if self.spec.battery else DEFAULT_SCHEME
        self.scheme = Scheme.parse(scheme)
        self.params = dynamics.tracking.params
        self.vary_design = bool(vary_design)
        t0 = time.perf_counter()
        # The grid follows the path: nodes at fixed p, the path's joints among them.
        self.p_nodes = path_nodes(dynamics.tracking.path.breakpoints, self.intervals) if nodes is None \
            else nodes
        self._designs = Latest(_DESIGNS_KEPT)  # the path model's numbers, by design
        self._rest = RestLoads(dynamics)
        self.model = self._path_model(model_outputs(self.limits))
        self.nlp = Transcription(self.model, self.spec, self.scheme, self.limits, forward=forward)
        self._solvers: dict[tuple, InPlaceCall] = {}  # IPOPT, one an option set
        self._stop = StopOnInterrupt()
        self._oracle = nlp_oracle(self.nlp.nlp)
        self._solver(IPOPT_DEFAULTS)
        self._newton = WarmNewton(self._oracle)
        self._newton_applies = newton_applies(self.spec.fixed_duration, self._oracle)
        self._every_grade_set = bool(np.all(np.isfinite(dynamics.conditions.grades)))
        self.build_time = time.perf_counter() - t0
        self._last: dict | None = None
        self._stretched = Latest(_DESIGNS_KEPT)  # the paper's profile stretched to a duration
        # (the problems they build add the route's frictions as this one does: the limits asked)
        self._easier = EasierStart(VelocityProfileProblem, dynamics, self.spec, self.scheme.name,
                                   self.model.p_nodes, asked, vary_design)
        self._least_time = LeastTime(dynamics, self.model.p_nodes, asked, self.scheme.name, vary_design,
                                     VelocityProfileProblem)

    # ------------------------------------------------------------------ solve
    def solve(self, gamma: float | None = None, duration: float | None = None, weight: float | None = None,
              torque_limit: float | None = None, wheel_speed_limit: float | None = None,
              friction: float | None = None, lift_off: float | None = None,
              drive: DriveParams | None = None,
              params: RobotParams | None = None, warm: bool = False,
              guess: OptimalProfile | None = None, ipopt: dict | None = None) -> OptimalProfile:
        """Solve for one set of parameter values.

        Parameters
        ----------
        gamma : float, optional
            Inclination (rad), in (-pi/2, pi/2); default 0. A route's segments
            that set their own grade keep it; a route that sets every
            segment's refuses a ``gamma`` (it would be ignored).
        duration : float
            ``T`` (s), min-torque only.
        weight : float
            ``w`` of time-energy (1/(N^2 m^2)).
        torque_limit, wheel_speed_limit, friction, lift_off : float
            N m, rad/s, the friction coefficient (each drive wheel's) and the least
            normal load (N, >= 0) on each wheel and the caster, where the problem has them.
        drive : DriveParams
            The motor and gearbox on both wheels, where the problem has the
            ``drive`` limit (``twr_opt.drive``): its voltage and peak current
            bound the motion, its continuous rating the RMS current
            (``current_rms``), and the energy objectives are its battery's.
        params : RobotParams, optional
            Another design on the same path and tracked point (``vary_design``).
        warm : bool
            Start from the last successful solution (primal and dual): at a fixed duration,
            by Newton's method on its active set first (``warm_newton.py``; status
            ``Newton_Converged``), else by IPOPT; should that fail, the problem is solved
            again cold (``result.start`` ``"warm then cold"``). A cold solve that does not
            converge is repeated (``fallbacks.py``: ``"cold then loqo"``...).
        guess : OptimalProfile, optional
            Start a cold solve from this solution (another grid or scheme), sampled densely.
        ipopt : dict, optional
            IPOPT options on top of the defaults (a new combination builds a new solver);
            a ``mu_oracle`` or ``mu_strategy`` of its own keeps that rule (no repeat with another).
        """
        if ipopt is not None and not (isinstance(ipopt, dict) and all(isinstance(k, str) for k in ipopt)):
            raise ValueError(f"ipopt must be a dict of IPOPT options by name, got {ipopt!r}")
        if guess is not None and not isinstance(guess, OptimalProfile):
            raise ValueError(f"guess must be an OptimalProfile (a result), got {type(guess).__name__}")
        values = self._check_values(gamma, duration, weight, torque_limit, wheel_speed_limit,
                                    friction, lift_off, drive, params)
        refused = self._precheck(values)
        if refused is not None:
            return refused
        options = dict(IPOPT_DEFAULTS) | (ipopt or {})
        start, spent = "cold", (0, 0.0)
        # Newton's method first (warm_newton.py), but for options of the caller's own: IPOPT solves
        newton = not ipopt and self._newton_applies
        if warm and self._last is not None:
            result = self._solve_once(values, options, "warm", warm=True, newton=newton)
            if result.success:
                return self._sharpened(values, options, result, newton)
            start, spent = "warm then cold", (result.iterations, result.solve_time)
        chosen = {"mu_oracle", "mu_strategy"} & set(ipopt or {})  # the caller's barrier rule: kept
        fallbacks = () if chosen else FALLBACKS
        # An attempt with another after it is stopped where it cycles (interrupt.STALL_AFTER).
        result = self._solve_once(values, options, start, guess, spent, watch=bool(fallbacks))
        # A duration below the least time fails whatever the barrier rule: said, not repeated.
        note = self._least_time.note(values) if self.spec.fixed_duration and not result.success else ""
        if fallbacks and not note and result.status in RETRIED and "drive" in self.limits:
            result = from_wider(result, self._at_width(values, options, newton, guess), values["drive_eps"])
            start = result.start
        given = dict(gamma=gamma, duration=duration, weight=weight, torque_limit=torque_limit, drive=drive,
                     wheel_speed_limit=wheel_speed_limit, friction=friction, lift_off=lift_off, params=params,
                     ipopt=ipopt)
        easier, tried = None, [{}]  # the easier problem's solution (EasierStart), once wanted; options run
        for k, (name, fallback, from_easier) in enumerate(() if note else fallbacks):
            if result.success or result.status not in RETRIED:
                break
            if from_easier and easier is None:  # its cost is the result's, whether it solves or not
                easier = self._easier.solve(given)
                result = with_cost(result, easier)
                easier = easier if easier is not None and easier.success else False
            start_from = easier if from_easier and easier else guess
            if start_from is guess and fallback in tried:
                continue  # no easier start: these options again would repeat an attempt
            tried.append(fallback)
            start += " then " + (f"{name} {self._easier.name}".strip() if start_from is not guess else name)
            result = self._solve_once(values, options | fallback, start, start_from,
                                      (result.iterations, result.solve_time), watch=k + 1 < len(fallbacks))
        if note:
            return dataclasses.replace(result, message=f"{note}; {result.message}")
        return self._sharpened(values, options, result, newton)

    def _sharpened(self, values: dict, options: dict, result: OptimalProfile, newton: bool) -> OptimalProfile:
        """With the battery in the objective, the smoothing narrowed where it misses."""
        if not battery_in_objective(self.spec, self.limits):
            return result
        at_width = self._at_width(values, options, newton)
        return sharpened(result, lambda eps, start, spent: at_width(eps, True, start, spent))

    def _at_width(self, values: dict, options: dict, newton: bool, guess: OptimalProfile | None = None):
        """``solve(eps, warm, start, spent)``: a solve with the drive model's smoothing ``eps`` (W)
        wide (``drive_smoothing.py``), a warm one within ``SHARPEN_MAX_ITER``."""
        narrowing = options | {"max_iter": SHARPEN_MAX_ITER}
        return lambda eps, warm, start, spent: self._solve_once(
            values | {"drive_eps": eps}, narrowing if warm else options, start,
            None if warm else guess, spent, watch=not warm, warm=warm, newton=newton)

    def _solve_once(self, values: dict, options: dict, start: str, guess: OptimalProfile | None = None,
                    spent: tuple[int, float] = (0, 0.0), watch: bool = False,
                    warm: bool = False, newton: bool = False) -> OptimalProfile:
        nlp = self.nlp
        numbers = values | self._design_model(values["params"])
        pvec = nlp.parameter_vector(numbers)
        lbg, ubg = nlp.bound_values(pvec)
        args = {"p": pvec, "lbg": lbg, "ubg": ubg, "lbx": nlp.lbx, "ubx": nlp.ubx}
        if warm and newton:  # Newton's method on the last optimum's active set (warm_newton.py)
            attempt = self._newton.solve(self._last, args)
            spent = (spent[0] + attempt.steps, spent[1] + attempt.seconds)  # IPOPT's, should it be needed
            if attempt.optimum is not None:
                self._last = attempt.optimum
                return profile_of(nlp, self.dynamics, attempt.optimum["x"], pvec, values, NEWTON_STATUS,
                                  *spent, start)
        if warm:  # from the last optimum
            solver = self._solver(options | warm_start_options(self.spec, self.scheme))
            args |= {"x0": self._last["x"], "lam_g0": self._last["lam_g"], "lam_x0": self._last["lam_x"]}
        else:
            solver = self._solver(options)
            args["x0"] = self._initial_guess(values, guess)
        self._stop.watch(watch)
        t0 = time.perf_counter()
        with interruptible(self._stop):  # in place: the DM conversions took a tenth of a warm solve
            sol = solver.named(**args)
        solve_time = time.perf_counter() - t0 + spent[1]  # with the attempts before this one
        stats = solver.last_stats
        status = STALLED if self._stop.stalled else stats.get("return_status", "unknown")
        iterations = int(stats.get("iter_count", -1)) + spent[0]
        x = sol["x"].ravel()
        if not stats.get("success", False):
            return failure(nlp, status, diagnose(nlp, self.dynamics, x, pvec, values, status), values,
                           iterations, solve_time, start)
        self._last = {"x": x, "lam_g": sol["lam_g"].ravel(), "lam_x": sol["lam_x"].ravel(),
                      "g": sol["g"].ravel(), **args}
        return profile_of(nlp, self.dynamics, x, pvec, values, status, iterations, solve_time, start)

    def _solver(self, options: dict) -> InPlaceCall:
        key = tuple(sorted((k, str(v)) for k, v in options.items()))
        if key not in self._solvers:
            settings = {"print_time": False, "ipopt": options, "iteration_callback": self._stop}
            if self._solvers:  # other IPOPT options, the same NLP: the first solver's derivatives
                first = next(iter(self._solvers.values())).function
                settings["cache"] = {name: first.get_function(name) for name in first.get_function()}
            own = {k: v for k, v in options.items() if IPOPT_DEFAULTS.get(k, None) != v}
            solver = ipopt_solver(self._oracle, settings, own)
            self._solvers[key] = InPlaceCall(solver, stats=True)
        return self._solvers[key]

    # ------------------------------------------------------------------ values
    def _check_values(self, gamma, duration, weight, torque_limit, wheel_speed_limit, friction,
                      lift_off, drive, params) -> dict:
        if gamma is not None and self._every_grade_set:
            raise ValueError("the route sets the grade of every segment: give no gamma")
        gamma, params = check_case(0.0 if gamma is None else gamma, params, self.params, self.vary_design)
        if self._route_friction_only and friction is None:
            friction = ROUTE_ONLY_FRICTION
        limit_values = {"torque_limit": torque_limit, "wheel_speed_limit": wheel_speed_limit,
                        "friction": friction, "lift_off": lift_off}
        values = {"gamma": gamma, "params": params.vector(),
                  **solve_values(self.spec, self.limits, duration, weight, limit_values)}
        if "drive" in self.limits:
            if not isinstance(drive, DriveParams):
                raise ValueError("this problem has a drive: give solve(drive=DriveParams(...))")
            values |= {"drive": drive.vector(), "drive_params": drive, "drive_eps": DRIVE_EPS}
        elif drive is not None:
            raise ValueError("this problem was built without a drive (limits=[..., 'drive'])")
        return values

    def _precheck(self, values) -> OptimalProfile | None:
        """Refuse at once what no speed profile can meet: setting off from rest or stopping
        at an end within the torque limit, the drive, the friction and the lift-off margin
        (``at_rest``), or a duration below the least time of the same case, found before
        (``least_time``)."""
        if not any(k in values for k in _CHECKED_AT_REST):
            return None
        found = end_refusal(self._rest, values, _CHECKED_AT_REST)
        if found is None and self.spec.fixed_duration and (below := self._least_time.refusal(values)):
            found = ("infeasible_duration", below)
        return None if found is None else failure(self.nlp, *found, values, 0, 0.0, "cold")

    # ------------------------------------------------------------------ model numbers
    def _path_model(self, outputs) -> PathModel:
        """The path model, its polynomials of the least degree that meets
        MODEL_TOLERANCE for the design at build (only schemes with points
        inside the intervals use them)."""
        params = self.params.vector()
        polynomials = None
        for degree in MODEL_DEGREES:
            model = PathModel(self.dynamics, self.p_nodes, outputs, degree=degree)
            if not self.scheme.has_interior_points:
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
            numbers = {"node_model": self.model.node_values(params)}
            if self.model.jump_nodes.size:  # the segment before each curvature jump
                numbers["joint_model"] = self.model.before_values(params)
            if self.scheme.has_interior_points:
                numbers["model"] = self.model.polynomials(params) if polynomials is None else polynomials
            for value in numbers.values():  # read by every solve of the design: read-only (parameter_values)
                value.flags.writeable = False
            self._designs[key] = numbers
        return self._designs[key]

    # ------------------------------------------------------------------ guess
    @cached_property
    def paper_guess(self):
        """The paper's profile (take-off, 0.3 m/s, braking): ``(duration, Trajectory)``; on a
        route too short for its 1 s ramps (0.3 m), ramps that take half of it."""
        tracking = self.dynamics.tracking
        ramp = min(1.0, 0.5 * float(tracking.geometry(n=2001).s_A[-1]) / 0.3)
        traj, _ = inverse_kinematics(tracking, take_off=ramp, braking=ramp, n=2001)
        return traj.duration, traj

    def _guess_from(self, t, p, dp, ddp, T: float) -> np.ndarray:
        """Initial primal vector from a profile sampled at times ``t`` (duration ``T``)."""
        # Node times where the profile passes the fixed p nodes.
        t_nodes = np.interp(self.p_nodes, p, t)
        t_nodes[0], t_nodes[-1] = 0.0, T
        h = np.maximum(np.diff(t_nodes), 10 * H_MIN)
        h *= T / h.sum()
        return self.nlp.initial_point(lambda tq: np.vstack([np.interp(tq, t, p), np.interp(tq, t, dp)]),
                                      lambda tq: np.interp(tq, t, ddp)[None, :], h)

    def _initial_guess(self, values, guess: OptimalProfile | None) -> np.ndarray:
        if guess is not None:
            if not guess.success:
                raise ValueError("cannot start from a failed solve")
            T = guess.duration
            t = np.linspace(0.0, T, 20 * self.intervals + 1)
            g = guess.sample(t)
            return self._guess_from(t, g["p"], g["dp"], g["ddp"], T)
        T0, traj = self.paper_guess
        T = values.get("duration", T0)
        if T not in self._stretched:  # a sweep's cold solves at one duration share it
            s = T0 / T  # the paper's profile stretched to the duration asked for
            self._stretched[T] = self._guess_from(traj.t / s, traj.p, s * traj.dp, s**2 * traj.ddp, T)
        return self._stretched[T]


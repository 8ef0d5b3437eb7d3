"""Min-time along the path as a second-order cone program (Clarabel), and a smooth optimum among the fastest.

With the nodes at fixed ``p_k`` and ``b_k = dp_k^2`` as variables, the
trapezoidal min-time NLP (``transcription.py``) is convex: every limit is
affine or a cone in ``(u_k, b_k)`` (``u_k = d2p/dt2`` at the nodes), and so
is the time. Exactly as in the NLP:

- defects: ``u_k + u_{k+1} = (b_{k+1} - b_k) / dp_k`` (``dp_k = p_{k+1} - p_k``),
  which is the trapezoidal rule for ``dp/dt`` with ``h_k`` below;
- outputs at the nodes: ``Y = A u + B b + Cc cos(gamma) + Cs sin(gamma)``
  (``path_model.PathModel.node_values``): the torque box (linear), the
  friction ``|(lam1, lam2)| <= mu (N1 + N2)`` (a cone);
- wheel speeds ``|D_i(p_k)| sqrt(b_k) <= w``: ``b_k <= w^2 / D_i(p_k)^2`` (linear);
- interval time ``h_k = 2 dp_k / (s_k + s_{k+1})`` with ``s_k = sqrt(b_k)``:
  ``t_k (s_k + s_{k+1}) >= 2 dp_k`` and ``s_k^2 <= b_k`` (rotated cones;
  both are tight at the optimum, the time falling as ``s`` grows).

The fastest torque is not unique, and the trapezoidal rule makes it zig-zag:
its defect fixes ``u_k + u_{k+1}`` only, so ``u_k + (-1)^k c`` meets it for any
``c``, and where the wheel-speed limit fixes ``b`` between two torque-bound
arcs the least time *needs* some ``c`` (the NLP's optimum swung between -0.8
and +1.5 N m from node to node). By default one cone program picks a smooth
motion among the nearly fastest: it minimises ``T + w E`` with the effort
``E = sum_k c_k (M1_k^2 + M2_k^2)`` (``int (M1^2 + M2^2) dp``, trapezoidal
node weights ``c_k`` in ``p``: a convex quadratic in ``(u, b)``) and

    ``w = smoothing * T_w / (2 tau^2 L)``,

``T_w = sum_k dp_k / max(v_k, v_k+1)`` the time at the wheel-speed limit
everywhere (``v_k`` that limit's path speed at node ``k``), ``tau`` the torque
limit and ``L`` the path's length in ``p``: ``2 tau^2 L`` is ``E`` with every
torque at its limit, so ``w E <= smoothing * T_w``, a fraction of a time
scale of the problem that needs no first solve. It bounds what the smoothing
may cost: ``T - T* <= w (E(fastest) - E) <= smoothing * T_w``; what it does
cost is far less. On the paper's path, ``DEFAULT_SMOOTHING`` (0.15) costs
2e-4 ... 5.2e-4 of ``T*`` at N = 200 and 400 (both layouts, gamma 0 and
pi/24; 2e-4 at N = 1600 on the slope), and 5e-4 ... 1.2e-3 at N = 100, where the zig-zag itself buys about
1e-3 of ``T`` on flat ground; it leaves the torques' total variation within
that of a radau-3 solution (tests/test_ocp_smoothness.py; 0.2 costs up to
8.5e-4 at N = 200, 0.1 leaves 5 % more variation at N = 200, 0.05 20 %).
It takes the iterations of the least time alone (half those of the least
time, then the least effort at ``T <= 1.001 T*``, which it replaces).
``smoothing=0`` solves for ``T*`` itself (``time_optimal``; NaN when smoothed).

The result is the trapezoidal NLP's own representation (``postprocess.profile_of``
on its primal vector): the same histories, dense check and model error as an
IPOPT solve. The cone programs are assembled once per grid and design; a
re-solve (``gamma``, limits) updates only the right-hand side (``friction``
also matrix values of the same pattern).
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, fields
from functools import cache

import casadi as ca
import numpy as np

from ..model.params import RobotParams
from ..util.checks import check_integer, check_number
from . import conic_program as cp
from .at_rest import RestLoads, end_refusal
from .collocation import Scheme
from .interrupt import interruptible
from .path_dynamics import PathDynamics
from .path_model import PathModel, check_nodes, path_nodes
from .postprocess import failure, profile_of
from .problem import MAX_INTERVALS
from .result import OptimalProfile
from .spec import check_case, objective_spec, problem_limits, solve_values
from .transcription import Transcription, model_outputs

__all__ = ["ConicMinTime", "MinTimeProfile", "DEFAULT_SMOOTHING", "CLARABEL_INSTALL_HINT"]

CLARABEL_INSTALL_HINT = "the conic min-time solver needs the clarabel package: pip install clarabel"
# The effort's weight in the smoothed program (module docstring): 0.15 costs at most
# 5.2e-4 of T* on the paper's path at N = 200 and 400, and smooths it as well as the least
# effort at T <= 1.001 T* did (tests/test_ocp_smoothness.py, benchmarks/bench_ocp.py).
DEFAULT_SMOOTHING = 0.15
MAX_SMOOTHING = 1.0
# Clarabel's settings: "fast" first (no iterative refinement: half the time, the same
# optimum on the benchmarks), then its defaults should that not solve.
_BASE = {"verbose": False, "presolve_enable": False, "input_sparse_dropzeros": False, "max_threads": 1}
_MODES = {"fast": _BASE | {"iterative_refinement_enable": False}, "robust": _BASE}
_SOLVED = ("Solved", "AlmostSolved")
_CONIC_LIMITS = ("torque_limit", "wheel_speed_limit", "friction", "lift_off")
# The per-wheel friction's load shares: re-solved until they move by less than this.
_SHARE_ROUNDS, _SHARE_TOLERANCE = 8, 1e-5
_REQUIRED, _DESIGNS_KEPT = ("torque_limit", "wheel_speed_limit"), 8


@dataclass(frozen=True)
class MinTimeProfile(OptimalProfile):
    """An ``OptimalProfile`` of the conic min-time, with its smoothing.

    Attributes
    ----------
    time_optimal : float
        ``T*`` (s), the least time, when solved for (``smoothing`` 0, then
        ``duration`` itself); NaN for a smoothed solve, whose ``duration``
        exceeds ``T*`` by at most ``smoothing * T_w`` (module docstring).
    smoothing : float
        The effort's weight (dimensionless, module docstring; 0: none, the
        least time's torques as the solver found them).
    effort_time_optimal : float
        ``int (M1^2 + M2^2) dt`` (N^2 m^2 s) of the least-time solution
        (NaN for a smoothed solve).
    solver : str
    """

    time_optimal: float = float("nan")
    smoothing: float = 0.0
    effort_time_optimal: float = float("nan")
    solver: str = "clarabel"


def _clarabel():
    try:
        import clarabel
    except ImportError as exc:
        raise ValueError(f"{CLARABEL_INSTALL_HINT} ({exc})") from None
    return clarabel


class _Stop:
    """Set by ``interruptible`` on Ctrl-C; read by the solver's termination callback."""

    stop = False


class ConicMinTime:
    """Min-time velocity profiles along a path by cone programs, built once, solved many times.

    Parameters
    ----------
    dynamics : PathDynamics
    intervals : int
        ``N`` (the grid as ``path_nodes`` makes it), unless ``nodes`` is given.
    nodes : array (N+1,), optional
        The grid in ``p`` itself (``path_model.check_nodes``), e.g. refined.
    limits : iterable of str, optional
        Names of ``spec.LIMITS``; by default the torque and wheel-speed limits
        (``friction`` adds the friction cone). The drive's limits are the NLP's
        (``VelocityProfileProblem``): its gearbox switch is not convex.
    vary_design : bool
        Accept ``solve(params=...)`` (another design on the same path).
    """

    def __init__(self, dynamics: PathDynamics, intervals: int = 200, nodes=None,
                 limits: Iterable[str] | None = None, vary_design: bool = False):
        _clarabel()
        self.spec = objective_spec("min-time")
        self.limits = problem_limits(self.spec, limits)
        unsupported = [n for n in self.limits if n not in _CONIC_LIMITS]
        if unsupported or not set(_REQUIRED) <= set(self.limits):
            raise ValueError(f"the conic min-time takes the limits {', '.join(_CONIC_LIMITS)} (torque and "
                             f"wheel speed required), not {', '.join(unsupported) or 'these'}: "
                             "use VelocityProfileProblem")
        asks = cp.route_conditions(dynamics.tracking.path)
        if asks:
            raise ValueError(f"the conic min-time models no route conditions yet (this route has "
                             f"{', '.join(asks)}): use VelocityProfileProblem")
        if nodes is not None:
            nodes = check_nodes(nodes, dynamics.tracking.path.breakpoints)
            intervals = nodes.size - 1
        self.intervals = check_integer("intervals", intervals, minimum=2, maximum=MAX_INTERVALS)
        t0 = time.perf_counter()
        self.dynamics = dynamics
        self.params = dynamics.tracking.params
        self.vary_design = bool(vary_design)
        self.p_nodes = path_nodes(dynamics.tracking.path.breakpoints, self.intervals) if nodes is None \
            else nodes
        self.widths = np.diff(self.p_nodes)
        # The effort's node weights before the limits scale them (``_effort_weights``).
        self._node_widths, self._length = (np.r_[self.widths, 0.0] + np.r_[0.0, self.widths]) / 2, \
            float(np.sum(self.widths))
        self.model = PathModel(dynamics, self.p_nodes, model_outputs(self.limits), degree=1)
        # The trapezoidal NLP of the same problem: its primal vector carries the result
        # through postprocess (histories, dense check); it is never solved here.
        self.nlp = Transcription(self.model, self.spec, Scheme.parse("trapezoidal"), self.limits)
        self._index = self._nlp_index()
        self._designs: dict[bytes, np.ndarray] = {}
        self._solvers: dict[tuple, list] = {}
        self._stop = _Stop()
        self._rest = RestLoads(dynamics)
        self.build_time = time.perf_counter() - t0

    # ------------------------------------------------------------------ solve
    def solve(self, gamma: float | None = 0.0, torque_limit: float | None = None,
              wheel_speed_limit: float | None = None, friction: float | None = None,
              lift_off: float | None = None, params: RobotParams | None = None,
              smoothing: float = DEFAULT_SMOOTHING) -> MinTimeProfile:
        """The fastest rest-to-rest motion, smoothed unless ``smoothing`` is 0.

        Parameters
        ----------
        gamma : float
            Inclination (rad), in (-pi/2, pi/2); None is 0 (as for ``VelocityProfileProblem``).
        torque_limit, wheel_speed_limit, friction, lift_off : float
            N m, rad/s, the friction coefficient and the wheel-load margin (N),
            those the problem has.
        params : RobotParams, optional
            Another design on the same path (``vary_design``).
        smoothing : float
            The effort's weight (dimensionless, module docstring), in [0, 1];
            0 solves for the least time alone.

        Returns
        -------
        MinTimeProfile
            ``success=False`` with Clarabel's status for an infeasible or
            unsolved program, or the pre-check's (``infeasible_torque_limit``,
            ``infeasible_friction``) naming the limit that holding the robot breaks.
        """
        given = {"torque_limit": torque_limit, "wheel_speed_limit": wheel_speed_limit, "friction": friction,
                 "lift_off": lift_off}
        values = self._check_values(gamma, params, given)
        smoothing = check_number("smoothing", smoothing, non_negative=True)
        if smoothing > MAX_SMOOTHING:
            raise ValueError(f"smoothing must be at most {MAX_SMOOTHING:g} (the effort's weight), "
                             f"got {smoothing:g}")
        refused = self._precheck(values)
        if refused is not None:
            return refused
        V = self._node_values(values["params"])
        shares = None
        if "friction" in values and "F_long1" in self.model.columns:
            shares = self._first_shares(V, values)
        weights = smoothing * self._effort_weights(V, values) if smoothing > 0 else None
        final, _, spent = self._settled("smooth" if smoothing > 0 else "time", V, values, shares, weights)
        if final["status"] not in _SOLVED:
            return self._failed(final, values)
        iterations, solve_time = spent["iterations"], spent["time"]
        profile = profile_of(self.nlp, self.dynamics, final["x_nlp"], self._pvec(V, values), values,
                             final["status"], iterations, solve_time, "cold")
        T_star, effort_star = (final["T"], profile.effort) if smoothing == 0 else (np.nan, np.nan)
        what = f"smoothing {smoothing:g}" if smoothing > 0 else "the least time"
        message = (f"min-time (conic): T = {profile.duration:.6g} s ({what}), {iterations} iterations, "
                   f"{solve_time * 1e3:.0f} ms")
        return _as_min_time(profile, message=message, time_optimal=T_star, smoothing=smoothing,
                            effort_time_optimal=effort_star)

    def _effort_weights(self, V: np.ndarray, values: dict) -> np.ndarray:
        """``T_w / (2 tau^2 L) c_k`` (s / (N^2 m^2) per unit of ``p``), (N+1,): the effort's
        node weights at ``smoothing`` 1 (module docstring)."""
        cols = self.model.columns
        D = np.maximum(np.abs(V[cols["dalpha1"]][0]), np.abs(V[cols["dalpha2"]][0]))
        v = values["wheel_speed_limit"] / np.maximum(D, 1e-9)
        T_w = float(np.sum(self.widths / np.maximum(v[:-1], v[1:])))
        return T_w / (2 * values["torque_limit"] ** 2 * self._length) * self._node_widths

    def _first_shares(self, V: np.ndarray, values: dict) -> np.ndarray:
        """Load shares to start the per-wheel friction from: those of the fastest motion
        without the friction limit (a motion at the friction limit is fast too; the
        shares at rest led the iteration to a crawl on a flat corner), at rest should
        that not solve."""
        zero = np.zeros(self.intervals + 1)
        free = self._run("free", V, {k: v for k, v in values.items() if k != "friction"})
        if free["status"] in _SOLVED:
            return cp.load_shares(V, self.model.columns, values["gamma"], free["u"], free["b"])
        return cp.load_shares(V, self.model.columns, values["gamma"], zero, zero)

    def _settled(self, stage_name: str, V: np.ndarray, values: dict, shares: np.ndarray | None,
                 weights: np.ndarray | None = None) -> tuple:
        """A stage; with the per-wheel friction, repeated with the load shares of
        its last solution until they settle (``conic_program``). Returns the last
        solve, the shares it used, and the iterations and time of all its solves."""
        spent = {"iterations": 0, "time": 0.0}
        for _ in range(_SHARE_ROUNDS):
            stage = self._run(stage_name, V, values, weights, shares)
            spent = {k: spent[k] + stage[k] for k in spent}
            if stage["status"] not in _SOLVED or shares is None:
                break
            new = cp.load_shares(V, self.model.columns, values["gamma"], stage["u"], stage["b"])
            if float(np.max(np.abs(new - shares))) <= _SHARE_TOLERANCE:
                break
            shares = new
        return stage, shares, spent

    def _run(self, stage: str, V: np.ndarray, values: dict, weights: np.ndarray | None = None,
             shares: np.ndarray | None = None) -> dict:
        """One program, "fast" settings then "robust" should they not solve:
        ``"time"`` (min T, ``weights`` None) or ``"smooth"`` (min T + effort with ``weights``)."""
        cols, gamma = self.model.columns, values["gamma"]
        _, b, cones, groups = cp.constraints(V, cols, self.widths, values, shares, matrix=False)
        q = cp.objective(V, cols, self.intervals, gamma, weights, matrix=False)[1]
        design = tuple(None if x is None else np.asarray(x).tobytes()
                       for x in (V, values.get("friction"), weights, shares))
        # P and A, assembled only where a solver lacks them (a re-solve of gamma or limits does not)
        hessian = cache(lambda: cp.objective(V, cols, self.intervals, gamma, weights)[0])
        matrix = cache(lambda: cp.constraints(V, cols, self.widths, values, shares)[0])
        spent, iterations = 0.0, 0
        for mode in _MODES:
            clock = time.perf_counter()
            entry = self._solvers.get((stage, mode))
            if entry is None:
                clarabel = _clarabel()
                settings = clarabel.DefaultSettings()
                for name, value in _MODES[mode].items():
                    setattr(settings, name, value)
                solver = clarabel.DefaultSolver(hessian(), q, matrix(), b, cp.cone_list(cones, clarabel),
                                                settings)
                solver.set_termination_callback(lambda info: self._stop.stop)
                entry = self._solvers[(stage, mode)] = [solver, design]
            elif entry[1] != design:  # new matrix values, the same pattern
                entry[0].update(P=hessian().data, q=q, A=matrix().data, b=b)
                entry[1] = design
            else:
                entry[0].update(q=q, b=b)
            with interruptible(self._stop):
                sol = entry[0].solve()
            spent += time.perf_counter() - clock
            iterations += int(sol.iterations)
            status = str(sol.status).split(".")[-1]
            if status == "Solved" or status == "CallbackTerminated":
                break
        out = {"status": status, "iterations": iterations, "time": spent}
        if "Infeasible" in status:  # the certificate's weight on each limit's rows
            z = np.abs(np.asarray(sol.z, dtype=float))
            weight = {name: float(np.sum(z[a:b])) for name, (a, b) in groups.items()}
            out["binding"] = max(weight, key=weight.get)
        if status not in _SOLVED:
            return out
        return out | self._read(np.asarray(sol.x, dtype=float), V, values)

    def _read(self, x: np.ndarray, V: np.ndarray, values: dict) -> dict:
        """The solution as the trapezoidal NLP's primal vector, ``dp = sqrt(b)``."""
        N = self.intervals
        u, b = x[:N + 1], np.maximum(x[N + 1:2 * (N + 1)], 0.0)
        b[[0, -1]] = 0.0
        dp = np.sqrt(b)
        h = 2 * self.widths / (dp[:-1] + dp[1:])
        x_nlp = np.empty(self._index["n"])
        x_nlp[self._index["p"]], x_nlp[self._index["dp"]] = self.p_nodes, dp
        x_nlp[self._index["u"]], x_nlp[self._index["h"]] = u, h
        return {"x_nlp": x_nlp, "T": float(h.sum()), "u": u, "b": b}

    def _failed(self, stage: dict, values: dict) -> MinTimeProfile:
        what = {"PrimalInfeasible": "no motion meets the limits (the cone program is infeasible)",
                "AlmostPrimalInfeasible": "no motion meets the limits (nearly infeasible)",
                "CallbackTerminated": "stopped"}
        binding = stage.get("binding")
        why = f": the certificate points at the {binding.replace('_', ' ')}" if binding else ""
        message = (f"min-time (conic): {what.get(stage['status'], 'the solver did not converge')}{why} "
                   f"[clarabel: {stage['status']}, {stage['iterations']} iterations]")
        return _as_min_time(failure(self.nlp, stage["status"], message, values, stage["iterations"],
                                    stage["time"], "cold"))

    # ------------------------------------------------------------------ checks
    def _check_values(self, gamma, params, limit_values: dict) -> dict:
        gamma, params = check_case(0.0 if gamma is None else gamma, params, self.params, self.vary_design)
        if "lift_off" not in self.limits and limit_values.get("lift_off") is None:
            limit_values.pop("lift_off", None)  # a limit the committed spec may not know yet
        return {"gamma": gamma, "params": params.vector(),
                **solve_values(self.spec, self.limits, limit_values=limit_values)}

    def _precheck(self, values: dict) -> MinTimeProfile | None:
        """Refuse what no motion can meet: setting off from rest at the start or stopping
        at the end within the torque limit, the friction and the lift-off margin (``at_rest``)."""
        refusal = end_refusal(self._rest, values, ("torque_limit", "friction", "lift_off"))
        if refusal is None:
            return None
        return _as_min_time(failure(self.nlp, *refusal, values, 0, 0.0, "cold"))

    # ------------------------------------------------------------------ numbers
    def _node_values(self, params: np.ndarray) -> np.ndarray:
        key = np.asarray(params, dtype=float).tobytes()
        if key not in self._designs:
            if len(self._designs) >= _DESIGNS_KEPT:
                self._designs.pop(next(iter(self._designs)))
            self._designs[key] = self.model.node_values(params)
        return self._designs[key]

    def _pvec(self, V: np.ndarray, values: dict) -> np.ndarray:
        # (a limit left out, as for the shares' first solve, enters no figure read here)
        numbers = {k: 1.0 for k in self.nlp.parameter_names} | values | {"node_model": V}
        return self.nlp.parameter_vector(numbers)

    def _nlp_index(self) -> dict[str, np.ndarray]:
        """Positions of the nodes' p, dp, the controls and the durations in the NLP's primal vector."""
        opti, col = self.nlp.opti, self.nlp.collocation
        f = ca.Function("index", [opti.x], [ca.vec(col.X[0, :]), ca.vec(col.X[1, :]), ca.vec(col.U),
                                            ca.vec(self.nlp.h)])
        out = f(np.arange(opti.nx, dtype=float))
        return {k: np.asarray(v, dtype=float).ravel().astype(int)
                for k, v in zip(("p", "dp", "u", "h"), out, strict=True)} | {"n": opti.nx}


_PROFILE_FIELDS = tuple(f.name for f in fields(OptimalProfile))


def _as_min_time(profile: OptimalProfile, **extra) -> MinTimeProfile:
    return MinTimeProfile(**({name: getattr(profile, name) for name in _PROFILE_FIELDS} | extra))

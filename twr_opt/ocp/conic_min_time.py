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
and +1.5 N m from node to node). A second, lexicographic stage picks a smooth
motion among the nearly fastest: minimise the effort
``sum_k w_k (M1_k^2 + M2_k^2)`` (the trapezoidal ``int (M1^2 + M2^2) dt``
with the node weights ``w_k = (h_{k-1} + h_k)/2`` of the first stage, a
convex quadratic) subject to ``T <= (1 + smoothing) T*``. The slack the
zig-zag needs falls with ``N`` (about ``3e-4`` at ``N = 100``, ``1e-4`` at 400
on the paper's slope); ``DEFAULT_SMOOTHING`` leaves room for it at ``N >= 100``.
The result keeps ``T*`` (``time_optimal``) beside its own ``duration``.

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

import casadi as ca
import numpy as np
from scipy import sparse

from ..model.params import RobotParams
from ..util.checks import check_integer, check_number
from .collocation import Scheme
from .interrupt import interruptible
from .path_dynamics import PathDynamics
from .path_model import PathModel, check_nodes, path_nodes
from .postprocess import failure, profile_of
from .problem import MAX_INTERVALS
from .result import OptimalProfile
from .spec import objective_spec, problem_limits, solve_values
from .transcription import Transcription, model_outputs

__all__ = ["ConicMinTime", "MinTimeProfile", "DEFAULT_SMOOTHING", "CLARABEL_INSTALL_HINT"]

CLARABEL_INSTALL_HINT = "the conic min-time solver needs the clarabel package: pip install clarabel"
# Slack in T of the smoothing stage: 1e-3 of T (5 ms in 5.3 s) smooths the paper's
# min-time from N = 100 on (tests/test_ocp_smoothness.py, benchmarks/bench_ocp.py).
DEFAULT_SMOOTHING = 1e-3
# Clarabel's settings: "fast" first (no iterative refinement: half the time, the same
# optimum on the benchmarks), then its defaults should that not solve.
_BASE = {"verbose": False, "presolve_enable": False, "input_sparse_dropzeros": False, "max_threads": 1}
_MODES = {"fast": _BASE | {"iterative_refinement_enable": False}, "robust": _BASE}
_SOLVED = ("Solved", "AlmostSolved")
_CONIC_LIMITS = ("torque_limit", "wheel_speed_limit", "friction")
_REQUIRED = ("torque_limit", "wheel_speed_limit")
_DESIGNS_KEPT = 8
_HOLD_SAMPLES = 401  # the pre-check's grid of p (with the nodes)


@dataclass(frozen=True)
class MinTimeProfile(OptimalProfile):
    """An ``OptimalProfile`` of the conic min-time, with what the smoothing cost.

    Attributes
    ----------
    time_optimal : float
        ``T*`` (s), the least time of the first stage; ``duration`` is the
        smoothed motion's, at most ``(1 + smoothing) T*``.
    smoothing : float
        The relative slack in ``T`` of the smoothing stage (0: none, the
        first stage's torques as the solver found them).
    effort_time_optimal : float
        ``int (M1^2 + M2^2) dt`` (N^2 m^2 s) of the first stage's solution.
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
        self.model = PathModel(dynamics, self.p_nodes, model_outputs(self.limits), degree=1)
        # The trapezoidal NLP of the same problem: its primal vector carries the result
        # through postprocess (histories, dense check); it is never solved here.
        self.nlp = Transcription(self.model, self.spec, Scheme.parse("trapezoidal"), self.limits)
        self._index = self._nlp_index()
        self._designs: dict[bytes, np.ndarray] = {}
        self._solvers: dict[tuple, list] = {}
        self._stop = _Stop()
        self.build_time = time.perf_counter() - t0

    # ------------------------------------------------------------------ solve
    def solve(self, gamma: float = 0.0, torque_limit: float | None = None,
              wheel_speed_limit: float | None = None, friction: float | None = None,
              params: RobotParams | None = None, smoothing: float = DEFAULT_SMOOTHING) -> MinTimeProfile:
        """The fastest rest-to-rest motion, smoothed unless ``smoothing`` is 0.

        Parameters
        ----------
        gamma : float
            Inclination (rad), in (-pi/2, pi/2).
        torque_limit, wheel_speed_limit, friction : float
            N m, rad/s and the friction coefficient, those the problem has.
        params : RobotParams, optional
            Another design on the same path (``vary_design``).
        smoothing : float
            Relative slack in ``T`` for the second stage, in [0, 0.1]; 0 skips it.

        Returns
        -------
        MinTimeProfile
            ``success=False`` with Clarabel's status for an infeasible or
            unsolved program, or the pre-check's (``infeasible_torque_limit``,
            ``infeasible_friction``) naming the limit that holding the robot breaks.
        """
        values = self._check_values(gamma, torque_limit, wheel_speed_limit, friction, params)
        smoothing = check_number("smoothing", smoothing, non_negative=True)
        if smoothing > 0.1:
            raise ValueError(f"smoothing must be at most 0.1 (a relative slack in T), got {smoothing:g}")
        refused = self._precheck(values)
        if refused is not None:
            return refused
        V = self._node_values(values["params"])
        first = self._run("time", V, values)
        if first["status"] not in _SOLVED:
            return self._failed(first, values)
        final, note = first, ""
        if smoothing > 0:
            second = self._run("effort", V, values, (1 + smoothing) * first["t_sum"], first["weights"])
            if second["status"] in _SOLVED:
                final = second
            else:
                note = f"; the smoothing stage did not solve ({second['status']}): torques unsmoothed"
            iterations, solve_time = (first[k] + second[k] for k in ("iterations", "time"))
        else:
            iterations, solve_time = first["iterations"], first["time"]
        status = "Solved" if all(s["status"] == "Solved" for s in (first, final)) else "AlmostSolved"
        profile = profile_of(self.nlp, self.dynamics, final["x_nlp"], final["pvec"], values, status,
                             iterations, solve_time, "cold")
        used = smoothing if final is not first else 0.0
        message = (f"min-time (conic): T = {profile.duration:.6g} s, T* = {first['T']:.6g} s "
                   f"(smoothing {used:g}{note}), {iterations} iterations, {solve_time * 1e3:.0f} ms")
        return _as_min_time(profile, message=message, time_optimal=first["T"], smoothing=used,
                            effort_time_optimal=first["effort"])

    def _run(self, stage: str, V: np.ndarray, values: dict, T_bound: float | None = None,
             weights: np.ndarray | None = None) -> dict:
        """One stage, "fast" settings then "robust" should they not solve:
        ``"time"`` (min T) or ``"effort"`` (min effort at ``T <= T_bound``)."""
        A, b, cones = self._constraints(V, values, T_bound)
        P, q = self._objective(V, values, weights)
        design = (V.tobytes(), values.get("friction"), None if weights is None else weights.tobytes())
        spent, iterations = 0.0, 0
        for mode in _MODES:
            clock = time.perf_counter()
            entry = self._solvers.get((stage, mode))
            if entry is None:
                clarabel = _clarabel()
                settings = clarabel.DefaultSettings()
                for name, value in _MODES[mode].items():
                    setattr(settings, name, value)
                solver = clarabel.DefaultSolver(P, q, A, b, _cones(cones), settings)
                solver.set_termination_callback(lambda info: self._stop.stop)
                entry = self._solvers[(stage, mode)] = [solver, design]
            elif entry[1] != design:  # new matrix values, the same pattern
                entry[0].update(P=P.data, q=q, A=A.data, b=b)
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
        x_nlp = np.empty(self.nlp.opti.nx)
        x_nlp[self._index["p"]], x_nlp[self._index["dp"]] = self.p_nodes, dp
        x_nlp[self._index["u"]], x_nlp[self._index["h"]] = u, h
        pvec = self._pvec(V, values)
        effort = float(self.nlp.unpack(x_nlp, pvec)["effort"].item())
        return {"x_nlp": x_nlp, "pvec": pvec, "T": float(h.sum()), "effort": effort,
                "t_sum": float(np.sum(x[3 * (N + 1):])), "weights": (np.r_[h, 0.0] + np.r_[0.0, h]) / 2}

    def _failed(self, stage: dict, values: dict) -> MinTimeProfile:
        what = {"PrimalInfeasible": "no motion meets the limits (the cone program is infeasible)",
                "AlmostPrimalInfeasible": "no motion meets the limits (nearly infeasible)",
                "CallbackTerminated": "stopped"}
        message = (f"min-time (conic): {what.get(stage['status'], 'the solver did not converge')} "
                   f"[clarabel: {stage['status']}, {stage['iterations']} iterations]")
        return _as_min_time(failure(self.nlp, stage["status"], message, values, stage["iterations"],
                                    stage["time"], "cold"))

    # ------------------------------------------------------------------ checks
    def _check_values(self, gamma, torque_limit, wheel_speed_limit, friction, params) -> dict:
        gamma = check_number("gamma", gamma)
        if abs(gamma) >= np.pi / 2:
            raise ValueError(f"gamma must lie in (-pi/2, pi/2), got {gamma!r}")
        if params is not None and not self.vary_design:
            raise ValueError("this problem fixes the design at build; build it with vary_design=True "
                             "to solve other RobotParams")
        params = self.params if params is None else params
        if not isinstance(params, RobotParams):
            raise ValueError("params must be a RobotParams")
        limit_values = {"torque_limit": torque_limit, "wheel_speed_limit": wheel_speed_limit,
                        "friction": friction}
        return {"gamma": gamma, "params": params.vector(),
                **solve_values(self.spec, self.limits, limit_values=limit_values)}

    def _precheck(self, values: dict) -> MinTimeProfile | None:
        """Refuse what no motion can meet: holding the robot at rest somewhere on
        the path (every motion starts and ends at rest, and a slow one passes
        close to it) beyond the torque limit or the friction."""
        p = np.unique(np.r_[np.linspace(0.0, self.dynamics.p_end, _HOLD_SAMPLES), self.p_nodes])
        out = self.dynamics.evaluate(p, 0 * p, 0 * p, values["gamma"], values["params"])
        need = np.maximum(np.abs(out["M1"]), np.abs(out["M2"]))
        k = int(np.argmax(need))
        if need[k] > values["torque_limit"]:
            msg = (f"torque limit {values['torque_limit']:g} N m is below the {need[k]:.4g} N m needed "
                   f"to hold the robot at rest at p = {p[k]:.4g} (gravity and rolling resistance)")
            return _as_min_time(failure(self.nlp, "infeasible_torque_limit", msg, values, 0, 0.0, "cold"))
        if "friction" in values:
            mu, load = values["friction"], out["N1"] + out["N2"]
            grip = np.hypot(out["lam1"], out["lam2"])
            k = int(np.argmax(grip - mu * load))
            if grip[k] > mu * load[k]:
                need_mu = grip[k] / load[k] if load[k] > 0 else float("inf")
                msg = (f"friction {mu:g} is below the {need_mu:.4g} needed to hold the robot at rest at "
                       f"p = {p[k]:.4g} (the wheels slide)")
                return _as_min_time(failure(self.nlp, "infeasible_friction", msg, values, 0, 0.0, "cold"))
        return None

    # ------------------------------------------------------------------ numbers
    def _node_values(self, params: np.ndarray) -> np.ndarray:
        key = np.asarray(params, dtype=float).tobytes()
        if key not in self._designs:
            if len(self._designs) >= _DESIGNS_KEPT:
                self._designs.pop(next(iter(self._designs)))
            self._designs[key] = self.model.node_values(params)
        return self._designs[key]

    def _pvec(self, V: np.ndarray, values: dict) -> np.ndarray:
        numbers = values | {"node_model": V}
        return np.asarray(self.nlp.pack(*[numbers[k] for k in self.nlp.parameter_names]), dtype=float).ravel()

    def _nlp_index(self) -> dict[str, np.ndarray]:
        """Positions of the nodes' p, dp, the controls and the durations in the NLP's primal vector."""
        opti, col = self.nlp.opti, self.nlp.collocation
        f = ca.Function("index", [opti.x], [ca.vec(col.X[0, :]), ca.vec(col.X[1, :]), ca.vec(col.U),
                                            ca.vec(self.nlp.h)])
        out = f(np.arange(opti.nx, dtype=float))
        return {k: np.asarray(v, dtype=float).ravel().astype(int)
                for k, v in zip(("p", "dp", "u", "h"), out, strict=True)}

    def _objective(self, V: np.ndarray, values: dict, weights: np.ndarray | None):
        """``(P, q)``: ``sum t_k``, or ``sum_k w_k (M1_k^2 + M2_k^2)`` (P upper triangular)."""
        N = self.intervals
        n = 3 * (N + 1) + N
        q = np.zeros(n)
        k = np.arange(N + 1)
        rows, cols = np.r_[k, k, N + 1 + k], np.r_[k, N + 1 + k, N + 1 + k]
        vals = np.zeros(3 * (N + 1))
        if weights is None:
            q[3 * (N + 1):] = 1.0
        else:
            cg, sg = np.cos(values["gamma"]), np.sin(values["gamma"])
            for name in ("M1", "M2"):  # w (a u + b_ b + c)^2 = 1/2 x'Px + q'x + const
                a, b_, cc, cs = V[self.model.columns[name]]
                c = cc * cg + cs * sg
                vals += 2 * np.tile(weights, 3) * np.r_[a * a, a * b_, b_ * b_]
                q[k] += 2 * weights * a * c
                q[N + 1 + k] += 2 * weights * b_ * c
        return _csc(rows, cols, vals, (n, n)), q

    def _constraints(self, V: np.ndarray, values: dict, T_bound: float | None):
        """``(A, b, cones)`` of Clarabel's ``A x + s = b, s in K``; the pattern of
        ``A`` depends on the grid, the limits and the stage only."""
        N, w = self.intervals, self.widths
        nodes, k = np.arange(N + 1), np.arange(N)
        iu, ib, is_, it = nodes, N + 1 + nodes, 2 * (N + 1) + nodes, 3 * (N + 1) + k
        n = 3 * (N + 1) + N
        cg, sg = np.cos(values["gamma"]), np.sin(values["gamma"])
        col = self.model.columns

        def affine(name):  # (A, B, C(gamma)) at the nodes
            Vn = V[col[name]]
            return Vn[0], Vn[1], Vn[2] * cg + Vn[3] * sg

        rows, cols, vals, rhs, cones = [], [], [], [], []
        count = [0]

        def block(J, d, entries, b):
            """``J`` repeats of ``d`` rows; ``entries``: (row in the repeat, columns (J,),
            values (J,)); ``b``: (J, d) or broadcastable."""
            for r, c, v in entries:
                rows.append(count[0] + d * np.arange(J) + r)
                cols.append(np.broadcast_to(np.asarray(c), (J,)))
                vals.append(np.broadcast_to(np.asarray(v, dtype=float), (J,)))
            rhs.append(np.broadcast_to(np.asarray(b, dtype=float), (J, d)).ravel())
            count[0] += J * d

        # ---- equalities: the defects, rest at both ends
        block(N, 1, [(0, iu[:-1], 1.0), (0, iu[1:], 1.0), (0, ib[:-1], 1 / w), (0, ib[1:], -1 / w)], 0.0)
        block(4, 1, [(0, [ib[0], ib[-1], is_[0], is_[-1]], 1.0)], 0.0)
        cones.append(("zero", N + 4))
        # ---- linear inequalities: torque box, wheel speeds, the time bound
        tau, start = values["torque_limit"], count[0]
        for name in ("M1", "M2"):
            a, bq, c = affine(name)
            for sign in (1.0, -1.0):
                block(N + 1, 1, [(0, iu, sign * a), (0, ib, sign * bq)], (tau - sign * c)[:, None])
        D = np.maximum(np.abs(V[col["dalpha1"]][0]), np.abs(V[col["dalpha2"]][0]))[1:-1]
        b_max = (values["wheel_speed_limit"] / np.maximum(D, 1e-9)) ** 2
        block(N - 1, 1, [(0, ib[1:-1], 1.0)], b_max[:, None])
        if T_bound is not None:
            rows.append(np.full(N, count[0])), cols.append(it), vals.append(np.ones(N))
            rhs.append(np.array([T_bound]))
            count[0] += 1
        cones.append(("nonneg", count[0] - start))
        # ---- cones: friction, s^2 <= b, time, effort
        if "friction" in values:
            mu = values["friction"]
            (aN1, bN1, cN1), (aN2, bN2, cN2) = affine("N1"), affine("N2")
            (al1, bl1, cl1), (al2, bl2, cl2) = affine("lam1"), affine("lam2")
            block(N + 1, 3, [(0, iu, -mu * (aN1 + aN2)), (0, ib, -mu * (bN1 + bN2)),
                             (1, iu, -al1), (1, ib, -bl1), (2, iu, -al2), (2, ib, -bl2)],
                  np.column_stack([mu * (cN1 + cN2), cl1, cl2]))
            cones.append(("soc", 3, N + 1))
        # (b + 1, 2 s, b - 1) in SOC: s^2 <= b
        block(N - 1, 3, [(0, ib[1:-1], -1.0), (1, is_[1:-1], -2.0), (2, ib[1:-1], -1.0)], [1.0, 0.0, -1.0])
        cones.append(("soc", 3, N - 1))
        # (t + y, 2 sqrt(2 dp), t - y) in SOC: t y >= 2 dp, y = s_k + s_k+1
        block(N, 3, [(0, it, -1.0), (0, is_[:-1], -1.0), (0, is_[1:], -1.0),
                     (2, it, -1.0), (2, is_[:-1], 1.0), (2, is_[1:], 1.0)],
              np.column_stack([0 * w, 2 * np.sqrt(2 * w), 0 * w]))
        cones.append(("soc", 3, N))
        A = _csc(*(np.concatenate(x) for x in (rows, cols, vals)), (count[0], n))
        return A, np.concatenate(rhs), cones


def _csc(rows, cols, vals, shape) -> sparse.csc_matrix:
    """A CSC matrix with every entry kept (zeros too) in (column, row) order: the
    same pattern gives the same ``data`` order, for Clarabel's updates."""
    order = np.lexsort((rows, cols))
    indptr = np.r_[0, np.cumsum(np.bincount(cols, minlength=shape[1]))]
    return sparse.csc_matrix((vals[order], rows[order], indptr), shape=shape)


def _as_min_time(profile: OptimalProfile, **extra) -> MinTimeProfile:
    return MinTimeProfile(**({f.name: getattr(profile, f.name) for f in fields(OptimalProfile)} | extra))


def _cones(spec) -> list:
    """Clarabel's cone list from ``(kind, size[, repeats])`` triples."""
    clarabel = _clarabel()
    out = []
    for item in spec:
        if item[0] == "zero":
            out.append(clarabel.ZeroConeT(item[1]))
        elif item[0] == "nonneg":
            out.append(clarabel.NonnegativeConeT(item[1]))
        else:
            out += [clarabel.SecondOrderConeT(item[1]) for _ in range(item[2])]
    return out

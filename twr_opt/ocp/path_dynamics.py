"""The robot on a fixed path: torques as functions of ``(p, dp/dt, d2p/dt2)``.

With the configuration along the path fixed by the geometry (``tracking.py``),
every quantity of the inverse dynamics is a function of the path parameter
and its first two time derivatives; the torques take the form
``M = a(p) ddp + b(p) dp^2 + c(p)`` (docs/conventions.md). The heading ``beta(p)`` is
integrated once at tight tolerance and held as a B-spline; its derivatives
come from the exact tracking law evaluated on it, not from the spline.
This module knows nothing of collocation.

Both load models of the robot (``model.loads``) are available: ``"dynamic"``
(the default: normal loads from the dynamics, the caster at its contact
below F, which needs the bracket angle ``psi(p)`` of the geometry) and
``"paper"`` (eqs. 18/24). In the dynamic model the rolling resistance
opposes each wheel's rotation; along the path a wheel turns with
``dalpha_i = D_i(p) dp`` and ``dp >= 0``, so its sign is that of ``D_i(p)``,
smoothed as ``tanh(D_i(p) / SIGN_WIDTH)``: a function of ``p`` only, which keeps
every output affine in ``(ddp, dp^2, cos gamma, sin gamma)`` (``path_model``).
At rest the sign is that of the motion about to start (the holding torques
carry the rolling resistance, as in the paper's model).
"""

from __future__ import annotations

import math
from functools import cached_property

import casadi as ca
import numpy as np

from ..model.loads import parse_load_model
from ..model.params import PARAM_NAMES, RobotParams
from ..model.robot import MappedEvaluator, as_samples, bind_params, model_functions
from ..path.route import Route
from ..path.tracking import PathTracking
from ..util.c_library import address
from ..util.uniform_cubic import UniformCubic
from .conditions import RouteConditions

__all__ = ["PathDynamics", "ALONG_PATH_OUTPUTS", "MODEL_INPUTS", "SIGN_WIDTH", "geometry_samples",
           "refuse_wheel_reversal"]

ALONG_PATH_OUTPUTS = ("M1", "M2", "lam1", "lam2", "N1", "N2", "dalpha1", "dalpha2",
                      "dbeta", "ddbeta", "v_A", "dv_A", "ddalpha1", "ddalpha2",
                      "N3", "mu1", "mu2", "F_long1", "F_long2", "lam_perp")
# Width of the smoothed rolling sign along the path, in dalpha_i/dp (rad per unit of p):
# at 0.3 m/s the same as tanh(dalpha_i / 0.003 rad/s), a rim speed of 0.25 mm/s.
SIGN_WIDTH = 0.01
# Evaluations of at least this many samples (a result's dense check) run as native
# code: for the path's own design its bound function (one library per path, layout,
# load model and design), for other designs one with the robot parameters as inputs
# (one library per path, layout and load model); each compiled once (~0.25 s) and
# kept on disk (``model.native``).
NATIVE_SAMPLES = 1000
_SPLINE_NAMES = ("beta", "psi", "alpha1", "alpha2", "alpha3")
MODEL_INPUTS = ("p", "dp", "ddp", "beta", "psi", "gamma")  # the rows of evaluate's input block
# The geometry's grid: 4001 points on the paper's path (2.8 m, 1400 a metre), and on a longer
# route SAMPLES_PER_METRE. With 4001 on an 83 m route (48 a metre) the splines' kinks left the
# interval polynomials of the dynamics 3e-6 off (MODEL_TOLERANCE 1e-9), and a min-time result
# was judged invalid for a model error of 2e-6 N m; 1000 a metre: 2e-7 at N = 100, 2e-8 at 300
# (0.6 s to build at 64001). MAX_SAMPLES bounds the memory (30 bytes a point a spline).
GEOMETRY_SAMPLES, SAMPLES_PER_METRE, MAX_SAMPLES = 4001, 1000, 400_001


def geometry_samples(p_end: float) -> int:
    """The default grid of ``PathDynamics`` on a path ``p_end`` m long (module notes)."""
    return int(min(MAX_SAMPLES, max(GEOMETRY_SAMPLES, math.ceil(SAMPLES_PER_METRE * p_end) + 1)))


class PathDynamics:
    """Inverse dynamics along the path of ``tracking``.

    Parameters
    ----------
    tracking : PathTracking
    samples : int, optional
        Grid of the geometry integration and of the splines (uniform in p); by default
        ``geometry_samples(p_end)``.
    wheel_loads : {"dynamic", "paper"}
        The load model (module notes).
    """

    def __init__(self, tracking: PathTracking, samples: int | None = None, wheel_loads: str = "dynamic"):
        self.tracking = tracking
        samples = geometry_samples(tracking.path.p_end) if samples is None else samples
        self.layout = tracking.layout
        self.wheel_loads = parse_load_model(wheel_loads)
        self.profile = tracking.geometry(n=samples, margin=0.02 * tracking.path.p_end)
        # Cubic not-a-knot interpolating splines of the geometric configuration; beta
        # and psi feed the dynamics, the others only the reported histories. Numbers
        # come from scipy's fit evaluated cell by cell on the uniform grid (``util.uniform_cubic``:
        # a twentieth of CasADi's time on a dense check, a fifth of scipy's); ``splines``
        # are CasADi's of the same data and end conditions, for symbolic use
        # (expandable to SX), equal to them to 1e-13 rad.
        self._splines = {name: UniformCubic(self.profile.p, getattr(self.profile, name))
                         for name in _SPLINE_NAMES}
        # beta and psi as one spline of two columns: one cell search for both (the same numbers).
        self._beta_psi = UniformCubic(self.profile.p, np.c_[self.profile.beta, self.profile.psi])
        self._evaluators: dict[bytes, MappedEvaluator] = {}
        self._native: MappedEvaluator | None = None
        self._own_params = np.asarray(tracking.params.vector(), dtype=float).tobytes()
        self._held: dict[tuple, dict] = {}  # (slope, design, ends): the loads holding the robot there

    @property
    def p_end(self) -> float:
        return self.tracking.path.p_end

    @cached_property
    def conditions(self) -> RouteConditions:
        """What the path asks besides the robot's limits (per-segment grades, speed
        limits, friction; end speeds): ``conditions.RouteConditions``."""
        return RouteConditions.of(self.tracking.path)

    @cached_property
    def function(self) -> ca.Function:
        """``along_path(p, dp, ddp, beta, psi, gamma, params) -> ALONG_PATH_OUTPUTS``:
        ``M1, M2`` (N m), ``lam1, lam2, N1, N2`` (N), ``dalpha1, dalpha2`` (rad/s),
        ``dbeta`` (rad/s), ``ddbeta`` (rad/s^2), ``v_A`` (m/s), ``dv_A`` (m/s^2),
        ``ddalpha1, ddalpha2`` (rad/s^2), ``N3`` (N, the caster), ``mu1, mu2``
        (friction each drive wheel needs), ``F_long1, F_long2`` (N, ground force
        along the heading on each wheel), ``lam_perp`` (N, the axle's side
        force); an SX function.

        ``beta`` and ``psi`` are inputs so that an optimisation can carry them
        as states and stay free of splines; on the exact geometry they equal
        ``beta_of(p)`` and ``psi_of(p)``.
        """
        p, dp, ddp, beta, psi, gamma = (ca.SX.sym(n) for n in ("p", "dp", "ddp", "beta", "psi", "gamma"))
        params = ca.SX.sym("params", len(PARAM_NAMES))
        dbeta_dp, c, ddbeta_dp2, dc_dp = self._geometry(p, beta)
        dbeta = dbeta_dp * dp
        ddbeta = ddbeta_dp2 * dp**2 + dbeta_dp * ddp
        v_A = c * dp
        dv_A = c * ddp + dc_dp * dp**2
        r, l1 = params[PARAM_NAMES.index("r")], params[PARAM_NAMES.index("l1")]
        side = self.layout.wheel1_side
        dalpha1 = v_A / r - side * dbeta * l1 / r  # eqs. (5)/(10)
        dalpha2 = v_A / r + side * dbeta * l1 / r
        ddalpha1 = dv_A / r - side * ddbeta * l1 / r  # their time derivatives
        ddalpha2 = dv_A / r + side * ddbeta * l1 / r
        functions = model_functions(self.layout, self.wheel_loads)
        args = (beta, dbeta, ddbeta, v_A / r, dv_A / r, gamma, psi)
        if self.wheel_loads == "dynamic":
            # The rolling signs of the wheels' rotation for dp > 0: those of dalpha_i/dp.
            D1, D2 = (c - side * dbeta_dp * l1) / r, (c + side * dbeta_dp * l1) / r
            signs = ca.vertcat(ca.tanh(D1 / SIGN_WIDTH), ca.tanh(D2 / SIGN_WIDTH))
            out = functions["inverse_dynamics_signed_body"](*args, signs, params)
        else:
            out = functions["inverse_dynamics_full_body"](*args, params)
        full = dict(zip(functions["inverse_dynamics_full_body"].name_out(), out, strict=True))
        full |= {"dalpha1": dalpha1, "dalpha2": dalpha2, "dbeta": dbeta, "ddbeta": ddbeta, "v_A": v_A,
                 "dv_A": dv_A, "ddalpha1": ddalpha1, "ddalpha2": ddalpha2,
                 "lam_perp": -ca.sin(beta) * full["lam1"] + ca.cos(beta) * full["lam2"]}
        return ca.Function("along_path", [p, dp, ddp, beta, psi, gamma, params],
                           [full[k] for k in ALONG_PATH_OUTPUTS],
                           ["p", "dp", "ddp", "beta", "psi", "gamma", "params"], list(ALONG_PATH_OUTPUTS))

    def bound_function(self, params: np.ndarray) -> ca.Function:
        """``function`` with the robot parameters fixed to numbers:
        ``(p, dp, ddp, beta, psi, gamma) -> ...``; constants fold, common
        subexpressions merge (about a third of the operations)."""
        return bind_params(self.function, np.asarray(params, dtype=float))

    @cached_property
    def heading_rate(self) -> ca.Function:
        """``heading_rate(p, beta) -> dbeta_dp``: the tracking law (docs/conventions.md), SX."""
        p, beta = ca.SX.sym("p"), ca.SX.sym("beta")
        return ca.Function("heading_rate", [p, beta], [self._geometry(p, beta)[0]],
                           ["p", "beta"], ["dbeta_dp"])

    def beta_of(self, p) -> np.ndarray:
        """The exact heading along the path (rad), from the spline of the geometry."""
        return self.spline_at("beta", p)

    def psi_of(self, p) -> np.ndarray:
        """The bracket angle along the path (rad), from the spline of the geometry."""
        return self.spline_at("psi", p)

    def spline_at(self, name: str, p) -> np.ndarray:
        """The geometry's spline ``name`` (one of beta, psi, alpha1, alpha2, alpha3) at ``p`` (1-D)."""
        return self._splines[name](np.atleast_1d(np.asarray(p, dtype=float)))

    @cached_property
    def splines(self) -> dict[str, ca.Function]:
        """The geometry's splines as CasADi functions ``p -> value`` (for symbolic use)."""
        return {name: ca.interpolant(name, "bspline", [self.profile.p], getattr(self.profile, name))
                for name in _SPLINE_NAMES}

    @cached_property
    def _geometry(self) -> ca.Function:
        return self._geometry_function()

    def _geometry_function(self) -> ca.Function:
        # (p, beta) -> (dbeta_dp, c, ddbeta_dp2, dc_dp): the parameter-free part
        # of PathTracking.functions["geometry"] (psi does not enter these).
        g = self.tracking.functions["geometry"]
        p, beta = ca.SX.sym("p"), ca.SX.sym("beta")
        out = g(p, beta, 0)
        return ca.Function("path_geometry", [p, beta], [out[0], out[1], out[6], out[7]],
                           ["p", "beta"], ["dbeta_dp", "c", "ddbeta_dp2", "dc_dp"])

    def evaluate(self, p, dp, ddp, gamma, params: np.ndarray, beta=None, psi=None,
                 route_grades: bool = True, block: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Every output of ``function`` at 1-D arrays ``p, dp, ddp`` (and ``beta``,
        ``psi``, by default the exact ``beta_of(p)``, ``psi_of(p)``); ``gamma``
        (rad) a number or one per sample. With ``route_grades`` a route's segment
        that sets its own grade has it (``conditions``), the others ``gamma``. ``block``:
        a C-contiguous array (6, n) whose first rows are ``p, dp, ddp`` (a result's check
        grid writes them there), the model's other inputs then written into it."""
        p, dp, ddp = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (p, dp, ddp))
        if route_grades and self.conditions.has_grades and np.ndim(gamma) == 0:
            gamma = self.conditions.grade(p, gamma)
        # The path's own design, as its vector (what a result's check passes): known finite.
        own = isinstance(params, np.ndarray) and params.dtype == np.float64 and params.ndim == 1 \
            and params.tobytes() == self._own_params
        if not own:
            params = _design_vector(params)
            own = params.tobytes() == self._own_params
        # Other designs share one library with the parameters as inputs; once it is
        # compiled, every evaluation of them is native: one rounding for a result's numbers.
        parametric = not own and (p.size >= NATIVE_SAMPLES or self._native is not None)
        names = (*MODEL_INPUTS, *PARAM_NAMES) if parametric else MODEL_INPUTS
        if beta is None and psi is None:
            ready = block if not parametric and _holds(block, p, dp, ddp) else None
            inputs = self._spline_block(names, p, dp, ddp, gamma, params if parametric else (), ready)
        else:
            beta = self.beta_of(p) if beta is None else beta
            psi = self.psi_of(p) if psi is None else psi
            inputs, _ = as_samples(names, [p, dp, ddp, beta, psi, gamma, *(params if parametric else ())])
        if own:
            # The path's own design: always its bound function (constants folded, half the
            # operations), native once an evaluation is large; the two round alike.
            evaluator = self._evaluator(params)
            if p.size >= NATIVE_SAMPLES:
                evaluator.compile_now()
        else:
            evaluator = self._native_evaluator() if parametric else None
            if evaluator is None:  # no compiler: the design's bound function, the inputs as they are
                evaluator, inputs = self._evaluator(params), inputs[:len(MODEL_INPUTS)]
        out = evaluator.on_block(inputs)
        return {"beta": inputs[3], "psi": inputs[4]} | dict(zip(ALONG_PATH_OUTPUTS, out, strict=True))

    def _spline_block(self, names, p, dp, ddp, gamma, params, block=None) -> np.ndarray:
        """The model's inputs as one block (``as_samples``; ``block`` where it holds ``p, dp,
        ddp`` already), ``beta`` and ``psi`` written into their rows by the path's spline, the
        block checked once (a result's check reads this right after a solve: a pass fewer over
        it than ``as_samples`` and a check of the spline's)."""
        shape = p.shape
        gamma = gamma if isinstance(gamma, float) else np.asarray(gamma, dtype=float)
        if not (p.size and len(shape) == 1 and dp.shape == shape and ddp.shape == shape
                and getattr(gamma, "shape", ()) in ((), shape)):
            as_samples(names, [p, dp, ddp, 0.0, 0.0, gamma, *params])  # names what is wrong
        if block is None:
            inputs = np.empty((len(names), p.size))
            inputs[0], inputs[1], inputs[2] = p, dp, ddp
        else:
            inputs = block
        inputs[5] = gamma
        if len(params):
            inputs[6:] = np.asarray(params, dtype=float)[:, None]
        self._beta_psi(inputs[0], out=inputs[3:5])
        # A finite sum has every term finite (a NaN or an infinity carries through it): one
        # pass without a mask of the block; the test itself where it overflows or fails.
        if not math.isfinite(float(inputs.sum())) and not np.isfinite(inputs).all():
            as_samples(names, [p, dp, ddp, 0.0, 0.0, gamma, *params])  # names a non-finite input
            raise ValueError("p lies where the path's spline of beta and psi overflows")
        return inputs

    def holding(self, ends, gamma: float, params: np.ndarray) -> dict[str, np.ndarray]:
        """``evaluate`` at rest at the places ``ends`` (a route's segments with grades of their
        own on them): the loads that hold the robot still there, kept for the latest few
        slopes, designs and places asked (a result with a wait at an end reads them; a sweep or
        a warm re-solve goes back and forth between a few)."""
        ends = np.asarray(ends, dtype=float)
        key = (float(gamma), np.asarray(params, dtype=float).tobytes(), ends.tobytes())
        found = self._held.get(key)
        if found is None:
            found = self._held[key] = self.evaluate(ends, 0.0 * ends, 0.0 * ends, gamma, params)
            for v in found.values():  # shared by the results that read them
                v.flags.writeable = False
            if len(self._held) > 8:
                self._held.pop(next(iter(self._held)))
        return found

    def _native_evaluator(self) -> MappedEvaluator | None:
        """``function`` as native code, every robot parameter a scalar input (so
        that one library serves every design); None where it cannot be compiled."""
        if self._native is None:
            f = self.function
            inputs = [ca.SX.sym(name) for name in MODEL_INPUTS]
            params = [ca.SX.sym(name) for name in PARAM_NAMES]
            scalar = ca.Function("along_path_scalar", inputs + params, f(*inputs, ca.vertcat(*params)),
                                 [*MODEL_INPUTS, *PARAM_NAMES], f.name_out())
            self._native = MappedEvaluator(scalar, native=True)
            self._native(scalar.name_in(), [0.0] * scalar.n_in())  # compiles, or finds it cannot
        return self._native if self._native.native is not False else None

    def _evaluator(self, params) -> MappedEvaluator:
        """A zero-copy evaluator of ``bound_function(params)``, one per design (the
        latest few kept): the buffer interface spares the DM conversions that cost
        more than the evaluation, and it compiles to native code once much used."""
        key = np.asarray(params, dtype=float).tobytes()
        found = self._evaluators.get(key)
        if found is None:
            found = self._evaluators[key] = MappedEvaluator(self.bound_function(params))
            if len(self._evaluators) > 8:
                self._evaluators.pop(next(iter(self._evaluators)))
        return found


def _holds(block, p, dp, ddp) -> bool:
    """Whether ``block`` is a C-contiguous float array (6, n) whose rows 0-2 are ``p, dp, ddp``."""
    if not (isinstance(block, np.ndarray) and block.dtype == np.float64 and block.flags.c_contiguous
            and block.shape == (len(MODEL_INPUTS), p.size)):
        return False
    first, step = address(block), block.strides[0]
    return all(row.strides == block.strides[1:] and address(row) == first + k * step
               for k, row in enumerate((p, dp, ddp)))


def _design_vector(params) -> np.ndarray:
    """``params`` (a ``RobotParams`` or its ``vector()``) as the model takes it, checked: a
    missing or non-finite parameter would give NaN everywhere, silently."""
    if isinstance(params, RobotParams):
        return params.vector()
    vector = np.asarray(params if params is not None else (), dtype=float).ravel()
    if vector.shape != (len(PARAM_NAMES),) or not np.all(np.isfinite(vector)):
        raise ValueError(f"params must be a RobotParams or its {len(PARAM_NAMES)} finite parameters "
                         f"(RobotParams.vector(), in the order of PARAM_NAMES), got {params!r}")
    return vector


def refuse_wheel_reversal(dynamics: PathDynamics) -> PathDynamics:
    """``dynamics``, unless a drive wheel turns backwards somewhere along its path under the
    loads from the dynamics: then a one-line ``ValueError`` naming the segment, the wheel, where,
    and the axle midpoint's least turning radius against the half track.

    A wheel reverses where A turns on a radius ``c / |dbeta/dp|`` below ``l1`` (the centre of
    rotation between the wheels). Its rolling resistance then flips sign within
    ``SIGN_WIDTH / |dD_i/dp|`` of p (42 um where H rounds an arc of 5 cm with d = 0.27 m), a step
    no interval polynomial of ``path_model`` or interval of the dense check resolves: min-time
    there ran 4 refinements (226 s) to an invalid result, its torques 0.058 N m off the full
    model's. The paper's loads (rolling resistance always against forward rolling) are not refused.
    """
    if dynamics.wheel_loads != "dynamic":
        return dynamics
    g, params, path = dynamics.profile, dynamics.tracking.params, dynamics.tracking.path
    on = (g.p >= 0.0) & (g.p <= path.p_end)
    p, c, rate = g.p[on], g.c[on], g.dbeta_dp[on]
    side = dynamics.layout.wheel1_side
    for wheel, D in ((1, c - side * rate * params.l1), (2, c + side * rate * params.l1)):
        back = np.flatnonzero(D < 0)
        if back.size == 0:
            continue
        k0 = back[0]
        k1 = back[-1] if back[-1] - k0 + 1 == back.size else back[np.argmax(np.diff(back) > 1)]
        radius = float(np.min(c / np.maximum(np.abs(rate), 1e-300)))
        if isinstance(path, Route):
            j = int(path.segment_at(np.array([p[k0]]))[0])
            where = f"route.segment[{j}] ({path.kinds[j]})"
        else:
            where = f"path segment {int(np.searchsorted(path.breakpoints, p[k0], side='right')) - 1}"
        d = dynamics.tracking.d
        raise ValueError(
            f"{where}: drive wheel {wheel} turns backwards from p = {p[k0]:.4g} to {p[k1]:.4g} (the axle "
            f"midpoint turns on a radius down to {radius:.3g} m, inside the half track l1 = {params.l1:g} m, "
            f"with H {d:g} m ahead): the loads from the dynamics flip its rolling resistance there, which "
            "the optimiser's path model cannot follow; widen the turn (entered straight, an arc of radius "
            f">= sqrt(d^2 + l1^2) = {math.hypot(d, params.l1):.3g} m keeps both wheels rolling forward) "
            "or use --wheel-loads paper")
    return dynamics

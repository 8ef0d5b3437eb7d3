"""The velocity-profile NLP: variables, objective and constraints on a grid that follows the path.

The state is ``(p, dp/dt)``, the control ``d2p/dt2``. The heading is not a
state: following the path with ``H`` fixes ``beta(p)`` by the geometry
(docs/conventions.md), so every output of the inverse dynamics is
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
Mid-path (a slope's S-bend, across it) the optimum crawls instead; where a
Gauss scheme's polynomials run back along the path over such an interval, the
mesh refinement holds it forward at the dense samples (``forward``).

The structure (objective, scheme, grid, which limits exist) is fixed here;
the numbers sweeps change are ``opti.parameter``s.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..drive.envelope import envelope_terms
from ..drive.params import DRIVE_FIELDS
from ..util.in_place import InPlaceCall
from .collocation import Scheme, make_collocation
from .conditions import RouteConditions
from .joints import JointSides
from .parameter_values import ParameterValues
from .path_model import PathModel, check_forward
from .spec import Objective

__all__ = ["Transcription", "H_MIN"]

H_MIN = 1e-4  # s, shortest interval: keeps the durations away from zero
# Width (W) of the drive's smoothed gearbox switch and battery max(P, 0) in the NLP, where
# every solve starts (drive/envelope.py bounds the effect). It is a parameter: drive_smoothing.py
# narrows it where it misses the battery energy, or widens it to start. The envelope's default
# 0.01 W made the min-energy optimum, which coasts at the switch, too stiff for IPOPT (24 V
# 40:1 drive, regeneration 0.5: no convergence in 1000 iterations); the results are checked
# by the exact model between the nodes all the same (postprocess.py).
DRIVE_EPS = 0.2

# Path-model outputs each limit needs.
_DRIVE_OUTPUTS = ("dalpha1", "dalpha2", "ddalpha1", "ddalpha2")
_LIMIT_OUTPUTS = {"torque_limit": (), "wheel_speed_limit": ("dalpha1", "dalpha2"),
                  "friction": ("F_long1", "F_long2", "lam_perp", "N1", "N2"), "lift_off": ("N1", "N2", "N3"),
                  "drive": _DRIVE_OUTPUTS,
                  "current_rms": _DRIVE_OUTPUTS}


def model_outputs(limits: tuple[str, ...]) -> tuple[str, ...]:
    """The path-model outputs a problem with ``limits`` evaluates (the torques always)."""
    return tuple(dict.fromkeys(("M1", "M2") + sum((_LIMIT_OUTPUTS[n] for n in limits), ())))


class Transcription:
    """The NLP of one problem, built once, as plain CasADi objects.

    Parameters
    ----------
    model : PathModel
        The path dynamics as numbers (its nodes are the grid).
    objective : Objective
    scheme : Scheme
    limits : tuple of str
        Names of ``spec.LIMITS`` the problem has.

    Attributes
    ----------
    nlp : dict
        ``{"x", "p", "f", "g"}`` for ``casadi.nlpsol``.
    bounds : casadi.Function
        ``p -> (lbg, ubg)``.
    lbx, ubx : ndarray (nx,)
        Simple bounds (the nodes' p fixed, durations >= ``H_MIN``, waits >= 0).
    pack : casadi.Function
        The named parameters (``parameter_names``) -> ``p`` (``parameter_vector``
        does the same with numpy).
    extract : casadi.Function
        ``(x, p) ->`` the arrays of ``extract_names``.
    collocation : Collocation
    """

    def __init__(self, model: PathModel, objective: Objective, scheme: Scheme, limits: tuple[str, ...],
                 conditions: RouteConditions | None = None, forward=None):
        opti = self.opti = ca.Opti()
        self.model, self.objective, self.scheme, self.limits = model, objective, scheme, limits
        p_nodes = model.p_nodes
        N = p_nodes.size - 1
        cond = self.conditions = conditions or RouteConditions.of(model.dynamics.tracking.path)
        # The segment of each interval (a joint node belongs to the segment after it), and the
        # path's parameter speed |P'(p)| at the nodes (H's speed is dp |P'|).
        self.interval_segment = cond.segment_at(0.5 * (p_nodes[:-1] + p_nodes[1:]))
        self.node_scale = model.dynamics.tracking.path.parameter_speed(p_nodes)
        # ---- parameters (declaration order = order in opti.p)
        par = {"gamma": opti.parameter(), "node_model": opti.parameter(model.n_columns, N + 1)}
        if model.jump_nodes.size:  # the outputs before each curvature jump (``joints.py``)
            par["joint_model"] = opti.parameter(model.n_columns, model.jump_nodes.size)
        if scheme.has_interior_points:
            par["model"] = opti.parameter(model.rows, N)
        if objective.fixed_duration:
            par["duration"] = opti.parameter()
        for name in limits:
            par[name] = opti.parameter()
        if objective.weighted:
            par["weight"] = opti.parameter()
        if "drive" in limits:
            par["drive"] = opti.parameter(len(DRIVE_FIELDS))
            par["drive_eps"] = opti.parameter()  # the smoothing's width (W): a solve may narrow it
        # ---- variables: interval durations, states (p, dp/dt) and the control d2p/dt2
        h = opti.variable(1, N)
        # Min-torque may wait at rest at the start and the end (where holding the robot
        # is cheap, on a slope it does, for seconds): with the nodes at fixed p only
        # a wait of its own represents that, not a crawl through the first interval.
        dwell = opti.variable(2) if objective.fixed_duration else None
        T = ca.sum2(h) + (ca.sum1(dwell) if dwell is not None else 0)
        x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 1)
        ode = ca.Function("path_ode", [x, u], [ca.vertcat(x[1], u)], ["x", "u"], ["xdot"])
        col = self.collocation = make_collocation(opti, scheme, N, ode, h, _path_ode_values)
        self.joints = JointSides(model, cond, self.interval_segment, col)
        out = self._outputs(par, col.interval, col.fraction, col.x, col.u)
        # What each column of ``out`` is, for the per-segment limits: segment, speed, |P'|.
        columns = {"segment": self.interval_segment[col.interval], "dp": col.x[1, :],
                   "scale": self._point_scale(col.interval, col.fraction)}
        sides = self.joints.quadrature_sides(par)

        def integral(at_points, term):
            """``col.integral`` of ``at_points``, a node shared at a joint where the grade
            changes on the grade of each interval it closes and opens (``term`` of its outputs)."""
            total = col.integral(at_points)
            for weight, before, after in sides:
                total = total + weight * (term(before) - term(after))
            return total

        effort = integral(out["M1"] ** 2 + out["M2"] ** 2, lambda o: o["M1"] ** 2 + o["M2"] ** 2)
        ends = self.interval_segment[[0, -1]]
        hold = model.at_nodes(par["node_model"], np.array([0, N]), 0.0, 0.0,
                              cond.grade_rows(ends, par["gamma"]))
        if dwell is not None:
            effort = effort + ca.dot(dwell, (hold["M1"] ** 2 + hold["M2"] ** 2).T)
        torques_at_points = {"M1": out["M1"], "M2": out["M2"]}
        battery = drive_out = None
        if "drive" in limits:
            # The drive's terms at the points (for the integrals) and at rest (the waits).
            eps = par["drive_eps"]
            drive_out = _envelope(par["drive"], out, eps)
            zero = np.zeros(2)
            rest = envelope_terms(par["drive"], zero, zero, zero, zero, hold["M1"], hold["M2"], eps)
            battery = integral(drive_out["battery_power"],
                               lambda o: _envelope(par["drive"], o, eps)["battery_power"])
            if dwell is not None:
                battery = battery + ca.dot(dwell, rest["battery_power"].T)
            if "current_rms" in limits:
                rated = par["drive"][DRIVE_FIELDS.index("current_continuous")]
                for i in ("I1", "I2"):
                    heat = integral(drive_out[i] ** 2, lambda o, i=i: _envelope(par["drive"], o, eps)[i] ** 2)
                    if dwell is not None:
                        heat = heat + ca.dot(dwell, (rest[i] ** 2).T)
                    opti.subject_to(heat <= rated**2 * T)
        # Limits hold at the evaluation points and at the nodes they miss, and at a joint
        # where the segments' conditions change with those of the segment before it too.
        extra = col.boundary_points()
        if extra is not None and (limits or cond.has_speed_limits):
            xb, ub = extra
            nodes = np.arange(xb.shape[1])
            out, columns = self._more_columns(out, columns, par, nodes, xb[1, :], ub[0, :],
                                              self.interval_segment[np.minimum(nodes, N - 1)])
        # (and where the curvature jumps: the outputs do, ``joints.py``)
        for j, segment in self.joints.missing_sides(extra[0].shape[1] if extra is not None else 0):
            out, columns = self._more_columns(out, columns, par, np.array([j]), col.X[1, j], col.U[0, j],
                                              np.array([segment]))
        # ---- objective (with a drive, the energy is the battery's)
        energy = battery if battery is not None else effort
        if objective.name == "min-torque":
            opti.minimize(effort)
        elif objective.name == "min-energy":
            opti.minimize(battery)
        elif objective.name == "min-time":
            opti.minimize(T)
        else:
            opti.minimize(T + par["weight"] * energy)
        # ---- from rest to rest, or the route's end speeds (H's, over |P'| at the ends); the
        # nodes' p, p(0) = 0 and p(T) = p_end among them, are bounds below
        opti.subject_to(col.X[1, 0] == cond.start_speed / self.node_scale[0])
        opti.subject_to(col.X[1, -1] == cond.end_speed / self.node_scale[-1])
        # never backwards; each time once, the ends excluded (fixed by the conditions above)
        opti.subject_to(ca.vec(col.interior_states()[1, :]) >= 0)
        for rows in col.forward_rows(check_forward(forward, N)):  # where a crawl ran back (refine.py)
            opti.subject_to(ca.vec(rows) >= 0)
        if objective.fixed_duration:
            opti.subject_to(T == par["duration"])
        self._limit_constraints(opti, par, out, columns, drive_out)
        # ---- the NLP, taken out of Opti so that cold and warm solvers share it
        self.nlp = {"x": opti.x, "p": opti.p, "f": opti.f, "g": opti.g}
        self.bounds = ca.Function("bounds", [opti.p], [opti.lbg, opti.ubg])
        self._simple_bounds(h, dwell, p_nodes, cond)
        # Opti keeps only the parameters the problem uses (a Legendre min-torque
        # problem has no node outputs, for instance).
        used = {k: v for k, v in par.items() if ca.depends_on(opti.p, v)}
        self.parameter_names = list(used)
        self.pack = ca.Function("pack", list(used.values()), [opti.p])
        self._values = ParameterValues(opti, used, self.bounds)
        extract = {"h": h, "T": T, "effort": effort, "f": opti.f,
                   "battery": battery if battery is not None else ca.DM.nan(),
                   "dwell": dwell if dwell is not None else ca.DM.zeros(2),
                   **torques_at_points, **col.variables()}
        self.extract_names = list(extract)
        self.extract = ca.Function("extract", [opti.x, opti.p], list(extract.values()))
        self._extract_call = InPlaceCall(self.extract)
        self.h, self.dwell = h, dwell

    def _outputs(self, par, interval, fraction, x, u) -> dict:
        """Model outputs at evaluation points: exact node values where a point
        is a node, the interval's polynomials where it lies inside."""
        at_node = (fraction == 0.0) | (fraction == 1.0)
        inner = np.flatnonzero(~at_node).tolist()
        nodes = np.flatnonzero(at_node).tolist()
        grade = self.conditions.grade_rows(self.interval_segment[interval], par["gamma"])

        def at(k):  # the grade row at some of the points
            return grade if grade.numel() == 1 else grade[:, k]

        # a node as its interval sees it: the one it opens, or closes (``joints.py``)
        seen = self.joints.columns(interval[nodes] + (fraction[nodes] == 1.0),
                                   self.interval_segment[interval[nodes]])
        parts = [(nodes, self.model.at_nodes(self.joints.table(par), seen, x[1, nodes], u[0, nodes],
                                             at(nodes)))]
        if inner:
            parts.append((inner, self.model.inside(par["model"], interval[inner], x[0, inner], x[1, inner],
                                                   u[0, inner], at(inner))))
        order = np.argsort(np.concatenate([np.asarray(i, dtype=int) for i, _ in parts])).tolist()
        return {k: ca.horzcat(*[o[k] for _, o in parts])[:, order] for k in parts[0][1]}

    def _point_scale(self, interval, fraction) -> np.ndarray:
        """|P'(p)| at evaluation points: the node's at a node, the larger of the
        interval's two nodes' inside it (the points' p is a variable there)."""
        s = self.node_scale
        inside = np.maximum(s[interval], s[interval + 1])
        return np.where(fraction == 0.0, s[interval], np.where(fraction == 1.0, s[interval + 1], inside))

    def _more_columns(self, out, columns, par, nodes, dp, ddp, segments):
        """``out`` and ``columns`` with the outputs at ``nodes`` (speeds ``dp``, accelerations
        ``ddp``) on the grades of ``segments`` appended."""
        more = self.joints.outputs(par, nodes, segments, dp, ddp)
        out = {k: ca.horzcat(out[k], more[k]) for k in out}
        columns = {"segment": np.r_[columns["segment"], segments], "dp": ca.horzcat(columns["dp"], dp),
                   "scale": np.r_[columns["scale"], self.node_scale[nodes]]}
        return out, columns

    def _limit_constraints(self, opti, par, out, columns, drive_out: dict | None) -> None:
        """The limits at the points of ``out`` (the evaluation points, then those added where
        they miss a node or a joint); ``drive_out``: the drive's terms at the evaluation points,
        the battery integral's, shared (built again, the NLP would evaluate them twice)."""
        if "torque_limit" in self.limits:
            tau = par["torque_limit"]
            opti.subject_to(opti.bounded(-tau, ca.vec(ca.horzcat(out["M1"], out["M2"])), tau))
        if "wheel_speed_limit" in self.limits:
            w = par["wheel_speed_limit"]
            opti.subject_to(opti.bounded(-w, ca.vec(ca.horzcat(out["dalpha1"], out["dalpha2"])), w))
        if "drive" in self.limits:
            n = drive_out["current"].shape[1]
            terms = drive_out
            if out["M1"].shape[1] > n:  # and at the points added
                more = {k: out[k][:, n:] for k in _ENVELOPE_INPUTS}
                added = _envelope(par["drive"], more, par["drive_eps"])
                terms = {k: ca.horzcat(drive_out[k], added[k]) for k in ("current", "voltage")}
            opti.subject_to(opti.bounded(-1, ca.vec(terms["current"]), 1))
            opti.subject_to(opti.bounded(-1, ca.vec(terms["voltage"]), 1))
        cond, segments = self.conditions, columns["segment"]
        if cond.has_speed_limits:
            # H's speed dp |P'(p)| within the segment's limit, where it has one.
            limit = cond.speed_limits[segments]
            k = np.flatnonzero(np.isfinite(limit)).tolist()
            if k:
                opti.subject_to(ca.vec(columns["dp"][:, k] * columns["scale"][k][None, :]) <= limit[k])
        if "friction" in self.limits:
            # Per wheel: F_long_i^2 + F_lat_i^2 <= mu^2 N_i^2 with the axle's side force shared
            # in proportion to the loads, F_lat_i = N_i lam_perp / (N1 + N2); times (N1 + N2)^2.
            # A segment's own friction limit stands in for the solve's there.
            own = cond.frictions[segments]
            mu = par["friction"]
            if np.any(np.isfinite(own)):
                mu = ca.DM(np.isnan(own).astype(float)[None, :]) * mu + ca.DM(np.nan_to_num(own)[None, :])
            total = out["N1"] + out["N2"]
            for i in ("1", "2"):
                N = out["N" + i]
                opti.subject_to(ca.vec((out["F_long" + i] * total) ** 2 + (N * out["lam_perp"]) ** 2
                                       - (mu * N * total) ** 2) <= 0)
        if "lift_off" in self.limits:
            margin = par["lift_off"]
            opti.subject_to(ca.vec(ca.horzcat(out["N1"], out["N2"], out["N3"])) >= margin)

    def _simple_bounds(self, h, dwell, p_nodes, cond: RouteConditions) -> None:
        opti, col = self.opti, self.collocation

        def index(expr):  # positions of plain variables in opti.x
            return np.asarray(ca.Function("index", [opti.x], [ca.vec(expr)])(np.arange(opti.nx)),
                              dtype=float).ravel().astype(int)

        # h >= H_MIN as simple bounds, not constraints: IPOPT keeps every iterate inside
        # them, so a failed solve still ends at positive durations that can be diagnosed.
        self.lbx, self.ubx = np.full(opti.nx, -np.inf), np.full(opti.nx, np.inf)
        self.lbx[index(h)] = H_MIN
        if dwell is not None:
            self.lbx[index(dwell)] = 0.0
            # A motion that starts (ends) moving cannot wait at rest there.
            moving = np.array([cond.start_speed > 0, cond.end_speed > 0])
            self.ubx[index(dwell)[moving]] = 0.0
        # The nodes' p as equal bounds: IPOPT takes fixed variables out of the problem.
        self.lbx[index(col.X[0, :])] = self.ubx[index(col.X[0, :])] = p_nodes
        inside = col.between_nodes()
        if inside is not None:
            # (The same bounds on the Gauss points cost robustness: IPOPT needed up
            # to 300 iterations on the benchmark set, and they were not needed.)
            self.lbx[index(inside[0, :])] = p_nodes[:-1]
            self.ubx[index(inside[0, :])] = p_nodes[1:]
        elif hasattr(col, "Xc"):
            # The Gauss points keep to their interval's side of a joint where the dynamics
            # jump (the curvature or the grade): beyond it the interval's polynomials are
            # extrapolated across the change, and a slow optimum crawled 3 cm back onto the arc
            # before a line, where its torques came out 0.6 N m cheaper than they are. (Not
            # everywhere: on every interval they took a drive's min-time from 58 to 101
            # iterations, median of the robustness suite's.) And to the path where the motion
            # sets off after a wait or comes to one (the waits: min-torque): legendre-2's
            # quadratic p ran 7 mm back past p = 0 setting off on a slope.
            # A joint's intervals' points are bounded on both sides: IPOPT moves a start at
            # least bound_push * max(1, |bound|) inside a bound of one side alone (only a
            # fraction of the width where there are two), so a joint at p = 43.1 m put them
            # 0.43 m off, four intervals of 0.1 m, where the polynomials extrapolated made the
            # constraints 1e22 and every attempt failed in restoration (an 83 m route at 10 per
            # metre). The ends' keep their one side: with two, Radau-3's optimum on the level
            # waited 1.5e-8 s at each end and missed the known cost by 1.7e-8 (IPOPT's barrier).
            joints = self.joints.steps()
            steps = joints.copy()
            steps[[0, -1]] |= dwell is not None
            k = col.interval
            both = joints[k] | joints[k + 1]
            self.lbx[index(col.Xc[0, :])] = np.where(both | steps[k], p_nodes[k], -np.inf)
            self.ubx[index(col.Xc[0, :])] = np.where(both | steps[k + 1], p_nodes[k + 1], np.inf)

    def initial_point(self, x_of_t, u_of_t, h_values) -> np.ndarray:
        """The primal vector of a guess given as callables of time and node durations."""
        opti, col = self.opti, self.collocation
        col.set_initial(opti, x_of_t, u_of_t, h_values)
        opti.set_initial(col.X[0, :], self.model.p_nodes[None, :])  # the nodes' p are fixed
        opti.set_initial(self.h, np.asarray(h_values, dtype=float)[None, :])
        return np.asarray(opti.value(self.nlp["x"], opti.initial())).ravel()

    def parameter_vector(self, numbers: dict) -> np.ndarray:
        """``p`` from the named parameters' numbers (``parameter_names``): what ``pack``
        gives, placed by numpy (``ParameterValues``)."""
        return self._values.vector(numbers)

    def unpack(self, x, pvec) -> dict[str, np.ndarray]:
        """The arrays of ``extract_names`` at the primal vector ``x``."""
        outputs = self._extract_call(x, pvec)
        return dict(zip(self.extract_names, outputs, strict=True))

    def bound_values(self, pvec) -> tuple[np.ndarray, np.ndarray]:
        """``(lbg, ubg)`` at the parameter vector, 1-D: ``bounds`` evaluated (where they are
        affine in it, as the limits and the duration enter them, by their few coefficients)."""
        return self._values.bounds(pvec)

    def states(self, parts: dict) -> dict[str, np.ndarray]:
        """The collocation variables among unpacked ``parts`` (for ``Collocation.dense``)."""
        return {k: parts[k] for k in self.collocation.variables()}


def _path_ode_values(X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """``path_ode`` on numpy arrays: ``(dp, ddp)`` of the states ``(p, dp)`` and the control ``ddp``."""
    return np.concatenate((X[1:], U))


_ENVELOPE_INPUTS = ("dalpha1", "dalpha2", "ddalpha1", "ddalpha2", "M1", "M2")


def _envelope(drive, out: dict, eps) -> dict:
    """The drive's smoothed terms (``drive.envelope``, ``eps`` W wide) at the points of ``out``."""
    return envelope_terms(drive, *(out[k] for k in _ENVELOPE_INPUTS), eps)

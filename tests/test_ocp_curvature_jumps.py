"""Routes whose curvature jumps at a joint (a line into an arc): the torques jump there too,
and the optimiser takes the node from both sides."""

from functools import cache

import casadi as ca
import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.conic_min_time import ConicMinTime
from twr_opt.ocp.conic_program import conic_applies
from twr_opt.ocp.path_model import AFFINE_OUTPUTS, SPEED_OUTPUTS, PathModel, path_nodes
from twr_opt.ocp.problem import IPOPT_DEFAULTS
from twr_opt.path.route import Route
from twr_opt.path.tracking import PathTracking

PARAMS = RobotParams.paper()
# A 90 deg turn of radius 0.3 m between straights, joined with no clothoids: the curvature
# jumps from 0 to 3.33 1/m and back.
CORNER = {"start": [0.0, 0.0], "heading": 0.0,
          "segment": [{"type": "line", "length": 1.5}, {"type": "arc", "radius": 0.3, "angle": "pi/2"},
                      {"type": "line", "length": 1.5}]}


@cache
def dynamics(layout: str = "dragging") -> PathDynamics:
    return PathDynamics(PathTracking(Route.from_dict(CORNER), PARAMS, layout))


def test_the_model_has_the_values_before_each_jump():
    """At a jump node the node's own values are the segment's after it; ``before_values`` are
    the limit from before it (the full model just below the joint), and they differ."""
    dyn = dynamics()
    model = PathModel(dyn, path_nodes(dyn.tracking.path.breakpoints, 50), AFFINE_OUTPUTS + SPEED_OUTPUTS)
    jumps = [jump.p for jump in dyn.tracking.path.curvature_jumps]
    np.testing.assert_allclose(model.p_nodes[model.jump_nodes], jumps, rtol=0, atol=1e-12)
    params = PARAMS.vector()
    before, own = model.before_values(params), model.node_values(params)[:, model.jump_nodes]
    for i, j in enumerate(model.jump_nodes):
        approach = model.basis(model.p_nodes[j] - np.array([1e-6, 1e-8]), params)
        # the coefficient functions are smooth within a segment: the gap shrinks with the distance
        assert np.max(np.abs(before[:, i] - approach[1])) < 0.02 * np.max(np.abs(before[:, i] - approach[0]))
        assert np.max(np.abs(before[:, i] - own[:, i])) > 1.0  # the jump itself


def test_no_jump_nodes_on_a_path_with_continuous_curvature():
    dyn = PathDynamics(PathTracking(Route.from_dict(CORNER | {"segment": CORNER["segment"][:1]}), PARAMS,
                                    "dragging"))
    model = PathModel(dyn, path_nodes(dyn.tracking.path.breakpoints, 20), ("M1", "M2"))
    assert model.jump_nodes.size == 0


@pytest.mark.parametrize("layout", ["dragging", "propelling"])
def test_min_time_holds_the_torque_limit_on_both_sides_of_a_jump(layout):
    """With the torque limit binding at the end of the arc, the node there held the limit
    on the line's side only: the arc's end ran 0.14 N m (dragging) and 0.18 N m (propelling)
    over 1.2 N m, whatever the grid. Now both sides hold it between the nodes."""
    limits = {"torque_limit": 1.2, "wheel_speed_limit": 15.0}
    problem = VelocityProfileProblem(dynamics(layout), "min-time", scheme="radau-3", intervals=100,
                                     limits=list(limits))
    result = problem.solve(**limits)
    assert result.success
    assert result.overshoot.torque <= 1e-3 * limits["torque_limit"], result.overshoot
    assert result.model_error <= 1e-6


@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite-simpson"])
def test_min_torque_weighs_a_jump_node_on_each_side(scheme):
    """The quadratures that share a node between two intervals weigh it, for the interval
    before, on the segment before: the trapezoidal int M^2 at N = 100 missed the converged
    value by 1.1 % (and its own dense check by 1.01 %, invalid), now by 0.14 %."""
    converged = VelocityProfileProblem(dynamics(), "min-torque", scheme="radau-3", intervals=300)
    reference = converged.solve(duration=8.0)
    problem = VelocityProfileProblem(dynamics(), "min-torque", scheme=scheme, intervals=100)
    result = problem.solve(duration=8.0)
    assert reference.valid and result.valid, result.verdict.reasons
    assert abs(result.objective - reference.objective) <= 3e-3 * reference.objective


def test_the_cone_program_leaves_jumps_to_the_nlp():
    """Its one output per node cannot take a jump from both sides: it refuses, naming the jumps,
    and the automatic choice of solver takes the NLP."""
    path = dynamics().tracking.path
    assert not conic_applies(path, "min-time", ("torque_limit", "wheel_speed_limit"), None)
    with pytest.raises(ValueError, match="curvature jumps"):
        ConicMinTime(dynamics(), intervals=50)


def test_the_gauss_points_keep_to_their_side_of_a_joint():
    """A slow min-torque leg (moving ends, grades of its own, friction on the arc): a Radau
    point of the first interval after the arc ran 3 cm back onto the arc, where that
    interval's polynomials of the dynamics are extrapolated across the joint: its torques
    0.6 N m cheaper than the full model's, int M^2 40 % low, invalid."""
    legs = {"start": [0.0, 0.0], "heading": 0.0, "start_speed": 0.5, "end_speed": 0.3,
            "segment": [{"type": "line", "length": 1.5, "gamma": "3 deg"},
                        {"type": "arc", "radius": 0.8, "angle": "pi/3", "friction": 0.4, "speed_limit": 0.6},
                        {"type": "line", "length": 1.0, "gamma": "-4 deg"}]}
    dyn = PathDynamics(PathTracking(Route.from_dict(legs), PARAMS, "dragging"))
    result = VelocityProfileProblem(dyn, "min-torque", scheme="radau-3", intervals=40).solve(gamma=0.1309,
                                                                                           duration=12.01)
    assert result.success and result.model_error < 1e-6, result.verdict.reasons
    # The joint's model holds. What the verdict finds is the stop the optimum makes after the
    # arc: one interval of 5.6 s whose polynomial runs 26 mm on and 25 mm back (12.7 mm at
    # N = 80, 6.3 at N = 160), measured here from the samples.
    p = result.dense["p"]
    back = float(np.max(np.maximum.accumulate(p) - p))
    assert [f.check for f in result.verdict.findings] == ["limit between nodes"], result.verdict.reasons
    found = result.verdict.findings[0]
    assert "back along the path" in found.message and back > 0.02
    assert found.amount == pytest.approx(back, rel=1e-12)


def test_ipopt_starts_the_gauss_points_by_a_far_joint_inside_their_interval():
    """IPOPT moves a start at least ``bound_push * max(1, |bound|)`` inside a bound of one side
    alone: the Radau points bounded by the joints at p = 40 and 43.1 m of an 83 m route started
    0.40 and 0.43 m off, four intervals of 0.1 m, where the polynomials of the dynamics
    extrapolated made the constraints 1e22 and every attempt failed in restoration
    (``twr-opt optimize --resolution 10``). Fine intervals by the joints only, coarse on the
    straights: the same starts, in a second."""
    route = Route.from_dict({"start": [0.0, 0.0], "heading": 0.0, "segment": [
        {"type": "line", "length": 40.0}, {"type": "arc", "radius": 2.0, "angle": "pi/2"},
        {"type": "line", "length": 40.0}]}, track_offset=PARAMS.l5)
    joints = route.breakpoints[1:3]
    nodes = np.unique(np.r_[np.linspace(0.0, 38.0, 11), np.linspace(38.0, joints[0], 21),
                            np.linspace(*joints, 32), np.linspace(joints[1], joints[1] + 2.0, 21),
                            np.linspace(joints[1] + 2.0, route.breakpoints[-1], 11)])
    dyn = PathDynamics(PathTracking(route, PARAMS, "dragging"))
    problem = VelocityProfileProblem(dyn, "min-time", scheme="radau-3", nodes=nodes,
                                     limits=("torque_limit", "wheel_speed_limit", "friction", "lift_off"))
    limits = {"gamma": 0.0, "torque_limit": 2.0, "wheel_speed_limit": 15.0, "friction": 0.8, "lift_off": 1.0}
    # IPOPT's own start, its bound push made (no iteration): every Gauss point in its interval.
    nlp, values = problem.nlp, problem._check_values(**limits, duration=None, weight=None, drive=None,
                                                     params=None)
    pvec = nlp.parameter_vector(values | problem._design_model(values["params"]))
    lbg, ubg = nlp.bound_values(pvec)
    pushed = ca.nlpsol("start", "ipopt", problem._oracle, {"print_time": False, "ipopt": IPOPT_DEFAULTS
                                                          | {"max_iter": 0}})
    x = pushed(x0=problem._initial_guess(values, None), p=pvec, lbg=lbg, ubg=ubg, lbx=nlp.lbx,
               ubx=nlp.ubx)["x"]
    p, k = np.ravel(nlp.unpack(x, pvec)["Xc"][0]), nlp.collocation.interval
    outside = np.maximum(nodes[k] - p, p - nodes[k + 1]) / np.diff(nodes)[k]
    assert np.max(outside) <= 1e-9, f"{np.max(outside):.3g} intervals off at p = {p[np.argmax(outside)]:.4g}"
    best = problem.solve(**limits)
    assert best.success and best.start == "cold", (best.status, best.start)
    # No faster than the wheel-speed limit allows on the straights, at least 80 m at 15 r.
    assert 80.0 / (15.0 * PARAMS.r) < best.duration < 1.2 * 83.15 / (15.0 * PARAMS.r), best.duration

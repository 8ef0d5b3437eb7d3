"""``twr_opt.ocp.path_model``: the path dynamics as numbers for the optimiser.

The model's claim is that along a fixed path every output of the inverse
dynamics is affine in ``(ddp, dp^2, cos gamma, sin gamma)`` with coefficient
functions of ``p``; its coefficients are read off the full model at four
settings, so here it is checked against the full model at *other* settings.
"""

import math

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.path_model import AFFINE_OUTPUTS, SPEED_OUTPUTS, PathModel, path_nodes
from twr_opt.path.geometry import CircularArc, Line, Path, paper_path
from twr_opt.path.tracking import PathTracking

PARAMS = RobotParams.paper()
OUTPUTS = AFFINE_OUTPUTS + SPEED_OUTPUTS


def dynamics(layout, path=None) -> PathDynamics:
    return PathDynamics(PathTracking(path or paper_path(), PARAMS, layout))


@pytest.fixture(scope="module", params=[x.value for x in Layout])
def paper_dynamics(request):
    return dynamics(request.param)


def test_node_values_reproduce_the_full_model_at_any_motion(paper_dynamics):
    nodes = path_nodes(paper_dynamics.tracking.path.breakpoints, 60)
    model = PathModel(paper_dynamics, nodes, OUTPUTS)
    values = model.node_values(PARAMS.vector())
    rng = np.random.default_rng(1)
    dp, ddp = rng.uniform(0.0, 1.5, nodes.size), rng.uniform(-3.0, 3.0, nodes.size)
    for gamma in (-0.4, 0.0, math.pi / 24, 1.2):
        full = paper_dynamics.evaluate(nodes, dp, ddp, gamma, PARAMS.vector())
        ours = model.at_nodes(values, np.arange(nodes.size), dp, ddp, gamma)
        for name in OUTPUTS:
            scale = np.max(np.abs(full[name]))
            assert np.max(np.abs(ours[name] - full[name])) <= 1e-12 * scale, name


def test_polynomials_inside_the_intervals_meet_the_check(paper_dynamics):
    nodes = path_nodes(paper_dynamics.tracking.path.breakpoints, 100)
    model = PathModel(paper_dynamics, nodes, OUTPUTS, degree=6)
    poly = model.polynomials(PARAMS.vector())
    bound = model.check(PARAMS.vector(), poly)
    assert bound < 1e-8  # measured 1.5e-10
    rng = np.random.default_rng(2)
    k = rng.integers(0, model.N, 400)
    p = nodes[k] + rng.uniform(0.0, 1.0, k.size) * np.diff(nodes)[k]
    dp, ddp = rng.uniform(0.0, 1.0, k.size), rng.uniform(-2.0, 2.0, k.size)
    full = paper_dynamics.evaluate(p, dp, ddp, 0.3, PARAMS.vector())
    ours = model.inside(poly, k, p[None, :], dp[None, :], ddp[None, :], 0.3)
    for name in OUTPUTS:
        # Each output is a sum of up to four columns, each within the bound of its output's size.
        scale = np.max(np.abs(full[name])) * (1 + dp.max() ** 2 + np.abs(ddp).max())
        assert np.max(np.abs(np.ravel(ours[name]) - full[name])) <= 4 * bound * scale, name


def test_nodes_hold_every_joint_and_are_even_within_segments():
    bp = np.array([0.0, 0.2, 2.6, 2.8])
    nodes = path_nodes(bp, 50)
    assert nodes.size == 51 and np.all(np.diff(nodes) > 0)
    assert np.all(np.isin(bp, nodes))
    for a, b in zip(bp[:-1], bp[1:], strict=True):
        inside = nodes[(nodes >= a) & (nodes <= b)]
        np.testing.assert_allclose(np.diff(inside), (b - a) / (inside.size - 1), rtol=1e-12)
    np.testing.assert_array_equal(path_nodes(bp, 3), bp)  # one interval per segment
    with pytest.raises(ValueError, match="at least the number of path segments"):
        path_nodes(bp, 2)


def test_an_interval_across_a_curvature_jump_is_what_the_joint_nodes_avoid():
    """A line into an arc: the curvature jumps at the joint, the coefficient
    functions kink there. With the joint as a node the polynomials converge;
    straddling it they do not."""
    path = Path([Line(start=(0.0, 0.0), heading=0.0, length=0.6, speed=1.0),
                 CircularArc(start=(0.6, 0.0), heading=0.0, radius=0.8, sweep=1.2)])
    assert path.curvature_jumps
    dyn = dynamics("dragging", path)
    joint = PathModel(dyn, path_nodes(path.breakpoints, 40), OUTPUTS, degree=6)
    uniform = PathModel(dyn, np.linspace(0.0, path.p_end, 41), OUTPUTS, degree=6)
    assert not np.any(np.isclose(uniform.p_nodes, path.breakpoints[1]))
    good, bad = joint.check(PARAMS.vector()), uniform.check(PARAMS.vector())
    assert good < 1e-7 and bad > 1e3 * good


@pytest.mark.parametrize("scheme, bound", [("trapezoidal", 1e-12), ("radau-3", 1e-8)])
def test_results_report_what_the_model_missed(scheme, bound):
    problem = VelocityProfileProblem(dynamics("propelling"), "min-torque", scheme=scheme, intervals=60)
    result = problem.solve(gamma=math.pi / 24, duration=20.0)
    assert result.success
    assert 0.0 <= result.model_error < bound  # trapezoidal: the nodes, exact; radau-3: polynomials


def test_unknown_output_is_refused(paper_dynamics):
    with pytest.raises(ValueError, match="unknown path-model outputs"):
        PathModel(paper_dynamics, [0.0, 1.0], ("M1", "torque3"))


@pytest.mark.parametrize("scheme, objective, limits", [
    ("trapezoidal", "min-torque", None), ("radau-3", "min-time", None),
    ("hermite-simpson", "min-energy", ["drive"]),
    ("trapezoidal", "min-time", ["torque_limit", "wheel_speed_limit", "friction", "lift_off"])])
def test_parameter_vector_and_unpack_are_the_casadi_functions(scheme, objective, limits):
    """The numpy placement of the NLP's parameters equals CasADi's ``pack``; ``unpack`` and
    ``bound_values`` (through the buffer interface) the functions' outputs; bit for bit."""
    dynamics = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))
    nlp = VelocityProfileProblem(dynamics, objective, scheme=scheme, intervals=20, limits=limits).nlp
    rng = np.random.default_rng(1)
    numbers = {k: rng.normal(size=nlp.pack.size_in(i)) for i, k in enumerate(nlp.parameter_names)}
    packed = np.asarray(nlp.pack(*[numbers[k] for k in nlp.parameter_names]), dtype=float).ravel()
    np.testing.assert_array_equal(nlp.parameter_vector(numbers), packed)
    x = rng.normal(size=nlp.nlp["x"].numel())
    parts = nlp.unpack(x, packed)
    for name, value in zip(nlp.extract_names, nlp.extract(x, packed), strict=True):
        np.testing.assert_array_equal(parts[name], np.asarray(value), err_msg=name)
    lbg, ubg = (np.asarray(b).ravel() for b in nlp.bounds(packed))
    assert nlp._values._affine is not None  # the limits enter the bounds as they are: by numpy
    for mine, theirs in zip(nlp.bound_values(packed), (lbg, ubg), strict=True):
        np.testing.assert_array_equal(mine, theirs)


def test_parameter_values_kept_from_the_call_before_are_those_of_the_numbers_given():
    """``ParameterValues``: a read-only array given again is not placed again, anything else
    is (a writable array changed in place, a new array); the bounds are kept while the
    parameters they read stay, and follow a limit that moves. Each against ``pack`` and
    ``bounds``, CasADi's own."""
    dynamics = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))
    nlp = VelocityProfileProblem(dynamics, "min-time", intervals=20,
                                 limits=["torque_limit", "wheel_speed_limit"]).nlp
    rng = np.random.default_rng(2)
    numbers = {k: rng.normal(size=nlp.pack.size_in(i)) for i, k in enumerate(nlp.parameter_names)}
    numbers["node_model"].flags.writeable = False

    def packed(given):
        return np.asarray(nlp.pack(*[given[k] for k in nlp.parameter_names]), dtype=float).ravel()

    first = nlp.parameter_vector(numbers)
    np.testing.assert_array_equal(first, packed(numbers))
    steps = [{"gamma": 0.3}, {"node_model": numbers["node_model"] + 1.0},  # a new array
             {"torque_limit": 1.5}]
    for change in steps:
        numbers |= change
        np.testing.assert_array_equal(nlp.parameter_vector(numbers), packed(numbers), err_msg=str(change))
    writable = dict(numbers, node_model=np.array(numbers["node_model"]))
    nlp.parameter_vector(writable)
    writable["node_model"] *= 2.0  # changed in place: placed again
    np.testing.assert_array_equal(nlp.parameter_vector(writable), packed(writable))
    before = nlp.bound_values(packed(numbers))
    again = nlp.bound_values(packed(numbers | {"gamma": -0.2}))  # the bounds do not read gamma
    assert all(a is b for a, b in zip(before, again, strict=True)) and not before[0].flags.writeable
    moved = nlp.bound_values(packed(numbers | {"torque_limit": 0.5}))
    for mine, theirs in zip(moved, nlp.bounds(packed(numbers | {"torque_limit": 0.5})), strict=True):
        np.testing.assert_array_equal(mine, np.asarray(theirs).ravel())
    assert not np.array_equal(moved[1], before[1])


@pytest.mark.parametrize("bad", [None, [1.0, 2.0], np.full(22, np.nan)])
def test_evaluate_refuses_a_design_it_cannot_read(paper_dynamics, bad):
    """``params=None`` gave NaN in every output, silently."""
    with pytest.raises(ValueError, match="params must be a RobotParams"):
        paper_dynamics.evaluate([0.5], [0.3], [0.0], 0.1, bad)
    by_object = paper_dynamics.evaluate([0.5], [0.3], [0.0], 0.1, RobotParams.paper())
    by_vector = paper_dynamics.evaluate([0.5], [0.3], [0.0], 0.1, RobotParams.paper().vector())
    assert by_object["M1"][0] == by_vector["M1"][0] and np.isfinite(by_object["M1"][0])


def test_evaluate_names_what_it_cannot_take(paper_dynamics):
    """A non-finite sample, samples of unequal lengths, or a place far beyond the path (where
    the spline of the heading overflows): a ValueError that says which, never NaN torques."""
    params = RobotParams.paper()
    cases = ((([0.5, np.nan], [0.3, 0.3], [0.0, 0.0], 0.1), "p contains non-finite"),
             (([0.5, 0.6], [0.3, np.inf], [0.0, 0.0], 0.1), "dp contains non-finite"),
             (([0.5, 0.6], [0.3, 0.3], [0.0], 0.1), "equal lengths"),
             (([0.5], [0.3], [0.0], np.nan), "gamma contains non-finite"),
             (([1e200], [0.3], [0.0], 0.1), "overflows"),
             (([0.5, 0.6], [0.3, 0.3], [0.0, 0.0], [0.1, 0.1, 0.1]), "equal lengths"),
             (([0.5, 0.6], [0.3, 0.3], [0.0, 0.0], [0.1, np.nan]), "gamma contains non-finite"),
             (([[0.5, 0.6]], [0.3, 0.3], [0.0, 0.0], 0.1), "p must be a float or a 1-D array"))
    for (p, dp, ddp, gamma), message in cases:
        with pytest.raises(ValueError, match=message):
            paper_dynamics.evaluate(p, dp, ddp, gamma, params)
    # a list of grades as an array of them
    listed = paper_dynamics.evaluate([0.5, 0.6], [0.3, 0.3], [0.0, 0.0], [0.1, 0.1], params)
    scalar = paper_dynamics.evaluate([0.5, 0.6], [0.3, 0.3], [0.0, 0.0], 0.1, params)
    np.testing.assert_array_equal(listed["M1"], scalar["M1"])
    # beta and psi given: read as given, the same numbers as the spline's
    spline = paper_dynamics.evaluate([0.5, 1.2], [0.3, 0.2], [0.1, -0.1], 0.1, params)
    given = paper_dynamics.evaluate([0.5, 1.2], [0.3, 0.2], [0.1, -0.1], 0.1, params,
                                    beta=spline["beta"], psi=spline["psi"])
    for key, value in spline.items():
        np.testing.assert_array_equal(given[key], value, err_msg=key)


def test_a_long_route_keeps_the_dynamics_polynomials_close():
    """On an 83 m route the geometry's grid grows with the length (``geometry_samples``): with
    the 4001 points of the paper's path (48 a metre) the splines' kinks left the interval
    polynomials of the dynamics 3.4e-6 off at N = 100, and a valid optimum was judged INVALID
    for the model error; 1000 a metre bring it to 2e-7."""
    from twr_opt.ocp.path_dynamics import GEOMETRY_SAMPLES, geometry_samples
    from twr_opt.path.route import Route

    assert geometry_samples(paper_path().p_end) == GEOMETRY_SAMPLES == 4001
    route = Route.from_dict({"start": [0.0, 0.0], "heading": 0.0, "segment": [
        {"type": "line", "length": 40.0}, {"type": "arc", "radius": 2.0, "angle": "pi/2"},
        {"type": "line", "length": 40.0}]}, track_offset=RobotParams.paper().l5)
    assert geometry_samples(route.p_end) == math.ceil(1000 * route.p_end) + 1
    params = RobotParams.paper()
    misses = {}
    for samples in (4001, None):
        dynamics = PathDynamics(PathTracking(route, params, Layout.DRAGGING), samples=samples)
        problem = VelocityProfileProblem(dynamics, "min-time", scheme="radau-3", intervals=100)
        vector = params.vector()
        misses[samples] = problem.model.check(vector, problem._design_model(vector)["model"])
    assert misses[4001] > 1e-6 > 4 * misses[None]


def test_evaluate_in_a_block_holding_the_samples_is_evaluate(paper_dynamics):
    """``evaluate(..., block=)``: where the block's first rows are the samples (a result's
    check grid writes them there), the model's other inputs go into it and the numbers are
    those of a plain call; a block that does not hold them is left alone."""
    rng = np.random.default_rng(8)
    n = 1500
    block = np.full((6, n), np.nan)
    block[0] = np.sort(rng.uniform(0.0, paper_dynamics.p_end, n))
    block[1], block[2] = rng.uniform(0.0, 0.5, n), rng.uniform(-0.5, 0.5, n)
    params = RobotParams.paper().vector()
    plain = paper_dynamics.evaluate(block[0].copy(), block[1].copy(), block[2].copy(), 0.1, params)
    given = paper_dynamics.evaluate(block[0], block[1], block[2], 0.1, params, block=block)
    assert np.shares_memory(given["beta"], block) and np.all(block[5] == 0.1)
    for key, value in plain.items():
        np.testing.assert_array_equal(given[key], value, err_msg=key)
    other = np.full((6, n), np.nan)  # its rows are not the samples: not written
    paper_dynamics.evaluate(block[0], block[1], block[2], 0.1, params, block=other)
    assert np.isnan(other).all()

"""The dense output at fixed fractions of every interval (the dense check's way, no
search) equals the dense output at the same times (``Collocation.dense``), every scheme."""

import math
from functools import cache

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.postprocess import dense_times
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

SCHEMES = ("trapezoidal", "hermite-simpson", "radau-3", "legendre-2")


@cache
def solved(scheme: str):
    dynamics = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))
    problem = VelocityProfileProblem(dynamics, "min-torque", scheme=scheme, intervals=20)
    result = problem.solve(gamma=math.pi / 24, duration=15.0)
    assert result.success, result.message
    tr = problem.nlp
    values = problem._check_values(math.pi / 24, 15.0, *[None] * 7)
    pvec = tr.parameter_vector(values | problem._design_model(values["params"]))
    parts = tr.unpack(problem._last["x"], pvec)
    return tr.collocation, tr.states(parts), parts["h"].ravel()


@pytest.mark.parametrize("scheme", SCHEMES)
def test_fixed_fractions_equal_the_dense_output_at_their_times(scheme):
    col, states, h = solved(scheme)
    fractions = np.linspace(0.0, 1.0, col.dense_per_interval)
    interval, fraction, _ = col.check_grid
    n = h.size * fractions.size  # the dense samples come first
    xs, us = (v[:, :n] for v in col.at(states, h, interval, fraction))
    t = dense_times(np.r_[0.0, np.cumsum(h)], col.dense_per_interval)
    assert xs.shape == (col.nx, h.size * fractions.size) and us.shape == (col.nu, t.size)
    x_ref, u_ref = col.dense(states, t, h)
    # At an interval's end dense() takes the next interval's start: equal to the solver's tolerance.
    assert np.allclose(xs, x_ref, rtol=0, atol=1e-8) and np.allclose(us, u_ref, rtol=0, atol=1e-8)
    inside = np.tile(fractions < 1.0, h.size)
    assert np.allclose(xs[:, inside], x_ref[:, inside], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_the_evaluation_points_equal_the_dense_output_at_their_times(scheme):
    col, states, h = solved(scheme)
    interval, fraction, points = col.check_grid
    xs, us = (v[:, points] for v in col.at(states, h, interval, fraction))
    assert np.array_equal(interval[points], col.interval) and np.array_equal(fraction[points], col.fraction)
    # Only points between the dense samples are added (radau's last is its node; hermite-simpson's
    # midpoint is a sample); none twice.
    added = {"trapezoidal": 0, "hermite-simpson": 0, "radau-3": 2, "legendre-2": 2}[scheme]
    assert interval.size == h.size * (col.dense_per_interval + added)
    assert np.unique(points).size == points.size
    x_ref, u_ref = col.dense(states, col.point_times(h), h)
    assert np.allclose(xs, x_ref, rtol=0, atol=1e-8) and np.allclose(us, u_ref, rtol=0, atol=1e-8)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_the_check_grid_states_are_those_at_its_points(scheme):
    """``on_check_grid`` (broadcast on the trapezoidal grid) is ``at`` on ``check_grid``, to the bit."""
    col, states, h = solved(scheme)
    interval, fraction, _ = col.check_grid
    for fast, slow in zip(col.on_check_grid(states, h), col.at(states, h, interval, fraction), strict=True):
        np.testing.assert_array_equal(fast, slow)
    # Into the rows of a caller's block (the model's inputs), as the result's check does.
    block = np.full((6, interval.size), np.nan)
    xs, us = col.on_check_grid(states, h, out=block[:3])
    assert np.shares_memory(xs, block) and np.shares_memory(us, block)
    np.testing.assert_array_equal(block[:3], np.vstack(col.at(states, h, interval, fraction)))
    assert np.isnan(block[3:]).all()


def test_the_trapezoidal_grid_natively_is_numpys():
    """``trapezoidal_grid``: the native loop and numpy's broadcast, to the bit, on states and
    controls of several rows at random."""
    import shutil

    from twr_opt.ocp.collocation import trapezoidal_grid
    from twr_opt.ocp.collocation.trapezoidal_grid import grid_into
    from twr_opt.util.c_library import native_function

    if shutil.which("cc"):  # else numpy twice: the comparison would prove nothing
        assert native_function(trapezoidal_grid.SOURCE, "twr_trapezoidal_grid", None,
                               trapezoidal_grid._ARGUMENTS) is not None
    rng = np.random.default_rng(4)
    N, m = 37, 7
    s = np.linspace(0.0, 1.0, m)
    weights = (s, s**2 / 2, 1 - s)
    X, f, U = rng.normal(size=(3, N + 1)), rng.normal(size=(3, N + 1)), rng.normal(size=(2, N + 1))
    h = rng.uniform(0.01, 1.0, N)
    native, numpy = np.empty((5, N * m)), np.empty((5, N * m))
    grid_into(native, X, f, U, h, weights)
    grid_into(numpy, X, f, U, h, weights, native=False)
    np.testing.assert_array_equal(native, numpy)


@pytest.mark.parametrize("scheme", ("trapezoidal", "hermite-simpson"))
def test_the_odes_numpy_twin_is_the_ode(scheme):
    """The path's ODE in numpy (the dense check's, after every solve) equals the CasADi
    function the NLP is built on, to the bit, at the solution and at random states."""
    col, states, _ = solved(scheme)
    rng = np.random.default_rng(3)
    for X, U in ((states["X"], states["U"]), (rng.normal(size=(2, 9)), rng.normal(size=(1, 9)))):
        twin = col._f(X, U)
        casadi = np.asarray(col.ode.map(X.shape[1])(X, U))
        np.testing.assert_array_equal(twin, casadi)
    assert col._ode_values is not None  # the twin is what the check uses

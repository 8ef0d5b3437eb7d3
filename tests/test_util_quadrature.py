"""``util.quadrature.interpolatory_weights``: each stretch by the polynomial through its samples.

Checked against exact integrals of polynomials (the rule through ``n`` samples integrates
degree ``n - 1``), against Simpson's and the trapezoid rule where they are the same rule,
and on optima, whose histories' rows it integrates as the CSV's weights
(``output.optimize_files.case_columns``) against the optimiser's own quadrature.
"""

import math

import numpy as np
import pytest

from twr_opt import Layout, PathDynamics, PathTracking, RobotParams, VelocityProfileProblem, paper_path
from twr_opt.output.optimize_files import case_columns
from twr_opt.util.quadrature import interpolatory_weights, simpson_weights


def test_each_stretch_integrates_its_polynomials_exactly():
    rng = np.random.default_rng(7)
    bounds = np.array([0.0, 0.4, 1.1, 1.5, 2.9])
    inside = [rng.uniform(a, b, n) for a, b, n in zip(bounds[:-1], bounds[1:], (0, 1, 3, 5), strict=True)]
    t = np.sort(np.r_[bounds, np.concatenate(inside)])
    w = interpolatory_weights(t, bounds)
    assert np.sum(w) == pytest.approx(2.9, rel=1e-14)
    # the stretch with the fewest samples (2) sets the degree the whole rule integrates: 1
    assert np.sum(w * t) == pytest.approx(2.9**2 / 2, rel=1e-13)
    # each stretch on its own: degree n - 1 through its n samples
    for a, b, k in zip(bounds[:-1], bounds[1:], (0, 1, 3, 5), strict=True):
        on = (t >= a) & (t <= b)
        local = interpolatory_weights(t[on], [a, b])
        degree = k + 1
        assert np.sum(local * t[on] ** degree) == pytest.approx((b ** (degree + 1) - a ** (degree + 1))
                                                                 / (degree + 1), rel=1e-11)


def test_two_and_three_samples_are_the_trapezoid_and_simpson():
    t = np.linspace(0.0, 2.0, 3)
    np.testing.assert_allclose(interpolatory_weights(t, [0.0, 2.0]), simpson_weights(t), rtol=1e-14)
    np.testing.assert_allclose(interpolatory_weights(t, t), [0.5, 1.0, 0.5], rtol=1e-14)


@pytest.mark.parametrize("bounds, match", [([0.0, 0.7], "boundaries"), ([1.0, 0.0], "boundaries"),
                                           ([0.0], "boundaries")])
def test_boundaries_that_are_not_samples_are_refused(bounds, match):
    with pytest.raises(ValueError, match=match):
        interpolatory_weights([0.0, 0.5, 1.0], bounds)


def test_too_many_samples_a_stretch_are_refused():
    with pytest.raises(ValueError, match="at most 8"):
        interpolatory_weights(np.linspace(0.0, 1.0, 9), [0.0, 1.0])


@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite-simpson", "legendre-2", "radau-3"])
def test_an_optimums_rows_integrate_to_its_effort(scheme):
    """Min-torque on the slope, N = 40: it waits at the start, where the torques jump as it sets
    off. The CSV's rows with their weights (``case_columns``) against the optimiser's own
    quadrature of the torques at its points (which the rows interpolate) and the duration; a
    trapezoid over the rows missed it by 0.02 % (radau-3) to 1.1 % (trapezoidal: the wait)."""
    dyn = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))
    r = VelocityProfileProblem(dyn, "min-torque", scheme=scheme, intervals=40).solve(
        gamma=math.pi / 24, duration=19.142)
    assert r.success and r.dwell[0] > 1.0
    cols = case_columns(r)
    w = cols["quadrature_weight"]
    assert np.sum(w) == pytest.approx(r.duration, rel=1e-12)
    effort = np.sum(w * (cols["M1"] ** 2 + cols["M2"] ** 2))
    assert effort == pytest.approx(r.effort, rel=1e-8)
    trapezoid = np.trapezoid(cols["M1"] ** 2 + cols["M2"] ** 2, cols["t"])
    assert abs(trapezoid - r.effort) > 1e-4 * r.effort  # what the weights are for

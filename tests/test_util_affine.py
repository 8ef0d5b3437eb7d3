"""``util.affine.AffineMap``: a function affine in its input, by its coefficients."""

import casadi as ca
import numpy as np

from twr_opt.util.affine import AffineMap


def test_an_affine_function_by_its_coefficients_equals_its_evaluation():
    p = ca.MX.sym("p", 3)
    f = ca.Function("bounds", [p], [ca.vertcat(-p[1], 3.0, -ca.inf), 2 * p + 1])
    affine = AffineMap.of(f)
    assert affine is not None
    for at in (np.array([0.5, 4.0, -1.25]), np.random.default_rng(0).normal(size=3)):
        expected = np.concatenate([np.asarray(v, dtype=float).ravel() for v in f(at)])
        np.testing.assert_array_equal(affine(at), expected)


def test_a_function_not_affine_or_with_a_row_of_two_inputs_is_left_to_casadi():
    """None: its caller evaluates the function itself."""
    p = ca.MX.sym("p", 2)
    assert AffineMap.of(ca.Function("bounds", [p], [ca.vertcat(p[0] ** 2, -1.0), p])) is None
    assert AffineMap.of(ca.Function("bounds", [p], [ca.vertcat(p[0] + p[1], -1.0), p])) is None

"""The uniform-grid cubic (util.uniform_cubic) against scipy's not-a-knot spline of the same data."""

import shutil

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from twr_opt.util import uniform_cubic
from twr_opt.util.c_library import native_allowed
from twr_opt.util.uniform_cubic import UniformCubic


def data(kind, x):
    rng = np.random.default_rng(len(kind))
    if kind == "smooth":
        return np.c_[np.sin(3 * x), np.cos(x) * x**2]
    return rng.normal(size=(x.size, 2))  # rough: every cell's cubic differs


@pytest.mark.parametrize("kind", ["smooth", "rough"])
def test_equals_scipys_spline_on_the_grid_and_between(kind):
    x = np.linspace(-0.3, 2.7, 301)
    y = data(kind, x)
    p = np.r_[x, np.random.default_rng(1).uniform(x[0], x[-1], 5000)]
    reference = make_interp_spline(x, y, k=3)(p)
    scale = np.max(np.abs(y))
    np.testing.assert_allclose(UniformCubic(x, y)(p), reference, rtol=0, atol=1e-14 * scale)
    np.testing.assert_allclose(UniformCubic(x, y[:, 0])(p), reference[:, 0], rtol=0, atol=1e-14 * scale)
    # a little beyond the grid, the end cells' cubics go on, as scipy's do
    outside = np.r_[x[0] - 0.01, x[-1] + 0.01]
    np.testing.assert_allclose(UniformCubic(x, y)(outside), make_interp_spline(x, y, k=3)(outside),
                               rtol=1e-9, atol=1e-9 * scale)


@pytest.mark.skipif(shutil.which("cc") is None or not native_allowed(),
                    reason="no C compiler, or TWR_OPT_NATIVE=0")
def test_native_and_numpy_give_the_same_numbers(monkeypatch):
    x = np.linspace(0.0, 1.0, 101)
    spline = UniformCubic(x, data("rough", x))
    p = np.r_[np.random.default_rng(2).uniform(-0.1, 1.1, 3000), x, np.nan]
    assert uniform_cubic._native() is not None
    fast = spline(p)
    monkeypatch.setattr(uniform_cubic, "_native", lambda: None)
    slow = spline(p)
    np.testing.assert_array_equal(fast, slow)
    assert np.all(np.isnan(fast[-1]))  # NaN in, NaN out


def test_refuses_an_uneven_grid_and_bad_shapes():
    x = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ValueError, match="evenly spaced"):
        UniformCubic(np.r_[x[:5], x[5:] + 0.01], np.zeros(11))
    with pytest.raises(ValueError, match="one row each"):
        UniformCubic(x, np.zeros(10))
    with pytest.raises(ValueError, match="1-D"):
        UniformCubic(x, np.zeros(11))(np.zeros((2, 2)))


@pytest.mark.parametrize("native", [True, False])
def test_writes_into_a_callers_rows(monkeypatch, native):
    """``out``: the values a column a row of a caller's block (the model's inputs), the same
    numbers as the plain call; a block of the wrong shape or layout is refused."""
    if not native:
        monkeypatch.setattr(uniform_cubic, "_native", lambda: None)
    x = np.linspace(0.0, 1.0, 101)
    spline = UniformCubic(x, data("smooth", x))
    p = np.random.default_rng(3).uniform(-0.1, 1.1, 257)
    block = np.full((6, p.size), 7.0)
    assert spline(p, out=block[3:5]) is not None
    np.testing.assert_array_equal(block[3:5].T, spline(p))
    assert np.all(block[[0, 1, 2, 5]] == 7.0)  # the other rows untouched
    for wrong in (np.empty((2, p.size + 1)), np.empty((p.size, 2)).T, np.empty((3, p.size))):
        with pytest.raises(ValueError, match="out must be"):
            spline(p, out=wrong)

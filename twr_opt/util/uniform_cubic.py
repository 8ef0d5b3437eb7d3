"""A cubic interpolating spline on a uniform grid, evaluated cell by cell: no knot search.

scipy's ``make_interp_spline(x, y, k=3)`` (not-a-knot) fits it; each cell
``[x_i, x_i+1]`` of the grid lies inside one of its polynomial pieces, kept
here as its Taylor coefficients at ``x_i`` (the spline's value and first three
derivatives there, from scipy). A point finds its cell by one multiplication
(``(p - x_0) / dx``, clamped to the grid: beyond it the end cells' cubics go
on, as scipy's extrapolation does) and is a Horner step of four terms away.
The values equal scipy's to a few units in the last place (the same cubic,
another rounding).

A result's check evaluates the heading and the bracket angle at every sample
right after a solve; scipy's search and basis recursion cost about 50 ns a
point, the loop below (``util.c_library``, where a C compiler is) about 5 ns.
Without one, numpy does the same operations in the same order: the same numbers.
"""

from __future__ import annotations

import ctypes

import numpy as np
from scipy.interpolate import make_interp_spline

from .c_library import address, native_function

__all__ = ["UniformCubic"]

UNIFORM_TOL = 1e-9  # a grid whose points are this far (relative to a cell) from even spacing is refused

SOURCE = r"""
/* Each of n points p in the cubic of its cell (clamped to 0..cells-1) on a uniform grid
   from x0, inv_dx = 1/dx; coef: cells x cols x 4 Taylor coefficients at the cells' left
   ends left; out: cols x n (a row a column of values). As numpy does it in util.uniform_cubic. */
void twr_uniform_cubic(long long n, const double* p, long long cells, double x0, double inv_dx,
                       const double* left, const double* coef, long long cols, double* out) {
  long long i, c, k;
  for (i = 0; i < n; ++i) {
    double t = (p[i] - x0) * inv_dx, u;
    if (!(t >= 0.0)) k = 0;  /* NaN too: its value stays NaN */
    else if (t >= (double)(cells - 1)) k = cells - 1;
    else k = (long long)t;
    u = p[i] - left[k];
    for (c = 0; c < cols; ++c) {
      const double* a = coef + (k * cols + c) * 4;
      out[c * n + i] = ((a[3] * u + a[2]) * u + a[1]) * u + a[0];
    }
  }
}
"""
_ARGUMENTS = [ctypes.c_longlong, ctypes.c_void_p, ctypes.c_longlong, ctypes.c_double, ctypes.c_double,
              ctypes.c_void_p, ctypes.c_void_p, ctypes.c_longlong, ctypes.c_void_p]


def _native():
    return native_function(SOURCE, "twr_uniform_cubic", None, _ARGUMENTS)


class UniformCubic:
    """``spline(p) -> (n, cols)``: the not-a-knot cubic interpolating ``values`` (m,) or
    (m, cols) at the uniform grid ``x`` (m,), as ``make_interp_spline(x, values, k=3)``."""

    def __init__(self, x, values):
        x = np.asarray(x, dtype=float)
        values = np.asarray(values, dtype=float)
        if x.ndim != 1 or x.size < 4 or values.shape[0] != x.size:
            raise ValueError(f"x must be 1-D with at least 4 points and values one row each, got "
                             f"{x.shape} and {values.shape}")
        dx = (x[-1] - x[0]) / (x.size - 1)
        if not dx > 0 or np.max(np.abs(x - (x[0] + dx * np.arange(x.size)))) > UNIFORM_TOL * dx:
            raise ValueError("x must be evenly spaced and increasing")
        spline = make_interp_spline(x, values, k=3)
        self._x0, self._inv_dx, self._left = float(x[0]), 1.0 / dx, np.ascontiguousarray(x[:-1])
        self._shape = values.shape[1:]
        middle = x[:-1] + 0.5 * np.diff(x)  # the third derivative is constant on a cell: taken inside it
        taylor = [spline(x[:-1]), spline(x[:-1], 1), spline(x[:-1], 2) / 2, spline(middle, 3) / 6]
        # (cells, cols, 4): each cell's coefficients of every column together
        self._coef = np.ascontiguousarray(np.stack([t.reshape(x.size - 1, -1) for t in taylor], axis=-1))
        self._addresses = (self._left.ctypes.data, self._coef.ctypes.data)  # kept alive with the arrays

    def __call__(self, p, out: np.ndarray | None = None) -> np.ndarray:
        """The values at ``p`` (a number or 1-D), shape ``p.shape + values.shape[1:]``;
        with ``out``, a C-contiguous (cols, n) array, written there a column a row (a
        caller's block of inputs) and returned as it is."""
        p = np.ascontiguousarray(np.atleast_1d(np.asarray(p, dtype=float)))
        if p.ndim != 1:
            raise ValueError(f"p must be a number or 1-D, got shape {p.shape}")
        cells, cols = self._coef.shape[:2]
        given = out is not None
        if not given:
            out = np.empty((cols, p.size))
        elif not (out.shape == (cols, p.size) and out.dtype == np.float64 and out.flags.c_contiguous):
            raise ValueError(f"out must be a C-contiguous float array of shape ({cols}, {p.size}), "
                             f"got {out.shape}")
        fn = _native()
        if fn is not None:
            fn(p.size, address(p), cells, self._x0, self._inv_dx, *self._addresses, cols, address(out))
        else:
            t = (p - self._x0) * self._inv_dx
            k = np.fmin(np.fmax(t, 0.0), cells - 1).astype(np.intp)  # NaN: cell 0, value NaN
            u = p - self._left[k]
            a = self._coef[k].transpose(1, 2, 0)  # (cols, 4, n)
            out[:] = ((a[:, 3] * u + a[:, 2]) * u + a[:, 1]) * u + a[:, 0]
        return out if given else out.T.reshape(p.shape + self._shape)

"""Quadrature weights for sampled histories."""

from __future__ import annotations

import numpy as np

__all__ = ["simpson_weights", "integrate", "interpolatory_weights"]


def simpson_weights(t) -> np.ndarray:
    """Weights (s) such that ``sum(w * y) ~ int y dt`` on the uniform grid ``t`` (n,).

    Composite Simpson; with an even count the last interval by the trapezoid
    rule; fewer than 3 samples by the trapezoid rule.
    """
    t = np.asarray(t, dtype=float)
    n = t.size
    w = np.zeros(n)
    if n < 3:
        w[:-1] += 0.5 * np.diff(t)
        w[1:] += 0.5 * np.diff(t)
        return w
    m = n if n % 2 else n - 1
    h = (t[m - 1] - t[0]) / (m - 1)
    w[:m] = 2.0
    w[1:m - 1:2] = 4.0
    w[0] = w[m - 1] = 1.0
    w *= h / 3
    if m < n:
        w[-2:] += 0.5 * (t[-1] - t[-2])
    return w


def integrate(y, t) -> float:
    """``int y dt`` of samples ``y`` on the uniform grid ``t`` (``simpson_weights``)."""
    return float(np.dot(simpson_weights(t), np.asarray(y, dtype=float)))


def interpolatory_weights(t, boundaries) -> np.ndarray:
    """Weights (s) such that ``sum(w * y) ~ int y dt`` on the increasing samples ``t`` (n,):
    each stretch between consecutive ``boundaries`` (among the samples) by the polynomial
    through its samples, ends included (two: the trapezoid; three evenly spaced: Simpson's;
    a collocation interval's nodes and points: as exact as the scheme's polynomials).

    Raises ``ValueError`` where a boundary is not a sample or a stretch holds samples too
    many for a stable rule (over 8)."""
    t, b = np.asarray(t, dtype=float), np.asarray(boundaries, dtype=float)
    lo, hi = np.searchsorted(t, b[:-1], "left"), np.searchsorted(t, b[1:], "right")
    if b.size < 2 or np.any(np.diff(b) <= 0) or not np.array_equal(t[np.minimum(lo, t.size - 1)], b[:-1]) \
            or not np.array_equal(t[hi - 1], b[1:]):
        raise ValueError("the boundaries must be increasing samples of t")
    w = np.zeros(t.size)
    for i, j, start, end in zip(lo, hi, b[:-1], b[1:], strict=True):
        if j - i > 8:
            raise ValueError(f"{j - i} samples between {start:g} and {end:g}: at most 8 a stretch")
        s = (t[i:j] - start) / (end - start)
        moments = 1.0 / np.arange(1, s.size + 1)  # int_0^1 s^k ds
        w[i:j] += (end - start) * np.linalg.solve(np.vander(s, increasing=True).T, moments)
    return w

"""Quadrature weights for sampled histories."""

from __future__ import annotations

import numpy as np

__all__ = ["simpson_weights", "integrate"]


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

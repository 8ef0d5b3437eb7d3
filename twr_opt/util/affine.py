"""A CasADi function of one input that is affine in it, as its coefficients: ``c + J p`` by numpy.

The NLP's bounds hold the limits and the duration as they are given (each bound one
parameter's, or none), and a warm re-solve reads them after every change of a parameter: a
CasADi call costs more there than the few products of the parameters that enter them.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["AffineMap"]


class AffineMap:
    """``f(p) = constant + J p`` stacked over ``f``'s outputs, each row of ``J`` with one
    nonzero at most; ``AffineMap.of(f)`` is None where ``f`` is not of that form."""

    def __init__(self, constant: np.ndarray, rows: np.ndarray, cols: np.ndarray, slopes: np.ndarray):
        self.constant, self.rows, self.cols, self.slopes = constant, rows, cols, slopes
        self.inputs = np.unique(cols)  # the entries of p that enter

    @classmethod
    def of(cls, f: ca.Function) -> AffineMap | None:
        p = f.mx_in(0)
        stacked = ca.vertcat(*f(p)) if f.n_out() > 1 else f(p)
        jacobian = ca.jacobian(stacked, p)
        if ca.depends_on(jacobian, p):
            return None
        zero = np.zeros(p.shape)
        slopes = ca.Function("slopes", [p], [jacobian])(zero).sparse().tocoo()
        if np.unique(slopes.row).size != slopes.row.size:  # a row of two parameters: CasADi's own
            return None
        constant = np.asarray(ca.Function("constant", [p], [stacked])(zero), dtype=float).ravel()
        return cls(constant, slopes.row, slopes.col, slopes.data)

    def __call__(self, p) -> np.ndarray:
        """The stacked outputs at ``p`` (1-D)."""
        out = self.constant.copy()
        out[self.rows] += self.slopes * np.asarray(p, dtype=float)[self.cols]
        return out

"""Hermite-Simpson collocation (separated form): nodes and midpoints, Simpson quadrature."""

from __future__ import annotations

import casadi as ca
import numpy as np

from .base import Collocation, repeat_rows, take_columns

__all__ = ["HermiteSimpson"]


def _interleave(A, B):
    """Columns A0, B0, A1, B1, ..., A_N (A has one more column than B)."""
    cols = []
    for k in range(B.shape[1]):
        cols += [A[:, k], B[:, k]]
    cols.append(A[:, -1])
    return ca.horzcat(*cols)


class HermiteSimpson(Collocation):
    """A cubic state per interval through its nodes, collocated at the midpoint ``Xm``."""

    def _transcribe(self, opti: ca.Opti) -> None:
        N, X, U = self.N, self.X, self.U
        self.Xm = opti.variable(self.nx, N)
        Um = (U[:, :-1] + U[:, 1:]) / 2
        f = self.ode.map(N + 1)(X, U)
        fm = self.ode.map(N)(self.Xm, Um)
        hh = repeat_rows(self.h, self.nx)
        opti.subject_to(ca.vec(self.Xm - (X[:, :-1] + X[:, 1:]) / 2 - hh / 8 * (f[:, :-1] - f[:, 1:])) == 0)
        opti.subject_to(ca.vec(X[:, 1:] - X[:, :-1] - hh / 6 * (f[:, :-1] + 4 * fm + f[:, 1:])) == 0)
        self.x = _interleave(X, self.Xm)
        self.u = _interleave(U, Um)
        self.interval = np.minimum(np.arange(2 * N + 1) // 2, N - 1)
        self.fraction = np.r_[np.tile([0.0, 0.5], N), 1.0]

    def point_variables(self) -> dict[str, ca.MX]:
        return {"Xm": self.Xm}

    def _set_point_initial(self, opti, x_of_t, t_points) -> None:
        opti.set_initial(self.Xm, x_of_t(t_points[1::2]))

    def interior_states(self) -> ca.MX:
        return self.x[:, 1:-1]

    def between_nodes(self) -> ca.MX:
        # The cubic can run back past its nodes where an interval is slow (a
        # first interval on a slope): keeping the midpoint between them prevents it.
        return self.Xm

    def integral(self, values) -> ca.MX:
        return ca.sum2(self.h * (values[:, 0:-1:2] + 4 * values[:, 1::2] + values[:, 2::2]) / 6)

    def closing_weight(self, k: int):
        return self.h[k] / 6

    def state_samples(self, row: int) -> ca.MX:
        # The cubic through the nodes' values with the ODE's slopes there (dp, then ddp).
        X, h = self.X, self.h
        slope = X[1, :] if row == 0 else self.U[0, :]
        h00, h10, h01, h11 = (ca.DM(b) for b in _hermite_basis(self.check_fractions))
        return (ca.mtimes(h00, X[row, :-1]) + ca.mtimes(h10, h * slope[:, :-1]) + ca.mtimes(h01, X[row, 1:])
                + ca.mtimes(h11, h * slope[:, 1:]))

    def _dense_states(self, values, k, s, hk) -> np.ndarray:
        X = values["X"]
        f = self._f(X, values["U"])
        h00, h10, h01, h11 = _hermite_basis(s)
        X0, X1 = take_columns(X, k), take_columns(X, k + 1)
        f0, f1 = take_columns(f, k), take_columns(f, k + 1)
        return h00 * X0 + h10 * hk * f0 + h01 * X1 + h11 * hk * f1


def _hermite_basis(s):
    """The cubic Hermite basis at the fractions ``s``: the start's value and slope, the end's."""
    return 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2

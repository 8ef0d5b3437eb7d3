"""Gauss collocation: states at the nodes and at ``D`` Legendre or Radau points per interval."""

from __future__ import annotations

import casadi as ca
import numpy as np

from .base import Collocation, repeat_rows, take_columns

__all__ = ["GaussCollocation", "Legendre", "Radau"]


def collocation_matrices(taus: np.ndarray):
    """Derivative matrix C, end-value vector D and quadrature weights B of
    the Lagrange basis on ``[0, *taus]`` (CasADi's direct_collocation example)."""
    pts = np.r_[0.0, taus]
    d = len(taus)
    C = np.zeros((d + 1, d + 1))
    D = np.zeros(d + 1)
    B = np.zeros(d + 1)
    for j in range(d + 1):
        basis = np.poly1d([1.0])
        for r in range(d + 1):
            if r != j:
                basis *= np.poly1d([1.0, -pts[r]]) / (pts[j] - pts[r])
        D[j] = basis(1.0)
        dbasis = np.polyder(basis)
        for r in range(d + 1):
            C[j, r] = dbasis(pts[r])
        B[j] = np.polyint(basis)(1.0)
    return C, D, B


def lagrange_basis(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Lagrange basis through ``points`` evaluated at ``s``: (len(points), *s.shape)."""
    L = np.ones((len(points), *np.shape(s)))
    for j, pj in enumerate(points):
        for r, pr in enumerate(points):
            if r != j:
                L[j] *= (s - pr) / (pj - pr)
    return L


class GaussCollocation(Collocation):
    """A state polynomial of degree ``D`` per interval through its start node and ``Xc``."""

    def _transcribe(self, opti: ca.Opti) -> None:
        N, X, U = self.N, self.X, self.U
        d = self.scheme.degree
        taus = self.taus = self.scheme.local_points()
        self.C, self.D, self.B = collocation_matrices(taus)
        self.Xc = opti.variable(self.nx, N * d)
        U_points = ca.horzcat(*[(1 - taus[j]) * U[:, k] + taus[j] * U[:, k + 1]
                                for k in range(N) for j in range(d)])
        f = self.ode.map(N * d)(self.Xc, U_points)
        hh = repeat_rows(self.h, self.nx)
        for j in range(d):
            # Derivative of each interval's polynomial at its point j.
            xdot = self.C[0, j + 1] * X[:, :-1]
            for r in range(d):
                xdot = xdot + self.C[r + 1, j + 1] * self.Xc[:, r::d]
            opti.subject_to(ca.vec(xdot - hh * f[:, j::d]) == 0)
        x_end = self.D[0] * X[:, :-1]
        for r in range(d):
            x_end = x_end + self.D[r + 1] * self.Xc[:, r::d]
        opti.subject_to(ca.vec(X[:, 1:] - x_end) == 0)
        self.x, self.u = self.Xc, U_points
        self.interval = np.repeat(np.arange(N), d)
        self.fraction = np.tile(taus, N)

    def point_variables(self) -> dict[str, ca.MX]:
        return {"Xc": self.Xc}

    def _set_point_initial(self, opti, x_of_t, t_points) -> None:
        opti.set_initial(self.Xc, x_of_t(t_points))

    def integral(self, values) -> ca.MX:
        d = self.scheme.degree
        per_interval = 0
        for j in range(d):
            per_interval = per_interval + self.B[j + 1] * values[:, j::d]
        return ca.sum2(self.h * per_interval)

    def state_samples(self, row: int) -> ca.MX:
        # Each interval's polynomial is linear in its start node and points: one basis for all.
        d = self.scheme.degree
        L = lagrange_basis(np.r_[0.0, self.taus], self.check_fractions)  # (d+1, m)
        x = ca.mtimes(ca.DM(L[0]), self.X[row, :-1])
        for r in range(d):
            x = x + ca.mtimes(ca.DM(L[r + 1]), self.Xc[row, r::d])
        return x

    def _dense_states(self, values, k, s, hk) -> np.ndarray:
        d = self.scheme.degree
        X, Xc = values["X"], values["Xc"]
        Lx = lagrange_basis(np.r_[0.0, self.taus], s)  # (d+1, n)
        x = Lx[0] * take_columns(X, k)
        for r in range(d):
            x = x + Lx[r + 1] * take_columns(Xc, k * d + r)
        return x


class Legendre(GaussCollocation):
    """Gauss-Legendre points: all strictly inside the interval, so the nodes are extra points."""

    def interior_states(self) -> ca.MX:
        return ca.horzcat(self.Xc, self.X[:, 1:-1])

    def boundary_points(self):
        return self.X, self.U


class Radau(GaussCollocation):
    """Gauss-Radau points: the last one of each interval is the next node."""

    def interior_states(self) -> ca.MX:
        return self.Xc[:, :-1]  # its last point is the final node

    def boundary_points(self):
        return self.X[:, :1], self.U[:, :1]

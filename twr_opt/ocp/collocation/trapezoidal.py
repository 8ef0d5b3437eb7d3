"""Trapezoidal collocation: states and controls at the nodes only."""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from .base import Collocation, repeat_rows, take_columns
from .trapezoidal_grid import grid_into

__all__ = ["Trapezoidal"]


class Trapezoidal(Collocation):
    """``x_{k+1} = x_k + h_k (f_k + f_{k+1}) / 2``; its evaluation points are the nodes."""

    # Between two nodes the control is linear and the states quadratic in time: 7 samples
    # find the peaks within 3.7e-5 of those of 401 (min-time, min-torque and the cone
    # program's profiles at N = 100 and 200; 11 samples: 1.1e-5).
    dense_per_interval = 7

    def _transcribe(self, opti: ca.Opti) -> None:
        N, X, U = self.N, self.X, self.U
        f = self.ode.map(N + 1)(X, U)
        hh = repeat_rows(self.h, self.nx)
        opti.subject_to(ca.vec(X[:, 1:] - X[:, :-1] - 0.5 * hh * (f[:, :-1] + f[:, 1:])) == 0)
        self.x, self.u = X, U
        self.interval = np.minimum(np.arange(N + 1), N - 1)
        self.fraction = np.r_[np.zeros(N), 1.0]

    def interior_states(self) -> ca.MX:
        return self.X[:, 1:-1]

    def integral(self, values) -> ca.MX:
        return ca.sum2(self.h * (values[:, :-1] + values[:, 1:]) / 2)

    def closing_weight(self, k: int):
        return self.h[k] / 2

    def on_check_grid(self, values: dict, h_values,
                      out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        # The check's grid is every interval's fractions in turn (its evaluation points are
        # nodes, among them): ``at``'s operations over (interval, fraction) with no gathers,
        # after every solve, in one native pass where it can be (trapezoidal_grid).
        X, U = values["X"], values["U"]
        if out is None:
            out = np.empty((self.nx + self.nu, self.N * self.dense_per_interval))
        grid_into(out, X, self._f(X, U), U, self._durations(h_values), self._check_weights)
        return out[:self.nx], out[self.nx:]

    @cached_property
    def _check_weights(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``s, s**2 / 2, 1 - s`` at the check's fractions ``s``, as ``at`` computes them."""
        s = self.check_fractions
        return s, s**2 / 2, 1 - s

    def _dense_states(self, values, k, s, hk) -> np.ndarray:
        # The state's quadratic in each interval: its derivative is linear between the nodes.
        X = values["X"]
        f = self._f(X, values["U"])
        f0, f1 = take_columns(f, k), take_columns(f, k + 1)
        return take_columns(X, k) + hk * (s * f0 + s**2 / 2 * (f1 - f0))

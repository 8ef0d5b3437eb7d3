"""What every collocation scheme offers a caller: variables, evaluation points, quadrature, dense output.

A transcription knows nothing of wheels: it makes the decision variables of
a ``casadi.Opti``, imposes the collocation (defect) equations, and offers
the *evaluation points* where a caller evaluates path constraints and the
running cost, with a quadrature ``integral(L) ~ int L dt``. The interval
durations ``h_k`` are given by the caller: ``T/N`` each for a uniform grid,
or decision variables (so that, for instance, the nodes sit at fixed values
of a state).

In every scheme the control is continuous and piecewise linear, with its
values at the nodes as the variables. A control polynomial through the
collocation points oscillates between them where the optimum switches
(min-time profiles are bang-bang) and the torque with it (24 % over the
limit between points for Hermite-Simpson with a quadratic control); a control
constant per interval makes the torque jump at every node (zig-zags of
0.3 N m in min-torque profiles at N = 100). A linear interpolant can do
neither: between two nodes it stays between their values.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import casadi as ca
import numpy as np

from ...util.in_place import InPlaceCall
from .scheme import Scheme

__all__ = ["Collocation", "repeat_rows", "take_columns"]


def take_columns(values: np.ndarray, k) -> np.ndarray:
    """``values[:, k]`` for integer arrays ``k`` (``np.take``: several times faster)."""
    return np.take(values, k, axis=1)


def repeat_rows(h, rows: int):
    """Durations (1, N) repeated over ``rows`` state rows."""
    return ca.repmat(h, rows, 1)


class Collocation:
    """Collocation of an ODE inside ``opti`` (one subclass per scheme family).

    Parameters
    ----------
    opti : casadi.Opti
    scheme : Scheme
    intervals : int
        ``N``.
    ode : casadi.Function
        ``(x, u) -> xdot``, ``x`` of size ``nx``, ``u`` of size ``nu``.
    durations : casadi.MX (1, N)
        Interval durations ``h_k`` (s): parameters, variables or expressions.
    ode_values : callable, optional
        ``(X, U) -> xdot`` of ``ode`` on numpy arrays (nx, n), (nu, n): its twin for the
        dense check after every solve, where a CasADi call costs more than the arithmetic.

    Attributes
    ----------
    X : MX (nx, N+1)
        States at the nodes.
    U : MX (nu, N+1)
        Controls at the nodes (continuous, piecewise linear in between).
    x, u : MX (nx, M), (nu, M)
        States and controls at the ``M`` evaluation points.
    interval, fraction : ndarray (M,)
        Interval index and position within it (0..1) of each evaluation point.
    dense_per_interval : int
        Samples an interval of the dense check (``check_grid``), its ends included.
    """

    # The peaks between these samples, refined (util.peaks), miss those of 401 samples an
    # interval by at most 2.7e-5 of the peak on optimal profiles of every scheme (min-time,
    # min-torque, friction-limited; tests/test_util_peaks.py), against 8.5e-4 for 21 plain
    # samples; odd, for Simpson's rule over them (the battery energy).
    dense_per_interval = 11

    def __init__(self, opti: ca.Opti, scheme: Scheme, intervals: int, ode: ca.Function, durations,
                 ode_values: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None):
        if not (isinstance(intervals, (int, np.integer)) and intervals >= 1):
            raise ValueError(f"the number of intervals must be a positive integer, got {intervals!r}")
        self.scheme = scheme
        self.N = int(intervals)
        self.nx, self.nu = ode.size1_in(0), ode.size1_in(1)
        self.ode, self._ode_values = ode, ode_values
        self._ode_maps: dict[int, InPlaceCall] = {}
        self.h = durations
        self.X = opti.variable(self.nx, self.N + 1)
        self.U = opti.variable(self.nu, self.N + 1)
        self._transcribe(opti)

    # ------------------------------------------------------------ per family
    def _transcribe(self, opti: ca.Opti) -> None:
        """Point variables, defect equations, ``x, u, interval, fraction``."""
        raise NotImplementedError

    def point_variables(self) -> dict[str, ca.MX]:
        """The state variables other than the nodes' (name -> MX (nx, n))."""
        return {}

    def _set_point_initial(self, opti: ca.Opti, x_of_t, t_points: np.ndarray) -> None:
        """Initial values of ``point_variables`` from the states as a function of time."""

    def interior_states(self) -> ca.MX:
        """States at each distinct time strictly inside the horizon, each once:
        for inequalities that must be neither duplicated nor met by the
        boundary conditions (a rank-deficient constraint Jacobian stalls IPOPT)."""
        raise NotImplementedError

    def boundary_points(self) -> tuple[ca.MX, ca.MX] | None:
        """States and controls at the nodes the evaluation points miss, for
        path constraints (the control's extreme values sit at the nodes);
        None where the evaluation points include every node."""
        return None

    def between_nodes(self) -> ca.MX | None:
        """States inside the intervals that a caller should keep between their
        nodes' states (one column per interval), or None."""
        return None

    def forward_rows(self, intervals) -> list[ca.MX]:
        """Rows that are >= 0 where the motion goes forward on ``intervals`` (indices) at the
        dense check's samples: ``p`` never falls, its rate is never negative. For a slow
        motion whose polynomials ran back (a crawl mid-path, ``refine.py``); not everywhere:
        on every interval they cost 2.5x a radau-3 iteration. None (an empty list) where it
        cannot run back (``state_samples``)."""
        p, dp = (self.state_samples(row) for row in (0, 1))
        if p is None or not len(intervals):
            return []
        intervals = [int(k) for k in intervals]
        return [p[1:, intervals] - p[:-1, intervals], dp[1:-1, intervals]]

    def state_samples(self, row: int) -> ca.MX | None:
        """State ``row`` (0: ``p``, 1: its rate) at the dense check's fractions
        (``check_fractions``) of every interval, (m, N), as the NLP's variables make it; None
        where the motion cannot run back between the nodes anyway (its speed linear between
        theirs, which are never negative)."""
        return None

    def integral(self, values) -> ca.MX:
        """``int L dt`` from ``L`` at the evaluation points (1 x M)."""
        raise NotImplementedError

    def closing_weight(self, k: int):
        """The weight ``integral`` gives node ``k + 1`` for interval ``k``, where that node is
        an evaluation point shared with interval ``k + 1`` (whose conditions it is evaluated
        on); None where interval ``k`` has no such point of its own to share."""
        return None

    def _dense_states(self, values: dict, k: np.ndarray, s: np.ndarray, hk: np.ndarray) -> np.ndarray:
        """States at fraction ``s`` of intervals ``k`` from the numeric variables ``values``."""
        raise NotImplementedError

    # ------------------------------------------------------------ common
    @property
    def n_points(self) -> int:
        return self.interval.size

    def variables(self) -> dict[str, ca.MX]:
        """Every variable the scheme made: ``X``, ``U`` and ``point_variables``."""
        return {"X": self.X, "U": self.U, **self.point_variables()}

    def point_times(self, h_values) -> np.ndarray:
        """Times (s) of the evaluation points for numeric durations ``h_values`` (N,)."""
        h_values = self._durations(h_values)
        t_nodes = np.r_[0.0, np.cumsum(h_values)]
        return t_nodes[self.interval] + self.fraction * h_values[self.interval]

    def set_initial(self, opti: ca.Opti, x_of_t, u_of_t, h_values) -> None:
        """Initial guess from callables of time (arrays in, (n, len) out)."""
        h_values = self._durations(h_values)
        t_nodes = np.r_[0.0, np.cumsum(h_values)]
        opti.set_initial(self.X, x_of_t(t_nodes))
        opti.set_initial(self.U, u_of_t(t_nodes))
        self._set_point_initial(opti, x_of_t, self.point_times(h_values))

    def dense(self, values: dict, t_query, h_values) -> tuple[np.ndarray, np.ndarray]:
        """States and controls at any times, from the interpolating polynomials.

        Parameters
        ----------
        values : dict
            Numeric values of ``variables()`` (``X``, ``U``, ...), as from ``values_of``.
        t_query : array (n,)
            Times (s) within the horizon (clipped to it).
        h_values : array (N,)
            Numeric interval durations (s).
        """
        h_values = self._durations(h_values)
        t_nodes = np.r_[0.0, np.cumsum(h_values)]
        tq = np.clip(np.asarray(t_query, dtype=float), 0.0, t_nodes[-1])
        k = np.clip(np.searchsorted(t_nodes, tq, side="right") - 1, 0, self.N - 1)
        hk = h_values[k]
        s = (tq - t_nodes[k]) / hk
        return self._dense_states(values, k, s, hk), self._controls(values["U"], k, s)

    @cached_property
    def check_fractions(self) -> np.ndarray:
        """The fractions of an interval the dense check samples, its ends included."""
        return np.linspace(0.0, 1.0, self.dense_per_interval)

    @cached_property
    def check_grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where a result is checked (``ocp.postprocess``): ``(interval, fraction, points)``.

        ``dense_per_interval`` evenly spaced fractions of every interval in turn, its
        ends included, then the evaluation points that fall between them (none where
        the points are nodes or midpoints); ``points`` (M,) is where each evaluation
        point is among them, for one ``at`` call and one evaluation of the model."""
        m, fractions = self.dense_per_interval, self.check_fractions
        k, s = np.repeat(np.arange(self.N), m), np.tile(fractions, self.N)
        j = np.minimum(np.searchsorted(fractions, self.fraction), m - 1)
        on_grid = fractions[j] == self.fraction
        points = self.interval * m + j
        apart = np.flatnonzero(~on_grid)
        points[apart] = k.size + np.arange(apart.size)
        return np.r_[k, self.interval[apart]], np.r_[s, self.fraction[apart]], points

    def on_check_grid(self, values: dict, h_values,
                      out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``at`` the points of ``check_grid``: states (nx, n) and controls (nu, n), with
        ``out`` (nx + nu, n) the rows of it they are written into."""
        interval, fraction, _ = self.check_grid
        xs, us = self.at(values, h_values, interval, fraction)
        if out is None:
            return xs, us
        out[:self.nx], out[self.nx:] = xs, us
        return out[:self.nx], out[self.nx:]

    def at(self, values: dict, h_values, interval, fraction) -> tuple[np.ndarray, np.ndarray]:
        """States and controls (nx, n) and (nu, n) at the ``fraction`` (0..1) of
        ``interval`` (int), arrays (n,): the interval's polynomials, no search."""
        h = self._durations(h_values)
        k, s = np.asarray(interval, dtype=int), np.asarray(fraction, dtype=float)
        return self._dense_states(values, k, s, h[k]), self._controls(values["U"], k, s)

    @staticmethod
    def _controls(U: np.ndarray, k: np.ndarray, s: np.ndarray) -> np.ndarray:
        return take_columns(U, k) * (1 - s) + take_columns(U, k + 1) * s

    def values_of(self, value) -> dict[str, np.ndarray]:
        """Numeric values of ``variables()``; ``value`` maps an expression to
        numbers (``OptiSol.value``, ``opti.debug.value`` or similar)."""
        return {name: np.asarray(value(var), dtype=float).reshape(var.shape[0], -1, order="F")
                for name, var in self.variables().items()}

    def _durations(self, h_values) -> np.ndarray:
        h = np.asarray(h_values, dtype=float).ravel()
        return h if h.size == self.N else np.broadcast_to(h, (self.N,))  # one per interval, or one for all

    def _f(self, X, U) -> np.ndarray:
        if self._ode_values is not None:
            return self._ode_values(X, U)
        n = X.shape[1]
        if n not in self._ode_maps:  # expanded where it can be: half the time of a map's calls
            mapped = self.ode.map(n)
            self._ode_maps[n] = InPlaceCall(mapped.expand() if self.ode.is_a("SXFunction") else mapped)
        return self._ode_maps[n](X.ravel(order="F"), U.ravel(order="F"))[0]

"""Direct collocation of ``dx/dt = f(x, u)`` on ``N`` intervals.

A transcription knows nothing of wheels: it makes the decision variables of
a ``casadi.Opti``, imposes the collocation (defect) equations, and offers
the *evaluation points* where a caller evaluates path constraints and the
running cost, with a quadrature ``integral(L) ~ int L dt``. The interval
durations ``h_k`` are given by the caller: ``T/N`` each for a uniform grid,
or decision variables (so that, for instance, the nodes sit at fixed values
of a state).

Schemes (``Scheme.parse``):

- ``trapezoidal``: states at the nodes;
- ``hermite-simpson``: nodes and midpoints (separated form), Simpson quadrature;
- ``legendre-D`` / ``radau-D`` (``D`` = 2..5): states at the nodes and at ``D``
  Gauss-Legendre or Gauss-Radau points per interval.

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

import re
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["Scheme", "Collocation", "SCHEME_NAMES", "DEFAULT_SCHEME"]

SCHEME_NAMES = ("trapezoidal", "hermite-simpson",
                *(f"{family}-{d}" for family in ("legendre", "radau") for d in range(2, 6)))
# On a grid of nodes at fixed p, the trapezoidal scheme evaluates the dynamics
# at the nodes only, where they are known exactly: the cheapest NLP, and the
# model exact (ocp/problem.py). The others add points inside the intervals.
DEFAULT_SCHEME = "trapezoidal"


@dataclass(frozen=True)
class Scheme:
    """A collocation scheme: ``family`` and polynomial ``degree``."""

    family: str
    degree: int

    @classmethod
    def parse(cls, name: str | Scheme) -> Scheme:
        if isinstance(name, Scheme):
            return name
        text = str(name).strip().lower()
        if text == "trapezoidal":
            return cls("trapezoidal", 1)
        if text in ("hermite-simpson", "hermite_simpson"):
            return cls("hermite-simpson", 3)
        m = re.fullmatch(r"(legendre|radau)-?([2-5])", text)
        if m:
            return cls(m.group(1), int(m.group(2)))
        raise ValueError(f"unknown collocation scheme {name!r}: choose one of {', '.join(SCHEME_NAMES)}")

    @property
    def name(self) -> str:
        if self.family in ("trapezoidal", "hermite-simpson"):
            return self.family
        return f"{self.family}-{self.degree}"

    def local_points(self) -> np.ndarray:
        """Evaluation points of one interval as fractions of it: (0, 1) for
        trapezoidal, (0, 1/2, 1) for Hermite-Simpson (the ends shared with the
        neighbours), the collocation points otherwise."""
        if self.family == "trapezoidal":
            return np.array([0.0, 1.0])
        if self.family == "hermite-simpson":
            return np.array([0.0, 0.5, 1.0])
        return np.array(ca.collocation_points(self.degree, self.family))


class Collocation:
    """Collocation of an ODE inside ``opti``.

    Parameters
    ----------
    opti : casadi.Opti
    scheme : Scheme or str
    intervals : int
        ``N``.
    ode : casadi.Function
        ``(x, u) -> xdot``, ``x`` of size ``nx``, ``u`` of size ``nu``.
    durations : casadi.MX (1, N)
        Interval durations ``h_k`` (s): parameters, variables or expressions.

    Attributes
    ----------
    X : MX (nx, N+1)
        States at the nodes.
    x, u : MX (nx, M), (nu, M)
        States and controls at the ``M`` evaluation points.
    interval, fraction : ndarray (M,)
        Interval index and position within it (0..1) of each evaluation point.
    """

    def __init__(self, opti: ca.Opti, scheme: Scheme | str, intervals: int, ode: ca.Function,
                 durations):
        if not (isinstance(intervals, (int, np.integer)) and intervals >= 1):
            raise ValueError(f"the number of intervals must be a positive integer, got {intervals!r}")
        self.scheme = Scheme.parse(scheme)
        self.N = N = int(intervals)
        self.nx, self.nu = ode.size1_in(0), ode.size1_in(1)
        self.ode = ode
        self.h = h = durations
        self.X = X = opti.variable(self.nx, N + 1)
        family = self.scheme.family
        if family == "trapezoidal":
            self.U = opti.variable(self.nu, N + 1)
            f = ode.map(N + 1)(X, self.U)
            hh = _rep(h, self.nx)
            opti.subject_to(ca.vec(X[:, 1:] - X[:, :-1] - 0.5 * hh * (f[:, :-1] + f[:, 1:])) == 0)
            self.x, self.u = X, self.U
            self.interval = np.minimum(np.arange(N + 1), N - 1)
            self.fraction = np.r_[np.zeros(N), 1.0]
        elif family == "hermite-simpson":
            self.Xm = opti.variable(self.nx, N)
            self.U = opti.variable(self.nu, N + 1)
            Um = (self.U[:, :-1] + self.U[:, 1:]) / 2
            f = ode.map(N + 1)(X, self.U)
            fm = ode.map(N)(self.Xm, Um)
            hh = _rep(h, self.nx)
            opti.subject_to(ca.vec(self.Xm - (X[:, :-1] + X[:, 1:]) / 2
                                   - hh / 8 * (f[:, :-1] - f[:, 1:])) == 0)
            opti.subject_to(ca.vec(X[:, 1:] - X[:, :-1] - hh / 6 * (f[:, :-1] + 4 * fm + f[:, 1:])) == 0)
            self.x = _interleave(X, self.Xm)
            self.u = _interleave(self.U, Um)
            self.interval = np.minimum(np.arange(2 * N + 1) // 2, N - 1)
            self.fraction = np.r_[np.tile([0.0, 0.5], N), 1.0]
        else:
            d = self.scheme.degree
            taus = self.scheme.local_points()
            self.C, self.D, self.B = _collocation_matrices(taus)
            self.Xc = opti.variable(self.nx, N * d)
            self.U = opti.variable(self.nu, N + 1)
            U_points = ca.horzcat(*[(1 - taus[j]) * self.U[:, k] + taus[j] * self.U[:, k + 1]
                                    for k in range(N) for j in range(d)])
            f = ode.map(N * d)(self.Xc, U_points)
            hh = _rep(h, self.nx)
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

    @property
    def n_points(self) -> int:
        return self.interval.size

    def interior_states(self) -> ca.MX:
        """States at each distinct time strictly inside the horizon, each once:
        for inequalities that must be neither duplicated nor met by the
        boundary conditions (a rank-deficient constraint Jacobian stalls IPOPT)."""
        fam = self.scheme.family
        if fam == "trapezoidal":
            return self.X[:, 1:-1]
        if fam == "hermite-simpson":
            return self.x[:, 1:-1]
        if fam == "radau":
            return self.Xc[:, :-1]  # its last point is the final node
        return ca.horzcat(self.Xc, self.X[:, 1:-1])

    def boundary_points(self) -> tuple[ca.MX, ca.MX] | None:
        """States and controls at the nodes the evaluation points miss, for
        path constraints (the control's extreme values sit at the nodes):
        all nodes for Legendre, the first for Radau (its last point in each
        interval is the next node), none for the schemes whose points
        include the nodes."""
        fam = self.scheme.family
        if fam == "legendre":
            return self.X, self.U
        if fam == "radau":
            return self.X[:, :1], self.U[:, :1]
        return None

    # ---------------------------------------------------------------- integrals
    def integral(self, values) -> ca.MX:
        """``int L dt`` from ``L`` at the evaluation points (1 x M)."""
        h, fam = self.h, self.scheme.family
        if fam == "trapezoidal":
            return ca.sum2(h * (values[:, :-1] + values[:, 1:]) / 2)
        if fam == "hermite-simpson":
            return ca.sum2(h * (values[:, 0:-1:2] + 4 * values[:, 1::2] + values[:, 2::2]) / 6)
        d = self.scheme.degree
        per_interval = 0
        for j in range(d):
            per_interval = per_interval + self.B[j + 1] * values[:, j::d]
        return ca.sum2(h * per_interval)

    # ---------------------------------------------------------------- times and guesses
    def point_times(self, h_values) -> np.ndarray:
        """Times (s) of the evaluation points for numeric durations ``h_values`` (N,)."""
        h_values = np.broadcast_to(np.asarray(h_values, dtype=float).ravel(), (self.N,))
        t_nodes = np.r_[0.0, np.cumsum(h_values)]
        return t_nodes[self.interval] + self.fraction * h_values[self.interval]

    def set_initial(self, opti: ca.Opti, x_of_t, u_of_t, h_values) -> None:
        """Initial guess from callables of time (arrays in, (n, len) out)."""
        h_values = np.broadcast_to(np.asarray(h_values, dtype=float).ravel(), (self.N,))
        t_nodes = np.r_[0.0, np.cumsum(h_values)]
        t_pts = self.point_times(h_values)
        fam = self.scheme.family
        opti.set_initial(self.X, x_of_t(t_nodes))
        opti.set_initial(self.U, u_of_t(t_nodes))
        if fam == "hermite-simpson":
            opti.set_initial(self.Xm, x_of_t(t_pts[1::2]))
        elif fam not in ("trapezoidal",):
            opti.set_initial(self.Xc, x_of_t(t_pts))

    # ---------------------------------------------------------------- dense output
    def dense(self, values: dict, t_query, h_values) -> tuple[np.ndarray, np.ndarray]:
        """States and controls at any times, from the interpolating polynomials.

        Parameters
        ----------
        values : dict
            Numeric ``X`` (and ``Xm``/``Xc``) and ``U``, as from ``values_of``.
        t_query : array (n,)
            Times (s) within the horizon.
        h_values : array (N,)
            Numeric interval durations (s).
        """
        h_values = np.broadcast_to(np.asarray(h_values, dtype=float).ravel(), (self.N,))
        t_nodes = np.r_[0.0, np.cumsum(h_values)]
        tq = np.clip(np.asarray(t_query, dtype=float), 0.0, t_nodes[-1])
        k = np.clip(np.searchsorted(t_nodes, tq, side="right") - 1, 0, self.N - 1)
        hk = h_values[k]
        s = (tq - t_nodes[k]) / hk
        X, U = values["X"], values["U"]
        fam = self.scheme.family
        if fam == "trapezoidal":
            f = self._f(X, U)
            x = X[:, k] + hk * (s * f[:, k] + s**2 / 2 * (f[:, k + 1] - f[:, k]))
            u = U[:, k] * (1 - s) + U[:, k + 1] * s
            return x, u
        if fam == "hermite-simpson":
            f = self._f(X, U)
            h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
            h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
            x = h00 * X[:, k] + h10 * hk * f[:, k] + h01 * X[:, k + 1] + h11 * hk * f[:, k + 1]
            return x, U[:, k] * (1 - s) + U[:, k + 1] * s
        d = self.scheme.degree
        taus = self.scheme.local_points()
        Xc = values["Xc"]
        Lx = _lagrange_basis(np.r_[0.0, taus], s)  # (d+1, n)
        x = Lx[0] * X[:, k]
        for r in range(d):
            x = x + Lx[r + 1] * Xc[:, k * d + r]
        return x, U[:, k] * (1 - s) + U[:, k + 1] * s

    def values_of(self, value) -> dict[str, np.ndarray]:
        """Numeric values of the variables; ``value`` maps an expression to
        numbers (``OptiSol.value``, ``opti.debug.value`` or similar)."""
        def grab(var, rows):
            return np.asarray(value(var), dtype=float).reshape(rows, -1, order="F")

        out = {"X": grab(self.X, self.nx), "U": grab(self.U, self.nu)}
        if self.scheme.family == "hermite-simpson":
            out["Xm"] = grab(self.Xm, self.nx)
        elif self.scheme.family != "trapezoidal":
            out["Xc"] = grab(self.Xc, self.nx)
        return out

    def _f(self, X, U) -> np.ndarray:
        return np.asarray(self.ode.map(X.shape[1])(X, U))


def _rep(h, rows: int):
    """Durations (1, N) repeated over ``rows`` state rows."""
    return ca.repmat(h, rows, 1)


def _interleave(A, B):
    """Columns A0, B0, A1, B1, ..., A_N (A has one more column than B)."""
    cols = []
    for k in range(B.shape[1]):
        cols += [A[:, k], B[:, k]]
    cols.append(A[:, -1])
    return ca.horzcat(*cols)


def _collocation_matrices(taus: np.ndarray):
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


def _lagrange_basis(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Lagrange basis through ``points`` evaluated at ``s``: (len(points), len(s))."""
    L = np.ones((len(points), len(s)))
    for j, pj in enumerate(points):
        for r, pr in enumerate(points):
            if r != j:
                L[j] *= (s - pr) / (pj - pr)
    return L

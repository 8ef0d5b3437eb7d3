"""The path dynamics reduced to numbers, for the optimiser.

Along a fixed path every output of the inverse dynamics is affine in
``(d2p/dt2, (dp/dt)^2, cos gamma, sin gamma)``::

    Y(p) = A(p) ddp + B(p) dp^2 + Cc(p) cos(gamma) + Cs(p) sin(gamma)

for the torques, multipliers and wheel loads, and ``dalpha_i = D_i(p) dp``
for the wheel speeds (docs/conventions.md: ``beta(p)`` is fixed by the geometry, gravity
enters through ``g sin(gamma)`` in the plane and ``g cos(gamma)`` across it).
The coefficient functions depend on the path and the design only, so they are
computed once, outside the NLP, by the full model; inside the NLP each
interval carries them as a polynomial in ``s = (p - p_k) / (p_{k+1} - p_k)``
through Chebyshev points. The NLP then holds a few multiplications
per point instead of the geometry and the Lagrangian dynamics, and one build
serves every ``gamma``.

``PathModel.check`` measures what this costs: the largest difference from the
full model at points between the interpolation nodes.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .path_dynamics import PathDynamics

__all__ = ["check_nodes", "check_forward", "PathModel", "path_nodes", "AFFINE_OUTPUTS", "SPEED_OUTPUTS"]

AFFINE_OUTPUTS = ("M1", "M2", "lam1", "lam2", "N1", "N2", "ddalpha1", "ddalpha2", "N3", "F_long1",
                  "F_long2", "lam_perp")
SPEED_OUTPUTS = ("dalpha1", "dalpha2")
_TERMS = 4  # ddp, dp^2, cos(gamma), sin(gamma)


def path_nodes(breakpoints, intervals: int) -> np.ndarray:
    """``intervals + 1`` nodes in ``p`` with every segment joint among them,
    evenly spaced within each segment, the intervals shared out in proportion
    to the segments' extents (at least one each).

    The coefficient functions are analytic inside a segment but only
    continuous across a joint (the sine meets the lines with zero curvature,
    not zero curvature rate), so an interval must not straddle one.
    """
    breakpoints = np.asarray(breakpoints, dtype=float)
    extents = np.diff(breakpoints)
    n_seg = extents.size
    if intervals < n_seg:
        raise ValueError(f"intervals must be at least the number of path segments ({n_seg}), "
                         f"got {intervals}")
    share = extents / extents.sum() * intervals
    counts = np.maximum(1, np.floor(share).astype(int))
    while counts.sum() > intervals:  # the minimum of one each took too many
        counts[np.argmax(np.where(counts > 1, counts - share, -np.inf))] -= 1
    while counts.sum() < intervals:  # largest remainders first
        counts[np.argmax(share - counts)] += 1
    pieces = [np.linspace(a, b, n + 1)[:-1] for a, b, n in zip(breakpoints[:-1], breakpoints[1:], counts,
                                                               strict=True)]
    return np.r_[np.concatenate(pieces), breakpoints[-1]]


def check_forward(forward, intervals: int) -> np.ndarray:
    """The indices of the intervals flagged in ``forward`` (bool, one an interval; None: none)."""
    if forward is None:
        return np.empty(0, dtype=int)
    flags = np.asarray(forward)
    if flags.shape != (intervals,) or flags.dtype != bool:
        raise ValueError(f"forward must be {intervals} flags (bool), one an interval; got {flags.dtype} "
                         f"of shape {flags.shape}")
    return np.flatnonzero(flags)


def check_nodes(nodes, breakpoints) -> np.ndarray:
    """``nodes`` (N+1,) as a grid for the path with joints ``breakpoints``:
    strictly increasing, from the path's start to its end, every joint among
    them (an interval must not straddle a joint, see ``path_nodes``)."""
    nodes = np.asarray(nodes, dtype=float).ravel()
    breakpoints = np.asarray(breakpoints, dtype=float)
    if nodes.size < 3 or not np.all(np.isfinite(nodes)) or np.any(np.diff(nodes) <= 0):
        raise ValueError("nodes must be at least 3 finite, strictly increasing values of p")
    scale = max(1.0, float(abs(breakpoints[-1])))
    if abs(nodes[0] - breakpoints[0]) > 1e-12 * scale or abs(nodes[-1] - breakpoints[-1]) > 1e-12 * scale:
        raise ValueError(f"nodes must run from p = {breakpoints[0]:g} to p = {breakpoints[-1]:g}, "
                         f"got {nodes[0]:g} to {nodes[-1]:g}")
    missing = [b for b in breakpoints[1:-1] if np.min(np.abs(nodes - b)) > 1e-12 * scale]
    if missing:
        raise ValueError(f"nodes must include every path joint; missing p = {missing[0]:.6g}")
    nodes[0], nodes[-1] = breakpoints[0], breakpoints[-1]
    return nodes


class PathModel:
    """Per-interval polynomial coefficient functions of the path dynamics.

    Parameters
    ----------
    dynamics : PathDynamics
    p_nodes : array (N+1,)
        Interval boundaries in ``p``, increasing.
    outputs : sequence of str
        Which of ``AFFINE_OUTPUTS + SPEED_OUTPUTS`` the model carries.
    degree : int
        Degree of the polynomial in each interval.
    """

    def __init__(self, dynamics: PathDynamics, p_nodes, outputs, degree: int = 6):
        unknown = set(outputs) - set(AFFINE_OUTPUTS + SPEED_OUTPUTS)
        if unknown:
            raise ValueError(f"unknown path-model outputs {sorted(unknown)}")
        self.dynamics = dynamics
        self.p_nodes = np.asarray(p_nodes, dtype=float)
        self.N = self.p_nodes.size - 1
        self.degree = int(degree)
        self.outputs = tuple(outputs)
        self.widths = np.diff(self.p_nodes)
        # The inner nodes where the path's curvature jumps: the coefficients jump there too
        # (the heading's second derivative does), and the node's own values (``node_values``)
        # are the segment's after it; ``before_values`` are the segment's before it.
        scale = max(1.0, float(abs(self.p_nodes[-1])))
        jumps = [jump.p for jump in getattr(dynamics.tracking.path, "curvature_jumps", ())]
        self.jump_nodes = np.array([j for j in range(1, self.N)
                                    if any(abs(self.p_nodes[j] - p) <= 1e-12 * scale for p in jumps)],
                                   dtype=int)
        # Chebyshev points inside the interval, not at its ends: where the curvature
        # jumps at a joint the coefficients jump too, and a node belongs to one side.
        # (The nodes themselves use node_values, exact.)
        m = self.degree + 1
        self.s_points = (1 - np.cos(np.pi * (np.arange(m) + 0.5) / m)) / 2
        self._to_monomial = np.linalg.inv(np.vander(self.s_points, increasing=True))
        # Column layout of one output: A, B, Cc, Cs for affine outputs, D for speeds.
        self.columns = {}
        n = 0
        for name in self.outputs:
            width = 1 if name in SPEED_OUTPUTS else _TERMS
            self.columns[name] = slice(n, n + width)
            n += width
        self.n_columns = n

    @property
    def rows(self) -> int:
        """Rows of the coefficient matrix: one per column and power of ``s``."""
        return self.n_columns * (self.degree + 1)

    # ------------------------------------------------------------ numbers
    def node_values(self, params: np.ndarray) -> np.ndarray:
        """The coefficient functions at the nodes, exactly: ``(n_columns, N+1)``."""
        return self.basis(self.p_nodes, params).T

    def before_values(self, params: np.ndarray) -> np.ndarray:
        """The coefficient functions at ``jump_nodes`` on the segment before each, exactly
        (at the largest float below the joint: the path takes a joint's own p as the
        segment after it): ``(n_columns, len(jump_nodes))``."""
        return self.basis(np.nextafter(self.p_nodes[self.jump_nodes], -np.inf), params).T

    def polynomials(self, params: np.ndarray) -> np.ndarray:
        """Monomial coefficients in ``s`` of every interval: ``(rows, N)``."""
        m = self.degree + 1
        p = (self.p_nodes[:-1, None] + self.widths[:, None] * self.s_points[None, :]).ravel()
        values = self.basis(p, params).reshape(self.N, m, self.n_columns)  # [k, point, column]
        mono = np.einsum("ij,kjc->kci", self._to_monomial, values)  # [k, column, power]
        return mono.reshape(self.N, self.rows).T

    def basis(self, p, params: np.ndarray) -> np.ndarray:
        """The coefficient functions at ``p`` from the full model: ``(len(p), n_columns)``."""
        p = np.asarray(p, dtype=float)
        zero, one = np.zeros_like(p), np.ones_like(p)
        ev = self.dynamics.evaluate
        # The coefficients of cos(gamma) and sin(gamma): the route's own grades come in later.
        at_rest = ev(p, zero, zero, 0.0, params, route_grades=False)
        known = {"beta": at_rest["beta"], "psi": at_rest["psi"], "route_grades": False}
        accel = ev(p, zero, one, 0.0, params, **known)
        speed = ev(p, one, zero, 0.0, params, **known)
        upright = ev(p, zero, zero, math.pi / 2, params, **known)
        cols = np.empty((p.size, self.n_columns))
        for name, sl in self.columns.items():
            if name in SPEED_OUTPUTS:
                cols[:, sl] = speed[name][:, None]
                continue
            Cc = at_rest[name]
            cols[:, sl] = np.column_stack([accel[name] - Cc, speed[name] - Cc, Cc,
                                           upright[name] - math.cos(math.pi / 2) * Cc])
        return cols

    # ------------------------------------------------------------ evaluation (MX or numbers)
    def at_nodes(self, values, nodes, dp, ddp, gamma) -> dict:
        """The outputs at the nodes ``nodes`` (int array), with speed ``dp`` and
        acceleration ``ddp`` there (rows ``1 x M``), from ``node_values``."""
        nodes = np.asarray(nodes, dtype=int)
        V = values[:, nodes.tolist()] if _symbolic(values) else np.asarray(values)[:, nodes]
        return self._combine(lambda c: V[c, :], dp, ddp, gamma)

    def inside(self, polynomials, interval, p, dp, ddp, gamma) -> dict:
        """The outputs at points of intervals ``interval`` (int array) with path
        parameter ``p``, speed ``dp`` and acceleration ``ddp`` (rows ``1 x M``),
        from ``polynomials``: CasADi expressions when any input is one."""
        interval = np.asarray(interval, dtype=int)
        s = (p - self.p_nodes[interval][None, :]) / self.widths[interval][None, :]
        C = polynomials[:, interval.tolist()] if _symbolic(polynomials) \
            else np.asarray(polynomials)[:, interval]
        m = self.degree + 1

        def column(c):  # Horner in s
            value = C[(c + 1) * m - 1, :]
            for power in range(m - 2, -1, -1):
                value = value * s + C[c * m + power, :]
            return value

        return self._combine(column, dp, ddp, gamma)

    def _combine(self, column, dp, ddp, gamma) -> dict:
        lib = ca if any(_symbolic(x) for x in (dp, ddp, gamma)) else np
        cg, sg = lib.cos(gamma), lib.sin(gamma)
        out = {}
        for name, sl in self.columns.items():
            c0 = sl.start
            if name in SPEED_OUTPUTS:
                out[name] = column(c0) * dp
            else:
                out[name] = (column(c0) * ddp + column(c0 + 1) * dp**2 + column(c0 + 2) * cg
                             + column(c0 + 3) * sg)
        return out

    def check(self, params: np.ndarray, coefficients: np.ndarray | None = None) -> float:
        """Largest relative difference of the interpolated coefficient functions
        from the full model, halfway between the interpolation points."""
        coefficients = self.polynomials(params) if coefficients is None else coefficients
        mid = (self.s_points[:-1] + self.s_points[1:]) / 2
        k = np.repeat(np.arange(self.N), mid.size)
        s = np.tile(mid, self.N)
        p = self.p_nodes[k] + s * self.widths[k]
        exact = self.basis(p, params)
        m = self.degree + 1
        C = coefficients[:, k]
        approx = np.empty_like(exact)
        for c in range(self.n_columns):
            approx[:, c] = np.polynomial.polynomial.polyval(s, C[c * m:(c + 1) * m, :], tensor=False)
        # Relative to the size of each output, not of each column (some are ~0).
        scale = np.empty(self.n_columns)
        for sl in self.columns.values():
            scale[sl] = max(np.max(np.abs(exact[:, sl])), 1e-12)
        return float(np.max(np.abs(approx - exact) / scale))


def _symbolic(x) -> bool:
    return isinstance(x, (ca.MX, ca.SX))

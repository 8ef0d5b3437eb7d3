"""Following a path with the tracked point H: the geometry of the motion.

With ``H = A + d*e(beta)`` on the path ``P(p)`` (MODEL.md), the heading obeys
``dbeta/dp = P'(p).e(beta + pi/2) / d`` and ``v_A = c(p, beta) dp/dt`` with
``c = P'(p).e(beta)``. The bracket angle and the wheel angles are also
functions of ``p`` only (eqs. 4-6, 9-10 are linear in ``dbeta`` and ``v_A``,
both proportional to ``dp/dt``). So the whole configuration along the path is
fixed by the geometry; the time law ``p(t)`` only sets the rates.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..model.layout import Layout
from ..model.params import RobotParams
from ..model.robot import model_functions
from ..model.symbols import e, e_perp
from .geometry import Path

__all__ = ["PathTracking", "GeometryProfile"]


@dataclass(frozen=True)
class GeometryProfile:
    """Configuration along the path on a grid of ``p`` (arrays of shape (n,)).

    ``beta, psi`` (rad), wheel angles ``alpha1..3`` (rad) and the distance
    ``s_A`` travelled by A (m), each as a function of ``p``; ``c = v_A/(dp/dt)``
    and ``dbeta_dp`` (rad per unit of p).
    """

    p: np.ndarray
    beta: np.ndarray
    psi: np.ndarray
    alpha1: np.ndarray
    alpha2: np.ndarray
    alpha3: np.ndarray
    s_A: np.ndarray
    c: np.ndarray
    dbeta_dp: np.ndarray


class PathTracking:
    """A robot whose point ``H`` (a distance ``d`` ahead of A) follows ``path``.

    Parameters
    ----------
    path : Path
    params : RobotParams
    layout : Layout or str
    track_offset : float, optional
        ``d`` (m), default ``params.l5``; must be positive (MODEL.md).
    """

    def __init__(self, path: Path, params: RobotParams, layout: Layout | str,
                 track_offset: float | None = None):
        d = params.l5 if track_offset is None else track_offset
        if not (isinstance(d, (int, float)) and np.isfinite(d) and d > 0):
            raise ValueError(f"track offset d must be positive (H ahead of A), got {d!r}")
        self.path, self.params, self.layout = path, params, Layout.parse(layout)
        self.d = float(d)

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        """``geometry(p, beta, psi) -> (dbeta_dp, c, dpsi_dp, dalpha1_dp, dalpha2_dp, dalpha3_dp,
        ddbeta_dp2, dc_dp)``, the derivatives along the path (``dc_dp`` and
        ``ddbeta_dp2`` total, along the solution), with the robot's parameters fixed."""
        p, beta, psi = ca.SX.sym("p"), ca.SX.sym("beta"), ca.SX.sym("psi")
        P = self.path.position(p)
        dP = ca.jacobian(P, p)
        dbeta_dp = ca.dot(dP, e_perp(beta)) / self.d
        c = ca.dot(dP, e(beta))
        rates = model_functions(self.layout)["rates"]
        dpsi_dp, da1, da2, da3, _ = rates(beta, dbeta_dp, c, psi, self.params.vector())

        def along(expr):  # total derivative w.r.t. p along beta(p)
            return ca.jacobian(expr, p) + ca.jacobian(expr, beta) * dbeta_dp

        f = ca.Function("geometry", [p, beta, psi],
                        [dbeta_dp, c, dpsi_dp, da1, da2, da3, along(dbeta_dp), along(c)],
                        ["p", "beta", "psi"],
                        ["dbeta_dp", "c", "dpsi_dp", "dalpha1_dp", "dalpha2_dp", "dalpha3_dp",
                         "ddbeta_dp2", "dc_dp"])
        return {"geometry": f}

    @property
    def initial_heading(self) -> float:
        """The path heading at the start: the robot starts aligned, ``psi = 0``."""
        return float(self.path.sample(0.0)["theta"][0])

    def geometry(self, n: int = 4001, tol: float = 1e-12, margin: float = 0.0) -> GeometryProfile:
        """Integrate the configuration over ``p`` on ``n`` uniform points.

        ``margin`` > 0 extends the grid by that much of ``p`` beyond both ends
        (the first and last segments continued), so that splines of the
        result stay valid at small excursions outside ``[0, p_end]``.
        """
        if n < 2:
            raise ValueError(f"n must be at least 2, got {n}")
        if margin > 0:
            return self._extended_geometry(n, tol, margin)
        grid = np.linspace(0.0, self.path.p_end, n)
        return GeometryProfile(*self._integrate(grid, tol))

    def _integrate(self, grid: np.ndarray, tol: float) -> tuple[np.ndarray, ...]:
        """(p, beta, psi, alpha1, alpha2, alpha3, s_A, c, dbeta_dp) on ``grid``
        (monotone, starting at 0, either direction)."""
        g = self.functions["geometry"]
        u = ca.SX.sym("u")  # u = direction * p, so that the integrator runs forward
        x = ca.SX.sym("x", 6)  # beta, psi, alpha1, alpha2, alpha3, s_A
        direction = 1.0 if grid[-1] >= grid[0] else -1.0
        dbeta, c, dpsi, da1, da2, da3, _, _ = g(direction * u, x[0], x[1])
        ode = direction * ca.vertcat(dbeta, dpsi, da1, da2, da3, c)
        integrator = ca.integrator("geometry", "cvodes", {"t": u, "x": x, "ode": ode}, 0.0,
                                   direction * grid[1:],
                                   {"abstol": tol, "reltol": tol, "max_num_steps": 100000})
        x0 = np.array([self.initial_heading, 0, 0, 0, 0, 0])
        xs = np.hstack([x0[:, None], np.asarray(integrator(x0=x0)["xf"])])
        out = g.map(grid.size)(grid[None], xs[0][None], xs[1][None])
        c_vals, dbeta_vals = np.asarray(out[1]).ravel(), np.asarray(out[0]).ravel()
        if np.min(c_vals) <= 0:
            k = int(np.argmin(c_vals))
            raise ValueError(
                f"the heading turns more than 90 deg from the path direction at p = {grid[k]:.4g}: "
                f"the tracked point is too far ahead (d = {self.d:g} m) for this path's curvature")
        return (grid, *xs, c_vals, dbeta_vals)

    def _extended_geometry(self, n: int, tol: float, margin: float) -> GeometryProfile:
        # Beyond p_end: integrate on. Before 0: run the same ODE backwards in p
        # (a short stretch, on the first segment continued).
        h = self.path.p_end / (n - 1)
        k = max(1, int(np.ceil(margin / h)))
        ahead = self._integrate(np.linspace(0.0, self.path.p_end + k * h, n + k), tol)
        behind = self._integrate(np.linspace(0.0, -k * h, k + 1), tol)
        fields_ = [np.concatenate([b[:0:-1], a]) for b, a in zip(behind, ahead, strict=True)]
        return GeometryProfile(*fields_)

"""Following a path with the tracked point H: the geometry of the motion.

With ``H = A + d*e(beta)`` on the path ``P(p)`` (docs/conventions.md), the heading obeys
``dbeta/dp = P'(p).e(beta + pi/2) / d`` and ``v_A = c(p, beta) dp/dt`` with
``c = P'(p).e(beta)``. The bracket angle and the wheel angles are also
functions of ``p`` only (eqs. 4-6, 9-10 are linear in ``dbeta`` and ``v_A``,
both proportional to ``dp/dt``). So the whole configuration along the path is
fixed by the geometry; the time law ``p(t)`` only sets the rates.

``check_trackable`` asks, before any solving, whether the axle keeps moving
forward: ``v_A = |P'| cos(phi) dp/dt`` with ``phi`` the angle from the path
tangent at H to the heading, so ``|phi|`` must stay below 90 deg everywhere.
``phi`` obeys ``dphi/du = kappa - sin(phi)/d`` along the arc length ``u``:
on an arc of radius ``R < d`` it grows without bound, so a tight arc is
refused only when it lasts long enough (the paper's sine crests, 0.152 m
against d = 0.27 m, reach 58 deg).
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

__all__ = ["PathTracking", "GeometryProfile", "Trackability", "NotTrackableError", "check_trackable",
           "heading_along", "RouteProfile", "route_profile"]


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
        ``d`` (m), default ``params.l5``; must be positive (docs/conventions.md).
    heading0 : float, optional
        Heading at ``p = 0`` (rad); default the path heading there (the robot
        starts aligned). A leg cut from a longer route starts with the heading
        the previous leg ended with.
    """

    def __init__(self, path: Path, params: RobotParams, layout: Layout | str,
                 track_offset: float | None = None, heading0: float | None = None):
        d = params.l5 if track_offset is None else track_offset
        if not (isinstance(d, (int, float)) and np.isfinite(d) and d > 0):
            raise ValueError(f"track offset d must be positive (H ahead of A), got {d!r}")
        if heading0 is not None and not (isinstance(heading0, (int, float)) and np.isfinite(heading0)):
            raise ValueError(f"heading0 must be a finite angle (rad), got {heading0!r}")
        self.path, self.params, self.layout = path, params, Layout.parse(layout)
        self.d = float(d)
        self.heading0 = None if heading0 is None else float(heading0)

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
        """The heading at the start (rad): ``heading0``, by default the path
        heading (the robot starts aligned); ``psi = 0``."""
        if self.heading0 is not None:
            return self.heading0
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
        # A bounded step (see heading_along): a line's right-hand side is
        # constant, and an unbounded step could leap over a turn.
        max_step = min(0.25 * self.d, 0.25 * float(np.min(np.diff(self.path.breakpoints))))
        integrator = ca.integrator("geometry", "cvodes", {"t": u, "x": x, "ode": ode}, 0.0,
                                   direction * grid[1:],
                                   {"abstol": tol, "reltol": tol, "max_num_steps": 1000000,
                                    "max_step_size": max_step})
        x0 = np.array([self.initial_heading, 0, 0, 0, 0, 0])
        xs = np.hstack([x0[:, None], np.asarray(integrator(x0=x0)["xf"])])
        out = g.map(grid.size)(grid[None], xs[0][None], xs[1][None])
        c_vals, dbeta_vals = np.asarray(out[1]).ravel(), np.asarray(out[0]).ravel()
        if np.min(c_vals) <= 0:
            k = int(np.argmin(c_vals))
            x, y = self.path.sample(grid[k])["P"][0]
            raise ValueError(
                f"the heading turns more than 90 deg from the path direction at p = {grid[k]:.4g} "
                f"(x = {x:.4g} m, y = {y:.4g} m): the tracked point is too far ahead "
                f"(d = {self.d:g} m) for this path's curvature")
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


@dataclass(frozen=True)
class Trackability:
    """The largest angle between the heading and the path tangent at H.

    ``angle_deg`` (deg, unsigned) at parameter ``p`` and point ``x, y`` (m) of H;
    ``d`` (m) the track offset and ``limit_deg`` the bound it was checked against.
    """

    angle_deg: float
    p: float
    x: float
    y: float
    d: float
    limit_deg: float

    def as_dict(self) -> dict:
        return {"max_angle_deg": self.angle_deg, "p": self.p, "x": self.x, "y": self.y,
                "d": self.d, "limit_deg": self.limit_deg}


class NotTrackableError(ValueError):
    """A path the axle cannot follow forward: ``p``, ``x, y`` (m) of H and the angle (deg)."""

    def __init__(self, message: str, p: float, x: float, y: float, angle_deg: float):
        super().__init__(message)
        self.p, self.x, self.y, self.angle_deg = p, x, y, angle_deg


def heading_along(path: Path, d: float, p, beta0: float | None = None, tol: float = 1e-10) -> np.ndarray:
    """The heading ``beta(p)`` (rad) of a robot whose H, a distance ``d`` (m)
    ahead of A, follows ``path``, on the increasing grid ``p`` (n,) from 0.

    ``dbeta/dp = P'(p).e(beta + pi/2) / d`` (docs/conventions.md), from
    ``beta0`` (default: the path heading at the start, the robot aligned).
    """
    if not (isinstance(d, (int, float)) and np.isfinite(d) and d > 0):
        raise ValueError(f"track offset d must be positive (H ahead of A), got {d!r}")
    p = np.asarray(p, dtype=float)
    if p.ndim != 1 or p.size < 2 or p[0] != 0.0 or np.any(np.diff(p) <= 0):
        raise ValueError("p must be an increasing grid from 0 with at least two points")
    u, beta = ca.SX.sym("p"), ca.SX.sym("beta")
    dP = ca.jacobian(path.position(u), u)
    ode = ca.dot(dP, e_perp(beta)) / d
    # A bounded step: on a line the right-hand side is exactly zero, and an
    # unbounded step would leap over a whole turn between two straights.
    max_step = min(0.25 * d, 0.25 * float(np.min(np.diff(path.breakpoints))))
    integrator = ca.integrator("heading", "cvodes", {"t": u, "x": beta, "ode": ode}, 0.0, p[1:],
                               {"abstol": tol, "reltol": tol, "max_num_steps": 1000000,
                                "max_step_size": max_step})
    b0 = float(path.sample(0.0)["theta"][0]) if beta0 is None else float(beta0)
    return np.concatenate([[b0], np.asarray(integrator(x0=b0)["xf"]).ravel()])


def check_trackable(path: Path, d: float, margin_deg: float = 10.0, step: float = 2e-3,
                    beta0: float | None = None) -> Trackability:
    """Refuse a path on which the axle would stop or reverse, before any solving.

    Parameters
    ----------
    path : Path
        The path of H (a ``Route`` too).
    d : float
        Track offset ``AH`` (m), positive.
    margin_deg : float
        The angle between heading and path tangent must stay below
        ``90 - margin_deg`` deg (``v_A`` proportional to its cosine).
    step : float
        Grid spacing in ``p`` of the check (the integration itself is adaptive).
    beta0 : float, optional
        Heading at the start (rad); default the path heading.

    Returns
    -------
    Trackability
        The largest angle and where it occurs.

    Raises
    ------
    NotTrackableError
        (a ValueError) at the first place where the angle passes the limit,
        with ``p``, ``x, y`` of H (m) and the angle (deg), as attributes too.
    """
    if not (isinstance(margin_deg, (int, float)) and 0 <= margin_deg < 90):
        raise ValueError(f"margin_deg must lie in [0, 90), got {margin_deg!r}")
    if not (isinstance(step, (int, float)) and step > 0):
        raise ValueError(f"step must be positive, got {step!r}")
    n = max(2001, int(np.ceil(path.p_end / step)) + 1)
    grid = np.unique(np.concatenate([np.linspace(0.0, path.p_end, n), path.breakpoints]))
    beta = heading_along(path, d, grid, beta0)
    geo = path.sample(grid)
    phi = np.degrees(np.abs(np.remainder(geo["theta"] - beta + np.pi, 2 * np.pi) - np.pi))
    limit = 90.0 - margin_deg
    bad = np.flatnonzero(phi >= limit)
    k = int(bad[0]) if bad.size else int(np.argmax(phi))
    x, y = geo["P"][k]
    if bad.size:
        raise NotTrackableError(
            f"path not trackable with d = {d:g} m: the heading is {phi[k]:.1f} deg off the path tangent "
            f"(limit {limit:g} deg) at p = {grid[k]:.4g}, x = {x:.4g} m, y = {y:.4g} m; "
            "the axle would stop there (a tighter or longer turn than H so far ahead can follow)",
            float(grid[k]), float(x), float(y), float(phi[k]))
    return Trackability(float(phi[k]), float(grid[k]), float(x), float(y), float(d), limit)


@dataclass(frozen=True)
class RouteProfile:
    """What a route figure draws, on a grid of ``p`` (arrays of shape (n,)).

    ``s`` arc length of H (m); ``H`` and ``A`` (n, 2) points (m), ``A = H - d e(beta)``;
    ``beta`` heading (rad); ``kappa`` path curvature at H (1/m); ``joints`` the
    arc length of H at the path's joints (m), shape (n_segments + 1,); ``d`` (m).
    """

    p: np.ndarray
    s: np.ndarray
    H: np.ndarray
    A: np.ndarray
    beta: np.ndarray
    kappa: np.ndarray
    joints: np.ndarray
    d: float


def route_profile(path: Path, d: float, n: int = 2001) -> RouteProfile:
    """The paths of H and A, the heading and the curvature along ``path`` (``n`` >= 2 points)."""
    if not (isinstance(n, int) and n >= 2):
        raise ValueError(f"n must be an integer >= 2, got {n!r}")
    p = np.unique(np.concatenate([np.linspace(0.0, path.p_end, n), path.breakpoints]))
    beta = heading_along(path, d, p)
    geo = path.sample(p)
    speed = np.linalg.norm(geo["dP"], axis=1)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(p))])
    A = geo["P"] - d * np.column_stack([np.cos(beta), np.sin(beta)])
    return RouteProfile(p, s, geo["P"], A, beta, geo["kappa"], np.interp(path.breakpoints, p, s), float(d))

"""The route figure: where H and the axle A go, the robot along the way, the curvature.

A ``matplotlib.figure.Figure`` on the Agg canvas (no pyplot), like
``plots/paper.py``. Top: the path of H and the path of A (``A = H - d
e(beta)``, from ``path.tracking.route_profile``) with the robot drawn at
intervals of H's arc length: the drive axle with its two wheels, the chassis
from the axle to the bracket joint D (behind A dragging, ahead propelling) and
the arm from A to H; equal aspect. Bottom: the curvature of the path of H
against its arc length, with the joints of the segments.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from ..model.layout import Layout
from ..model.params import RobotParams
from ..path.tracking import RouteProfile

__all__ = ["route_figure"]


def _box(centre: np.ndarray, ahead: np.ndarray, left: np.ndarray, back: float, front: float,
         half_width: float) -> np.ndarray:
    """Corners (4, 2) of a rectangle along ``ahead`` from ``-back`` to ``front`` (m)."""
    return np.array([centre - back * ahead - half_width * left, centre + front * ahead - half_width * left,
                     centre + front * ahead + half_width * left, centre - back * ahead + half_width * left])


def _draw_robot(ax, A: np.ndarray, H: np.ndarray, beta: float, params: RobotParams, layout: Layout) -> None:
    ahead, left = np.array([np.cos(beta), np.sin(beta)]), np.array([-np.sin(beta), np.cos(beta)])
    chassis = (params.l, 0.0) if layout is Layout.DRAGGING else (0.0, params.l)  # (back, front) of A
    ax.add_patch(Polygon(_box(A, ahead, left, *chassis, 0.75 * params.l1), closed=True,
                         facecolor="0.85", edgecolor="0.35", lw=0.7, zorder=2))
    for side in (-1.0, 1.0):
        ax.add_patch(Polygon(_box(A + side * params.l1 * left, ahead, left, params.r, params.r, 0.015),
                             closed=True, facecolor="0.2", edgecolor="0.2", lw=0.5, zorder=3))
    axle = np.array([A - params.l1 * left, A + params.l1 * left])
    ax.plot(axle[:, 0], axle[:, 1], color="0.2", lw=1.2, zorder=3)
    ax.plot([A[0], H[0]], [A[1], H[1]], color="C3", lw=0.8, zorder=4)
    ax.plot(*H, "o", color="C3", ms=2.5, zorder=4)


def route_figure(profile: RouteProfile, params: RobotParams | None = None,
                 layout: Layout | str = Layout.DRAGGING, spacing: float = 0.5,
                 title: str | None = None) -> Figure:
    """The route figure of ``profile``.

    Parameters
    ----------
    profile : RouteProfile
        From ``path.tracking.route_profile(path, d)``.
    params : RobotParams, optional
        For the robot's outline (``l, l1, r``, m); default the paper's robot.
    layout : Layout or str
        Where the chassis lies: behind the axle (dragging) or ahead (propelling).
    spacing : float
        Arc length of H between drawings of the robot (m), positive.
    title : str, optional
    """
    if not spacing > 0:
        raise ValueError(f"spacing must be positive (m), got {spacing!r}")
    params, layout = params or RobotParams.paper(), Layout.parse(layout)
    fig = Figure(figsize=(8.0, 8.6))
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 1, height_ratios=(3.0, 1.0), left=0.1, right=0.97, bottom=0.07,
                            top=0.93, hspace=0.28)
    ax, ax_k = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
    ax.plot(profile.H[:, 0], profile.H[:, 1], color="C0", lw=1.4, label="H (tracked point)", zorder=5)
    ax.plot(profile.A[:, 0], profile.A[:, 1], color="C1", lw=1.0, ls="--", label="A (axle midpoint)",
            zorder=5)
    joints = np.searchsorted(profile.s, profile.joints).clip(0, profile.s.size - 1)
    ax.plot(profile.H[joints, 0], profile.H[joints, 1], "|", color="k", ms=8, mew=1.0, zorder=6,
            label="segment joints")
    for s_k in np.arange(0.0, profile.s[-1] + 1e-9, spacing):
        k = int(np.searchsorted(profile.s, s_k).clip(0, profile.s.size - 1))
        _draw_robot(ax, profile.A[k], profile.H[k], float(profile.beta[k]), params, layout)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m, up the slope)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or f"route: {profile.s[-1]:.3g} m, d = {profile.d:g} m, {layout.value}", fontsize=10)
    ax_k.plot(profile.s, profile.kappa, color="C0", lw=1.2)
    for s_j in profile.joints[1:-1]:
        ax_k.axvline(s_j, color="0.6", lw=0.8, ls=":")
    ax_k.axhline(0.0, color="0.5", lw=0.6)
    ax_k.set_xlabel("arc length of H (m)")
    ax_k.set_ylabel("curvature (1/m)")
    for a in (ax, ax_k):
        a.grid(True, lw=0.4, alpha=0.6)
    return fig

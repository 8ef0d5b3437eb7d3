"""Figures of optimal velocity profiles against the paper's profile.

Built as ``matplotlib.figure.Figure`` objects on the Agg canvas (no pyplot,
no global state), like ``plots.paper``. The abscissa is time in the left
column and the path parameter ``p`` (the x of H, shifted to start at 0) in
the right one: an optimal profile and the paper's have
different durations (a minimum-time run lasts a quarter of the paper's) and
may dwell where the paper's does not, but they pass the same crests at the
same ``p``.
"""

from __future__ import annotations

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..model.layout import Layout
from ..ocp import OptimalProfile
from ..paper.case import CaseResult
from ..path.grade_label import grade_label
from .paper import case_name

__all__ = ["optimal_figure", "optimal_figure_name"]


def optimal_figure_name(layout: Layout | str, gamma: float, grades=None) -> str:
    """``optimal_dragging_gamma_7.5deg.png`` (``optimal_dragging_route-grades.png`` on a route's
    own ``grades``, ``path.grade_label``)."""
    return f"optimal_{case_name(layout, gamma, grades)}.png"


def optimal_figure(profile: OptimalProfile, paper: CaseResult | None = None,
                   title: str | None = None) -> Figure:
    """Speed of A ``v_A`` [m/s] and driving torques ``M1, M2`` [N m], over time and over ``p``.

    Parameters
    ----------
    profile : OptimalProfile
        A successful solve (its histories on the solution grid).
    paper : CaseResult, optional
        The paper's profile on the same path, layout and inclination, drawn dashed.
    title : str, optional
        Figure title; by default the objective, scheme, grid and inclination (the route's
        grades where ``paper``'s route grades every segment).
    """
    if not profile.success:
        raise ValueError(f"no optimal profile to plot: {profile.message}")
    h = profile.histories
    fig = Figure(figsize=(11.0, 6.8))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.09, top=0.89, hspace=0.32, wspace=0.18)
    axes = fig.subplots(2, 2, sharex="col")
    limit = profile.limits.get("torque_limit")
    paper_label = None if paper is None else f"paper (T = {paper.duration:.4g} s)"
    for col, (x, x_paper, xlabel) in enumerate((
            ("t", "t", "t [s]"), ("p", "p", "path parameter p of H [m]"))):
        a, b = axes[0, col], axes[1, col]
        a.plot(h[x], h["v_A"], color="tab:blue", label=f"optimal (T = {profile.duration:.4g} s)")
        b.plot(h[x], h["M1"], color="tab:blue", label="$M_1$ optimal")
        b.plot(h[x], h["M2"], color="tab:red", label="$M_2$ optimal")
        if paper is not None:
            tr, dy = paper.trajectory, paper.dynamics
            xp = getattr(tr, x_paper)
            a.plot(xp, tr.v_A, color="0.35", ls="--", lw=1.0, label=paper_label)
            b.plot(xp, dy.M1, color="tab:blue", ls="--", lw=1.0, alpha=0.7, label="$M_1$ paper")
            b.plot(xp, dy.M2, color="tab:red", ls="--", lw=1.0, alpha=0.7, label="$M_2$ paper")
        if limit is not None:
            for sign in (1, -1):
                b.axhline(sign * limit, color="0.5", lw=0.8, ls=":")
        b.set_xlabel(xlabel)
        for ax in (a, b):
            ax.grid(True, lw=0.4, alpha=0.6)
    axes[0, 0].set_ylabel("speed of A, $v_A$ [m/s]")
    axes[1, 0].set_ylabel("driving torque [N m]")
    axes[0, 0].set_title("(a) speed of the axle midpoint A over time", fontsize=10)
    axes[0, 1].set_title("(b) ... over the path", fontsize=10)
    axes[1, 0].set_title("(c) driving torques over time", fontsize=10)
    axes[1, 1].set_title("(d) ... over the path", fontsize=10)
    axes[0, 1].legend(loc="upper right", fontsize=8)
    axes[1, 1].legend(loc="upper right", fontsize=7, ncol=2)
    if title is None:
        grades = None if paper is None else paper.route_grades
        title = (f"{profile.objective_name}, {profile.scheme}, N = {profile.intervals}, "
                 + grade_label(profile.gamma, grades, "gamma = {rad:.6g} rad ({deg:.4g} deg)"))
    fig.suptitle(title)
    return fig

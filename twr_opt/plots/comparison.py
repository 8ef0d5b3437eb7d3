"""Figures of the layout comparison and of the design studies.

As in ``plots.paper``: ``matplotlib.figure.Figure`` objects on the Agg
canvas, no pyplot. Each function plots data it is given and computes nothing
of its own: the samples and figures of merit come from ``studies.comparison``
and ``studies.metrics``, the sweeps from ``studies.design_sweep``, the fronts
from ``studies.pareto``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..model.layout import Layout
from ..path.grade_label import grade_label, route_grades
from ..studies.comparison import PROFILES, Comparison
from .paper import LOAD_MODEL_LABELS, case_name

__all__ = ["PROFILE_COLOURS", "LAYOUT_COLOURS", "profiles_figure", "summary_figure", "pareto_figure",
           "sweep_figure", "speed_figure", "profiles_figure_name", "SUMMARY_QUANTITIES"]

PROFILE_COLOURS = {"paper": "0.35", "min-torque": "tab:green", "min-time": "tab:orange"}
LAYOUT_COLOURS = {Layout.DRAGGING: "tab:blue", Layout.PROPELLING: "tab:red"}
#: (key of ``Comparison.rows()``, label) of the panels of ``summary_figure``.
SUMMARY_QUANTITIES = (("duration", "T [s]"), ("peak_torque", "max |M_i| [N m]"),
                      ("rms_torque", "RMS torque [N m]"), ("effort", "int (M1²+M2²) dt [N² m² s]"),
                      ("energy", "energy [J]"), ("friction_needed", "friction needed, worst wheel [-]"))


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def profiles_figure_name(layout: Layout, gamma: float, grades=None) -> str:
    """``profiles_dragging_gamma_7.5deg.png`` (``profiles_dragging_route-grades.png`` on a route's
    own ``grades``, ``path.grade_label``)."""
    return f"profiles_{case_name(layout, gamma, grades)}.png"


def profiles_figure(comparison: Comparison, layout: Layout | str, gamma: float) -> Figure:
    """The three motions of one layout and inclination, against the position ``x_H`` of
    the tracked point (left) and against time (right, where the waits at rest show):
    (a) speed of A [m/s], (b) torques ``M1`` (solid) and ``M2`` (dashed) [N m],
    (c) the friction ``mu1`` (solid), ``mu2`` (dashed) each drive wheel needs,
    (d) the caster's load ``N3`` (solid) and the lesser drive-wheel load (dashed) [N].
    Invalid runs are not drawn: a note under the legend says which and why."""
    layout = Layout.parse(layout)
    s = comparison.settings
    fig = _figure(12.0, 10.0)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.06, top=0.87, hspace=0.32, wspace=0.16)
    axes = fig.subplots(4, 2, sharex="col")
    notes = []
    for profile in PROFILES:
        run = comparison.run(layout, gamma, profile)
        if not run.valid:
            notes.append(f"{profile}: INVALID, not drawn ({run.reasons[0][:110]})")
            continue
        smp, colour = run.samples, PROFILE_COLOURS[profile]
        label = f"{profile} (T = {run.figures.duration:.3g} s)"
        for col, x in enumerate((smp["x_H"], smp["t"])):
            a, b, c, d = axes[:, col]
            a.plot(x, smp["v_A"], color=colour, lw=1.1, label=label if col == 0 else None)
            b.plot(x, smp["M1"], color=colour, lw=1.0)
            b.plot(x, smp["M2"], color=colour, lw=1.0, ls="--")
            c.plot(x, np.where(smp["N1"] > 0, smp["mu1"], np.nan), color=colour, lw=1.0)
            c.plot(x, np.where(smp["N2"] > 0, smp["mu2"], np.nan), color=colour, lw=1.0, ls="--")
            d.plot(x, smp["N3"], color=colour, lw=1.0)
            d.plot(x, np.minimum(smp["N1"], smp["N2"]), color=colour, lw=1.0, ls="--")
    limit = PROFILE_COLOURS["min-time"]
    for col in range(2):
        a, b, c, d = axes[:, col]
        for sign in (-1, 1):
            b.axhline(sign * s.torque_limit, color=limit, lw=0.7, ls=":")
        c.axhline(s.friction, color=limit, lw=0.7, ls=":")
        d.axhline(s.lift_off, color=limit, lw=0.7, ls=":")
        c.set_ylim(bottom=0.0)
        for ax in axes[:, col]:
            ax.grid(True, lw=0.4, alpha=0.6)
    axes[0, 0].set_ylabel("$v_A$ [m/s]")
    axes[1, 0].set_ylabel("torque [N m]")
    axes[2, 0].set_ylabel("friction needed [-]")
    axes[3, 0].set_ylabel("normal load [N]")
    axes[3, 0].set_xlabel("$x_H$ [m] (position of the tracked point)")
    axes[3, 1].set_xlabel("t [s]")
    titles = ("(a) speed of the axle midpoint A",
              f"(b) driving torques $M_1$ (solid), $M_2$ (dashed); dotted: ±{s.torque_limit:g} N m",
              "(c) friction each drive wheel needs, $\\mu_1$ (solid), $\\mu_2$ (dashed); "
              f"dotted: {s.friction:g}",
              f"(d) caster load $N_3$ (solid), lesser wheel load (dashed); dotted: {s.lift_off:g} N")
    for row, title in enumerate(titles):
        for col, over in enumerate(("over position", "over time")):
            axes[row, col].set_title(f"{title}, {over}" if row == 0 else title, fontsize=9)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.945), ncol=3, fontsize=9,
               frameon=False)
    if notes:
        fig.text(0.5, 0.905, "\n".join(notes), ha="center", va="center", fontsize=8, color="tab:red")
    where = grade_label(gamma, route_grades(comparison.paper.path), "gamma = {deg:.4g} deg")
    fig.suptitle(f"{layout.value} system, {where}: the paper's motion and the "
                 f"optimal profiles ({LOAD_MODEL_LABELS[s.wheel_loads]})", fontsize=11)
    return fig


def summary_figure(rows: Sequence[dict], grades=None) -> Figure:
    """Bars of the figures of merit (``SUMMARY_QUANTITIES``) per layout and inclination,
    one bar per profile. ``rows`` as from ``Comparison.rows()`` (invalid runs left out: their
    bars stay empty); ``grades``: the route's own, where it grades every segment (``path.grade_label``)."""
    groups = []
    for row in rows:
        key = (row["layout"], row["gamma"])
        if key not in groups:
            groups.append(key)
    fig = _figure(11.0, 6.8)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.17, top=0.9, hspace=0.5, wspace=0.3)
    axes = fig.subplots(2, 3).ravel()
    width = 0.8 / len(PROFILES)
    x = np.arange(len(groups))
    for ax, (key, label) in zip(axes, SUMMARY_QUANTITIES, strict=True):
        for j, profile in enumerate(PROFILES):
            values = []
            for layout, gamma in groups:
                match = [r for r in rows if r["layout"] == layout and r["gamma"] == gamma
                         and r["profile"] == profile and r.get("valid", r["success"])]
                values.append(match[0][key] if match else np.nan)
            ax.bar(x + (j - 1) * width, values, width, color=PROFILE_COLOURS[profile], label=profile)
        ax.set_title(label, fontsize=10)
        ax.set_xticks(x, [f"{layout}\n{grade_label(g, grades, '{deg:.4g} deg', 'cell')}"
                          for layout, g in groups], fontsize=8)
        ax.grid(True, axis="y", lw=0.4, alpha=0.6)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(PROFILES), fontsize=9)
    fig.suptitle("Dragging vs propelling: the paper's motion, min-torque and min-time profiles")
    return fig


def speed_figure(comparison: Comparison, profile: str, gamma: float) -> Figure:
    """Speed of A [m/s] and torques [N m] against time, dragging against propelling, one profile."""
    fig = _figure(8.0, 5.6)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.1, top=0.9, hspace=0.3)
    a, b = fig.subplots(2, 1, sharex=True)
    for layout in comparison.settings.layouts:
        run = comparison.run(layout, gamma, profile)
        if not run.success:
            continue
        s, colour = run.samples, LAYOUT_COLOURS[layout]
        a.plot(s["t"], s["v_A"], color=colour, lw=1.1,
               label=f"{layout.value} (T = {run.figures.duration:.4g} s)")
        b.plot(s["t"], s["M1"], color=colour, lw=1.0, label=f"{layout.value}: $M_1$")
        b.plot(s["t"], s["M2"], color=colour, lw=1.0, ls="--", label=f"{layout.value}: $M_2$")
    a.set_ylabel("$v_A$ [m/s]")
    b.set_ylabel("driving torque [N m]")
    b.set_xlabel("t [s]")
    for ax in (a, b):
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.legend(loc="upper right", fontsize=8)
    where = grade_label(gamma, route_grades(comparison.paper.path), "gamma = {deg:.4g} deg")
    fig.suptitle(f"{profile} profile, {where}: dragging vs propelling")
    return fig


def pareto_figure(fronts: dict) -> Figure:
    """Time against effort (and against energy) of time-energy solves.

    ``fronts`` maps a label to a ``studies.pareto.ParetoFront``.
    """
    fig = _figure(11.0, 4.6)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.86, wspace=0.25)
    a, b = fig.subplots(1, 2)
    for (label, front), colour in zip(fronts.items(), ("tab:blue", "tab:red", "tab:green", "tab:purple"),
                                      strict=False):
        ok = front.success
        a.plot(front.duration[ok], front.effort[ok], "o-", color=colour, ms=4, label=label)
        b.plot(front.duration[ok], front.energy[ok], "o-", color=colour, ms=4, label=label)
        idx = np.flatnonzero(ok)
        for i in idx[[0, -1]] if idx.size else []:  # the ends of the range of weights
            a.annotate(f"w = {front.weights[i]:.3g}", (front.duration[i], front.effort[i]), fontsize=7,
                       textcoords="offset points", xytext=(4, 4))
    a.set_xlabel("T [s]")
    a.set_ylabel(r"$\int (M_1^2+M_2^2)\,dt$ [N² m² s]")
    a.set_title("(a) the trade-off the time-energy objective makes", fontsize=10)
    b.set_xlabel("T [s]")
    b.set_ylabel(r"$\int (M_1\dot\alpha_1+M_2\dot\alpha_2)\,dt$ [J]")
    b.set_title("(b) mechanical work of the drives", fontsize=10)
    for ax in (a, b):
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.legend(fontsize=8)
    fig.suptitle("Pareto front: minimum time against effort, T + w int (M1²+M2²) dt over w")
    return fig


def sweep_figure(sweep, quantity: str = "objective", label: str | None = None) -> Figure:
    """A quantity of a ``studies.design_sweep.DesignSweep`` against ``l2``, one line per layout
    (colour) and inclination (line style); failed points left out."""
    fig = _figure(8.0, 4.6)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.12, top=0.88)
    ax = fig.subplots()
    styles = ["-", "--", "-.", ":"]
    for layout in sweep.layouts:
        for k, gamma in enumerate(sweep.gammas):
            l2, values = sweep.curve(layout, gamma, quantity)
            ax.plot(l2, values, styles[k % len(styles)], marker="o", ms=4, color=LAYOUT_COLOURS[layout],
                    label=f"{layout.value}, gamma = {math.degrees(gamma):.4g} deg")
    ax.set_xlabel("$l_2$ [m] (A to the centre of mass S)")
    ax.set_ylabel(label or quantity)
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.legend(fontsize=8)
    fig.suptitle(f"{sweep.objective} over the centre-of-mass position and the slope")
    return fig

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
from ..studies.comparison import PROFILES, Comparison
from .paper import case_name

__all__ = ["PROFILE_COLOURS", "LAYOUT_COLOURS", "profiles_figure", "summary_figure", "pareto_figure",
           "sweep_figure", "speed_figure", "profiles_figure_name", "SUMMARY_QUANTITIES"]

PROFILE_COLOURS = {"paper": "0.35", "min-torque": "tab:green", "min-time": "tab:orange"}
LAYOUT_COLOURS = {Layout.DRAGGING: "tab:blue", Layout.PROPELLING: "tab:red"}
#: (key of ``Comparison.rows()``, label) of the panels of ``summary_figure``.
SUMMARY_QUANTITIES = (("duration", "T [s]"), ("peak_torque", "max |M_i| [N m]"),
                      ("rms_torque", "RMS torque [N m]"), ("effort", "int (M1²+M2²) dt [N² m² s]"),
                      ("energy", "energy [J]"), ("friction_needed", "max |λ|/(N1+N2)"))


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def profiles_figure_name(layout: Layout, gamma: float) -> str:
    """``profiles_dragging_gamma_7.5deg.png``."""
    return f"profiles_{case_name(layout, gamma)}.png"


def profiles_figure(comparison: Comparison, layout: Layout | str, gamma: float) -> Figure:
    """The three motions of one layout and inclination against the position of H:
    (a) speed of A [m/s], (b) torques ``M1`` (solid) and ``M2`` (dashed) [N m],
    (c) ``|lambda|/(N1 + N2)``, the friction coefficient needed."""
    layout = Layout.parse(layout)
    fig = _figure(8.0, 8.4)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.07, top=0.92, hspace=0.28)
    a, b, c = fig.subplots(3, 1, sharex=True)
    limit = comparison.settings.torque_limit
    for profile in PROFILES:
        run = comparison.run(layout, gamma, profile)
        if not run.success:
            continue
        s, colour = run.samples, PROFILE_COLOURS[profile]
        label = f"{profile} (T = {run.figures.duration:.3g} s)"
        a.plot(s["x_H"], s["v_A"], color=colour, lw=1.1, label=label)
        b.plot(s["x_H"], s["M1"], color=colour, lw=1.0, label=f"{profile}: $M_1$")
        b.plot(s["x_H"], s["M2"], color=colour, lw=1.0, ls="--", label=f"{profile}: $M_2$")
        with np.errstate(divide="ignore", invalid="ignore"):
            c.plot(s["x_H"], np.hypot(s["lam1"], s["lam2"]) / (s["N1"] + s["N2"]), color=colour, lw=1.0,
                   label=profile)
    for sign in (-1, 1):
        b.axhline(sign * limit, color=PROFILE_COLOURS["min-time"], lw=0.7, ls=":")
    a.set_ylabel("$v_A$ [m/s]")
    b.set_ylabel("driving torque [N m]")
    c.set_ylabel(r"$|\lambda|/(N_1+N_2)$")
    c.set_xlabel("$x_H$ [m] (position of the tracked point)")
    a.set_title("(a) speed of the axle midpoint A", fontsize=10)
    b.set_title(f"(b) driving torques (dotted: the min-time limit ±{limit:g} N m)", fontsize=10)
    c.set_title("(c) friction coefficient the no-slip assumption needs", fontsize=10)
    for ax in (a, b, c):
        ax.grid(True, lw=0.4, alpha=0.6)
    a.legend(loc="upper right", fontsize=8)
    b.legend(loc="upper right", fontsize=7, ncol=3)
    fig.suptitle(f"{layout.value} system, gamma = {math.degrees(gamma):.4g} deg: "
                 "the paper's motion and the optimal profiles")
    return fig


def summary_figure(rows: Sequence[dict]) -> Figure:
    """Bars of the figures of merit (``SUMMARY_QUANTITIES``) per layout and inclination,
    one bar per profile. ``rows`` as from ``Comparison.rows()`` (failed runs left out)."""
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
                         and r["profile"] == profile and r["success"]]
                values.append(match[0][key] if match else np.nan)
            ax.bar(x + (j - 1) * width, values, width, color=PROFILE_COLOURS[profile], label=profile)
        ax.set_title(label, fontsize=10)
        ax.set_xticks(x, [f"{layout}\n{math.degrees(g):.4g} deg" for layout, g in groups], fontsize=8)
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
    fig.suptitle(f"{profile} profile, gamma = {math.degrees(gamma):.4g} deg: dragging vs propelling")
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

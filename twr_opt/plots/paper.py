"""Figures of the paper's case, grouped as Noga's Figs. 8-15.

Figures are built as ``matplotlib.figure.Figure`` objects (no pyplot, no
global state) and saved through the Agg canvas, so nothing here needs a
display. Per layout: the wheels (rates and angles of wheels 1-3, cf. Figs.
8/10) and the chassis and bracket (``beta, psi`` and their rates, cf. Figs.
9/11); per layout and inclination: the torques (a) and multipliers (b),
cf. Figs. 12-15, and the wheel loads with the friction each drive wheel
needs; and one overlay of dragging against propelling. Every dynamics figure
names its load model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path as FilePath

# The Agg canvas is attached to each figure explicitly: no pyplot, so importing
# this module never switches the backend of a user's session.
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..model.layout import Layout
from ..model.validity import FRICTION_CEILING
from ..paper.case import CaseResult
from ..path.grade_label import grade_label

__all__ = ["wheels_figure", "chassis_figure", "dynamics_figure", "loads_figure", "overlay_figure",
           "figure_set", "save_figure", "gamma_label", "case_name", "LOAD_MODEL_LABELS"]

#: The load model as a figure names it.
LOAD_MODEL_LABELS = {"paper": "paper's wheel loads, eqs. (18)/(24)",
                     "dynamic": "wheel loads from the dynamics"}

_PAPER_KINEMATICS = {Layout.DRAGGING: (8, 9), Layout.PROPELLING: (10, 11)}
_PAPER_DYNAMICS = {(Layout.DRAGGING, math.pi / 24): 12, (Layout.DRAGGING, 0.0): 13,
                   (Layout.PROPELLING, math.pi / 24): 14, (Layout.PROPELLING, 0.0): 15}


def gamma_label(gamma: float) -> str:
    """``gamma`` for titles and file names: ``7.5deg``."""
    return f"{math.degrees(gamma):.6g}deg"


def case_name(layout: Layout | str, gamma: float, grades=None) -> str:
    """A layout at an inclination, as every file name of it begins: ``dragging_gamma_7.5deg``;
    on a route's own ``grades`` (``path.grade_label.route_grades``) ``dragging_route-grades``."""
    return f"{Layout.parse(layout).value}_{grade_label(gamma, grades, 'gamma_{deg:.6g}deg', 'file')}"


def _cf(number: int | None) -> str:
    return f" (cf. Noga Fig. {number})" if number else ""


def _new(rows: int) -> tuple[Figure, list]:
    # Fixed margins: a layout engine costs more than drawing the figure.
    fig = Figure(figsize=(8.0, 3.0 * rows + 0.6))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.09, top=0.86, hspace=0.3)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def _phases(ax, case: CaseResult) -> None:
    """Dotted lines at the end of take-off and the start of braking."""
    prof = case.profile
    for t in (prof.take_off, prof.take_off + prof.steady):
        ax.axvline(t, color="0.6", lw=0.8, ls=":")


def _finish(axes, case: CaseResult | None = None) -> None:
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.legend(loc="best", fontsize=8, framealpha=0.85)
        if case is not None:
            _phases(ax, case)
    axes[-1].set_xlabel("t [s]")


def wheels_figure(case: CaseResult) -> Figure:
    """(a) wheel rates ``dalpha1..3`` [rad/s], (b) wheel angles ``alpha1..3`` [rad]."""
    tr = case.trajectory
    fig, (a, b) = _new(2)
    for k in (1, 2, 3):
        a.plot(tr.t, getattr(tr, f"dalpha{k}"), label=rf"$\dot\alpha_{k}$")
        b.plot(tr.t, getattr(tr, f"alpha{k}"), label=rf"$\alpha_{k}$")
    a.set_ylabel("wheel rate [rad/s]")
    b.set_ylabel("wheel angle [rad]")
    a.set_title(f"(a) {case.layout.value}: angular velocities of wheels 1, 2, 3", fontsize=10)
    b.set_title("(b) angles of rotation of wheels 1, 2, 3", fontsize=10)
    fig.suptitle(f"Wheels, {case.layout.value} system{_cf(_PAPER_KINEMATICS[case.layout][0])}")
    _finish([a, b], case)
    return fig


def chassis_figure(case: CaseResult) -> Figure:
    """(a) chassis and bracket rates ``dbeta, dpsi`` [rad/s], (b) ``beta, psi`` [rad]."""
    tr = case.trajectory
    fig, (a, b) = _new(2)
    a.plot(tr.t, tr.dbeta, label=r"$\dot\beta$ (chassis)")
    a.plot(tr.t, tr.dpsi, label=r"$\dot\psi$ (bracket)")
    b.plot(tr.t, tr.beta, label=r"$\beta$ (chassis)")
    b.plot(tr.t, tr.psi, label=r"$\psi$ (bracket)")
    a.set_ylabel("angular velocity [rad/s]")
    b.set_ylabel("angle [rad]")
    a.set_title(f"(a) {case.layout.value}: chassis and bracket angular velocities", fontsize=10)
    b.set_title("(b) chassis heading and bracket angle", fontsize=10)
    fig.suptitle(f"Chassis and bracket, {case.layout.value} system"
                 f"{_cf(_PAPER_KINEMATICS[case.layout][1])}")
    _finish([a, b], case)
    return fig


def dynamics_figure(case: CaseResult) -> Figure:
    """(a) driving torques ``M1, M2`` [N m], (b) Lagrange multipliers ``lam1, lam2`` [N]."""
    tr, dy = case.trajectory, case.dynamics
    fig, (a, b) = _new(2)
    a.plot(tr.t, dy.M1, label="$M_1$")
    a.plot(tr.t, dy.M2, label="$M_2$")
    b.plot(tr.t, dy.lam1, label=r"$\lambda_1$ (along x)")
    b.plot(tr.t, dy.lam2, label=r"$\lambda_2$ (along y)")
    a.set_ylabel("driving torque [N m]")
    b.set_ylabel("Lagrange multiplier [N]")
    a.set_title("(a) driving torques", fontsize=10)
    b.set_title("(b) Lagrange multipliers", fontsize=10)
    number = _paper_dynamics_number(case)
    where = grade_label(case.gamma, case.route_grades, "gamma = {rad:.6g} rad ({deg:.4g} deg)")
    fig.suptitle(f"{case.layout.value} system, {where}{_cf(number)}\n{_loads_label(case)}", fontsize=11)
    _finish([a, b], case)
    return fig


def _loads_label(case: CaseResult) -> str:
    route = "; a route segment's own gamma on its samples" if case.gammas is not None else ""
    return LOAD_MODEL_LABELS[case.wheel_loads] + route


def loads_figure(case: CaseResult) -> Figure:
    """(a) normal loads ``N1, N2`` (drive wheels) and ``N3`` (caster) [N], (b) the
    friction ``mu1, mu2`` each drive wheel needs, with ``FRICTION_CEILING``."""
    tr, dy = case.trajectory, case.dynamics
    fig, (a, b) = _new(2)
    a.plot(tr.t, dy.N1, label="$N_1$ (wheel 1)")
    a.plot(tr.t, dy.N2, label="$N_2$ (wheel 2)", ls="--")
    a.plot(tr.t, dy.N3, label="$N_3$ (caster)")
    a.axhline(0.0, color="k", lw=0.8)
    b.plot(tr.t, dy.mu1, label=r"$\mu_1$")
    b.plot(tr.t, dy.mu2, label=r"$\mu_2$", ls="--")
    b.axhline(FRICTION_CEILING, color="tab:red", lw=0.8, ls=":", label=f"ceiling {FRICTION_CEILING:g}")
    a.set_ylabel("normal load [N]")
    b.set_ylabel("friction needed [-]")
    a.set_title("(a) normal loads of the drive wheels and the caster (lift-off below 0)", fontsize=10)
    b.set_title("(b) friction coefficient each drive wheel needs to roll without slipping", fontsize=10)
    a.set_ylim(bottom=min(0.0, float(min(dy.N1.min(), dy.N2.min(), dy.N3.min()))) - 2.0)
    b.set_ylim(0.0, max(1.1 * FRICTION_CEILING, 1.05 * float(max(dy.mu1.max(), dy.mu2.max()))))
    verdict = "valid" if case.valid else "INVALID: " + case.verdict.reasons[0][:80]
    fig.suptitle(f"Loads, {case.layout.value} system, {_deg(case)} ({verdict})"
                 f"\n{_loads_label(case)}", fontsize=11)
    _finish([a, b], case)
    return fig


def _deg(case: CaseResult) -> str:
    """``gamma = 7.5 deg``, or the route's grades."""
    return grade_label(case.gamma, case.route_grades, "gamma = {deg:.4g} deg")


def _paper_dynamics_number(case: CaseResult) -> int | None:
    if case.route_grades is not None:  # the route's grades: none of the paper's figures
        return None
    for (layout, gamma), number in _PAPER_DYNAMICS.items():
        if layout is case.layout and math.isclose(case.gamma, gamma, abs_tol=1e-12):
            return number
    return None


def overlay_figure(cases: Sequence[CaseResult]) -> Figure:
    """Dragging against propelling: ``M1, M2`` [N m] and ``lam1, lam2`` [N] of every case."""
    fig = Figure(figsize=(11.0, 7.0))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.08, top=0.89, hspace=0.15, wspace=0.18)
    axes = fig.subplots(2, 2, sharex=True)
    quantities = (("M1", "$M_1$ [N m]"), ("M2", "$M_2$ [N m]"),
                  ("lam1", r"$\lambda_1$ [N]"), ("lam2", r"$\lambda_2$ [N]"))
    colours = {Layout.DRAGGING: "tab:blue", Layout.PROPELLING: "tab:red"}
    styles = ["-", "--", "-.", ":"]
    gammas = sorted({c.gamma for c in cases}, reverse=True)
    for ax, (name, label) in zip(axes.ravel(), quantities, strict=True):
        for c in cases:
            ax.plot(c.trajectory.t, getattr(c.dynamics, name), color=colours[c.layout],
                    ls=styles[gammas.index(c.gamma) % len(styles)], lw=1.0,
                    label=f"{c.layout.value}, {_deg(c)}")
        ax.set_ylabel(label)
        ax.grid(True, lw=0.4, alpha=0.6)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.955), ncol=4, fontsize=8,
               frameon=False)
    loads = sorted({LOAD_MODEL_LABELS[c.wheel_loads] for c in cases})
    fig.suptitle("Dragging vs propelling: driving torques and Lagrange multipliers ("
                 + "; ".join(loads) + ")", fontsize=11)
    return fig


def figure_set(cases: Sequence[CaseResult]) -> dict[str, Figure]:
    """Every figure of a run, by file name (``.png``)."""
    figures: dict[str, Figure] = {}
    seen = set()
    for c in cases:
        if c.layout not in seen:
            seen.add(c.layout)
            figures[f"kinematics_{c.layout.value}_wheels.png"] = wheels_figure(c)
            figures[f"kinematics_{c.layout.value}_chassis.png"] = chassis_figure(c)
    for c in cases:
        name = case_name(c.layout, c.gamma, c.route_grades)
        figures[f"dynamics_{name}.png"] = dynamics_figure(c)
        figures[f"loads_{name}.png"] = loads_figure(c)
    if len(seen) == len(Layout):
        figures["overlay_dragging_vs_propelling.png"] = overlay_figure(cases)
    return figures


def save_figure(fig: Figure, path: str | FilePath, dpi: int = 110) -> None:
    """Write ``fig`` as PNG through the Agg canvas."""
    fig.savefig(path, dpi=dpi, format="png")

"""Figures of the checks of the paper's statements (``paper.claims``).

As in ``plots.paper``: ``Figure`` objects on the Agg canvas, no pyplot; nothing
is computed here that ``paper.claims`` does not report.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..paper.case import CaseResult
from ..paper.claims import RATE_QUANTITIES, crest_positions, straight_line_rates

__all__ = ["straight_lines_figure", "crests_figure"]

_RATE_LABELS = {"dbeta": r"$\dot\beta$", "dpsi": r"$\dot\psi$", "dalpha1": r"$\dot\alpha_1$",
                "dalpha2": r"$\dot\alpha_2$", "dalpha3": r"$\dot\alpha_3$"}


def straight_lines_figure(cases: Sequence[CaseResult]) -> Figure:
    """``dbeta`` and ``dpsi`` [rad/s] against time, one row per case, the
    times H is on a straight line shaded (lead-in and lead-out)."""
    fig = Figure(figsize=(9.0, 2.6 * len(cases) + 0.8))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.08, top=0.9, hspace=0.45)
    axes = fig.subplots(len(cases), 1, squeeze=False)[:, 0]
    for ax, case in zip(axes, cases, strict=True):
        tr = case.trajectory
        ax.plot(tr.t, tr.dbeta, lw=1.0, label=r"$\dot\beta$")
        ax.plot(tr.t, tr.dpsi, lw=1.0, label=r"$\dot\psi$")
        for line in straight_line_rates(case):
            ax.axvspan(line.t_start, line.t_end, color="0.85", zorder=0)
            text = f"{line.segment}: max|dβ| = {line.max_dbeta:.2g}, max|dψ| = {line.max_dpsi:.2g} rad/s"
            first = line.t_start <= tr.t[0]
            ax.annotate(text, (line.t_start if first else line.t_end, 0.03),
                        xycoords=("data", "axes fraction"), fontsize=7, ha="left" if first else "right")
        ax.set_ylabel("rate [rad/s]")
        ax.set_title(f"{case.layout.value}, d = {case.track_offset:g} m (shaded: H on a straight line)",
                     fontsize=9)
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("On the straight lines: is dβ = dψ = 0?")
    return fig


def crests_figure(case: CaseResult, window: float | None = None,
                  quantities: Sequence[str] = RATE_QUANTITIES) -> Figure:
    """The rates [rad/s] against ``x_H``, the windows around the crests shaded."""
    tr = case.trajectory
    crests = crest_positions(case)
    window = 0.1 * case.path.spec["period"] if window is None else window
    fig = Figure(figsize=(9.0, 4.8))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.09, right=0.97, bottom=0.11, top=0.88)
    ax = fig.subplots()
    for q in quantities:
        ax.plot(tr.x_H, getattr(tr, q), lw=1.0, label=_RATE_LABELS.get(q, q))
    for x in crests:
        ax.axvspan(x - window, x + window, color="0.88", zorder=0)
        ax.axvline(x, color="0.5", lw=0.7, ls=":")
    ax.set_xlim(np.min(tr.x_H), np.max(tr.x_H))
    ax.set_xlabel("$x_H$ [m] (dotted: the crests of the sine; shaded: ±window)")
    ax.set_ylabel("rate [rad/s]")
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.legend(loc="upper right", fontsize=8, ncol=len(quantities))
    fig.suptitle(f"{case.layout.value}, gamma = {math.degrees(case.gamma):.4g} deg: the rates along the path")
    return fig

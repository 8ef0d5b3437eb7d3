"""The figure of a gear-ratio study: the optimum against the gear ratio, per layout, the best marked."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..studies.gear_ratio import GEAR_OBJECTIVES, GearRatioStudy

__all__ = ["gear_ratio_figure"]

_COLOURS = {"dragging": "tab:blue", "propelling": "tab:red"}


def gear_ratio_figure(studies: Sequence[GearRatioStudy]) -> Figure:
    """Objective (T in s, or battery energy in J) against the gear ratio ``n``; ratios where
    the drive cannot carry the robot are left out (gaps), the refined best is a star."""
    if not studies:
        raise ValueError("no gear-ratio study to plot")
    fig = Figure(figsize=(7.5, 4.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for s in studies:
        colour = _COLOURS.get(s.layout.value, None)
        ax.plot(s.ratios, s.values, "o-", color=colour, label=f"{s.layout.value}, {s.drive.name}")
        if np.isfinite(s.best_value):
            ax.plot([s.best_ratio], [s.best_value], "*", color=colour, markersize=14,
                    label=f"best n = {s.best_ratio:.4g}"
                    + (" (edge of the ratios that solved)" if s.best_at_edge else ""))
    name, unit = GEAR_OBJECTIVES[studies[0].objective]
    ax.set_xlabel("gear ratio n [motor turns per wheel turn]")
    ax.set_ylabel(f"{studies[0].objective}: {name} [{unit}]")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, borderaxespad=0)
    fig.tight_layout()
    return fig

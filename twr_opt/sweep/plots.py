"""Summary figures of a sweep: heat maps per layout, and the layout difference.

Over the first two varied fields that take more than one value (the first
on the horizontal axis), one panel per layout: ``objective.png`` (the
optimal value) and ``peak_torque.png`` (``max(|M1|, |M2|)``); with both
layouts, ``layout_difference.png`` (propelling minus dragging, both
quantities). With one such field the panels are curves, not maps. Further
varied fields are held at their first value (said in the title). Failed
points and invalid ones (``valid`` false: their verdict failed) are blank
cells marked ``x`` (or gaps in a curve): an invalid result is never drawn
as if it were fine.

Figures are ``matplotlib.figure.Figure`` objects on the Agg canvas (no
pyplot state); written atomically next to the CSV.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..model.layout import Layout
from ..output.atomic import atomic_write
from ..plots.paper import save_figure
from .points import SweepDefinition
from .spec import FIELD_UNITS

__all__ = ["write_figures", "sweep_figures", "grid_values", "OBJECTIVE_LABELS"]

OBJECTIVE_LABELS = {"min-torque": "int (M1^2 + M2^2) dt [N^2 m^2 s]", "min-time": "T [s]",
                    "time-energy": "T + w int (M1^2 + M2^2) dt (T + w E_battery with a drive)",
                    "min-energy": "battery energy [J]"}
_MAX_TICKS = 12


def _label(field: str, params) -> str:
    unit = FIELD_UNITS.get(field)
    if unit is None:
        unit = params.unit(field)
    return f"{field} [{unit}]" if unit else field


def _axes_fields(definition: SweepDefinition):
    """(axis specs, held {field: value}) for the figures."""
    multi = [s for s in definition.specs if len(s.values) > 1]
    axes = multi[:2]
    held = {s.field: s.values[0] for s in multi[2:]}
    return axes, held


def grid_values(definition: SweepDefinition, rows: list[dict], quantity: str) -> dict[Layout, np.ndarray]:
    """``quantity`` of each layout on the figure grid: shape (n2, n1) (or (n1,)
    with one axis field), NaN where a point failed or is missing.

    ``quantity`` is a CSV column, or ``peak_torque`` for ``max(peak_M1, peak_M2)``;
    an invalid point counts as failed.
    """
    axes, held = _axes_fields(definition)
    shape = tuple(len(s.values) for s in reversed(axes))
    out = {layout: np.full(shape, np.nan) for layout in definition.layouts}
    position = [{v: k for k, v in enumerate(s.values)} for s in axes]
    for row in rows:
        if not row["success"] or not row.get("valid", True):
            continue
        if any(row[f] != v for f, v in held.items()):
            continue
        value = (max(row["peak_M1"], row["peak_M2"]) if quantity == "peak_torque" else row[quantity])
        index = tuple(position[k][row[s.field]] for k, s in reversed(list(enumerate(axes))))
        out[Layout(row["layout"])][index] = value
    return out


def _ticks(ax, axis: str, values) -> None:
    step = max(1, math.ceil(len(values) / _MAX_TICKS))
    where = list(range(0, len(values), step))
    labels = [f"{values[k]:.4g}" for k in where]
    if axis == "x":
        ax.set_xticks(where, labels, rotation=45 if len(where) > 6 else 0)
    else:
        ax.set_yticks(where, labels)


def _panel(fig, ax, data, axes, params, title, diverging=False) -> None:
    if len(axes) == 1:
        values = np.asarray(axes[0].values)
        ax.plot(values, data, "o-", ms=3)
        ax.set_xlabel(_label(axes[0].field, params))
        ax.grid(True, lw=0.4, alpha=0.6)
        if diverging:
            ax.axhline(0.0, color="0.4", lw=0.8)
    else:
        finite = data[np.isfinite(data)]
        kwargs = {}
        if diverging and finite.size:
            bound = float(np.max(np.abs(finite))) or 1.0
            kwargs = {"cmap": "RdBu_r", "vmin": -bound, "vmax": bound}
        image = ax.imshow(np.ma.masked_invalid(data), origin="lower", aspect="auto", **kwargs)
        fig.colorbar(image, ax=ax)
        bad = np.argwhere(~np.isfinite(data))
        if bad.size:
            ax.plot(bad[:, 1], bad[:, 0], "x", color="0.3", ms=6)
        _ticks(ax, "x", axes[0].values)
        _ticks(ax, "y", axes[1].values)
        ax.set_xlabel(_label(axes[0].field, params))
        ax.set_ylabel(_label(axes[1].field, params))
    ax.set_title(title, fontsize=10)


def _figure(panels: int) -> tuple[Figure, list]:
    fig = Figure(figsize=(5.2 * panels, 4.4))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.17, top=0.83, wspace=0.3)
    return fig, list(fig.subplots(1, panels, squeeze=False)[0])


def sweep_figures(definition: SweepDefinition, rows: list[dict]) -> dict[str, Figure]:
    """The figures by file name (module notes); empty when no field takes two values."""
    axes, held = _axes_fields(definition)
    if not axes:
        return {}
    params = definition.params
    note = ("; " + ", ".join(f"{f} = {v:.4g}" for f, v in held.items())) if held else ""
    figures = {}
    quantities = {"objective": OBJECTIVE_LABELS[definition.objective],
                  "peak_torque": "peak torque max(|M1|, |M2|) [N m]"}
    grids = {q: grid_values(definition, rows, q) for q in quantities}
    for quantity, label in quantities.items():
        fig, panel_axes = _figure(len(definition.layouts))
        for ax, layout in zip(panel_axes, definition.layouts, strict=True):
            _panel(fig, ax, grids[quantity][layout], axes, params, layout.value)
        fig.suptitle(f"{definition.objective}: {label}{note}\n(x: failed or invalid, see points.csv)",
                     fontsize=11)
        figures[f"{quantity}.png"] = fig
    if set(definition.layouts) == set(Layout):
        fig, panel_axes = _figure(2)
        for ax, (quantity, label) in zip(panel_axes, quantities.items(), strict=True):
            diff = grids[quantity][Layout.PROPELLING] - grids[quantity][Layout.DRAGGING]
            _panel(fig, ax, diff, axes, params, label, diverging=True)
        fig.suptitle(f"{definition.objective}: propelling minus dragging{note}", fontsize=11)
        figures["layout_difference.png"] = fig
    return figures


def write_figures(definition: SweepDefinition, rows: list[dict], out_dir: str | Path) -> list[str]:
    """Write ``sweep_figures`` into ``out_dir`` (each atomically); the names written."""
    out_dir = Path(out_dir)
    names = []
    for name, fig in sweep_figures(definition, rows).items():
        atomic_write(out_dir / name, lambda f, fig=fig: save_figure(fig, f), mode="wb")
        names.append(name)
    return names

"""What every output writes the same way: the parameters, JSON files, CSV columns.

Every JSON file of the package (``summary.json``, ``comparison.json``,
``sweep.json``) holds the parameters the same way (``params_record``) and is
written by ``write_json``: indented, a newline at the end, and never a
``NaN`` (JSON has none; ``finite`` turns one into ``null`` first). Time
histories go to CSV through ``write_columns``, at full precision.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..model.params import PARAM_NAMES, RobotParams
from ..path.geometry import Path as RobotPath
from ..path.route import Route
from ..path.tracking import route_profile
from ..plots.paper import save_figure
from ..plots.route import route_figure

__all__ = ["route_record", "route_figure_writers", "params_record", "N0_SOURCES", "finite", "write_json",
           "dump_json", "write_columns"]

#: Where ``N0`` comes from, by ``RobotParams.n0_mode``: for messages and reports.
N0_SOURCES = {"table": "from the paper's table (made with g = 10)",
              "derived": "derived from the masses and g", "set": "as given"}


def params_record(params: RobotParams) -> dict:
    """``{"params": {name: value for every parameter}, "n0": how N0 was set}`` (SI units,
    those of ``RobotParams``; ``n0`` one of ``model.params.N0_MODES``)."""
    return {"params": {name: getattr(params, name) for name in PARAM_NAMES}, "n0": params.n0_mode}


def finite(x) -> float | None:
    """``x`` as a float, or None where it is None, NaN or infinite (JSON ``null``)."""
    return None if x is None or not math.isfinite(x) else float(x)


def dump_json(data) -> str:
    """``data`` as the text of a JSON file (ValueError on a NaN left in it)."""
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def write_json(path: str | Path, data) -> None:
    """Write ``data`` to ``path`` as ``dump_json`` does."""
    Path(path).write_text(dump_json(data))


def write_columns(columns: dict, names, path: str | Path) -> None:
    """A CSV of the arrays ``columns[name]`` (each (n,)) for ``names``, one row per
    sample under a header of the names, lossless (``%.17g``)."""
    data = np.column_stack([columns[k] for k in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")


def route_record(path: RobotPath) -> dict:
    """The route as read, for ``summary.json`` (key ``route``): ``length`` (m),
    ``curvature_max`` (1/m), the segments and their joints (the paper's path too)."""
    route = path if isinstance(path, Route) else Route(path.segments, source={"path": path.spec})
    return route.as_dict()


def route_figure_writers(path: RobotPath, params: RobotParams, layouts, track_offset: float | None) -> dict:
    """``{"route_{layout}.png": writer}`` for a ``Route`` (the path of H and of A, the robot
    drawn along it, the curvature), none for the paper's path: what a designer checks first
    of a route of their own."""
    if not isinstance(path, Route):
        return {}
    d = params.l5 if track_offset is None else track_offset
    profile = route_profile(path, d)

    def writer(layout):
        return lambda target: save_figure(route_figure(profile, params, layout,
                                                       title=f"the route, {getattr(layout, 'value', layout)} "
                                                             f"layout (H {d:g} m ahead of A)"), target)

    return {f"route_{getattr(x, 'value', x)}.png": writer(x) for x in layouts}

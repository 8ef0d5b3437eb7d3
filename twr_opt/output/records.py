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

__all__ = ["route_record", "params_record", "N0_SOURCES", "finite", "write_json", "dump_json",
           "write_columns"]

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

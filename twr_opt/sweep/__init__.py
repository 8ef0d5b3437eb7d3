"""Sweeps: a grid of designs and conditions solved for one objective, on Dask.

``spec`` parses the ``--vary`` specifications, ``points`` makes the grid and
resolves each point, ``worker`` solves a point (a per-process problem cache,
warm re-solves), ``runner`` runs the points on Dask distributed (or serially),
``store`` keeps the CSV and the resume state, ``plots`` draws the summary.
Only ``runner`` needs Dask (the ``sweep`` extra), and only when it runs.
"""

from .points import SweepDefinition, SweepPoint
from .runner import SweepOutcome, require_dask, run_sweep, solve_serial
from .spec import VarySpec, parse_vary
from .store import SweepStore, read_rows

__all__ = ["SweepDefinition", "SweepPoint", "VarySpec", "parse_vary", "run_sweep", "solve_serial",
           "SweepOutcome", "require_dask", "SweepStore", "read_rows"]

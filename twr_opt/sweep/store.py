"""Results of a sweep on disk: one CSV row per point, appended as points finish.

An output directory holds

- ``sweep.json``, the manifest: the definition (``SweepDefinition.describe``),
  the columns, the state (``running`` or ``complete``) and the counts;
- ``points.csv``, one row per point (``columns``): its id and grid index,
  its layout and resolved inputs (``duration`` is the fixed ``T`` of
  min-torque, empty for the time objectives; limits are empty where the
  problem has none; ``gamma`` is empty on a route that sets the grade of
  every segment, where no single gamma applies), then ``success``,
  ``valid`` (solved and its verdict passed: no wheel lifts off or slips,
  the limits hold between the nodes),
  ``status``, ``reasons`` (why not valid, `` | ``-separated), ``objective``,
  ``T`` (the solution's duration, s), ``peak_M1``, ``peak_M2`` (N m),
  ``peak_lam1``, ``peak_lam2`` (N), the least loads ``min_N1``, ``min_N2``,
  ``min_N3`` (N) and the most friction needed ``peak_mu1``, ``peak_mu2`` on
  the solution grid, the point's ``N0`` (N), ``effort`` (``int (M1^2 + M2^2) dt``),
  ``battery_energy`` (J, with a drive), ``drive_smoothing`` (W, with a drive: the
  width of the drive model's smoothing the optimiser used, the last of its narrowing
  where it narrowed it, ``ocp.drive_smoothing``), ``intervals_final`` (the grid of
  the solution: the sweep's, or a refined mesh's),
  iterations, times (IPOPT's, the build's, the point's wall and CPU time,
  s), how it was started (``cold``, ``warm``, ``warm then cold``, either
  followed by `` then loqo``, `` then from min-torque`` and the like where the
  solve was repeated another way (``ocp.fallbacks``), ``refused`` by the pre-check), the attempt
  number, the worker, when it finished (UTC) and a message. Rows are
  appended and flushed one by one as points finish; when the sweep completes
  the file is rewritten in grid order, one row per id (atomically);
- the summary figures (``plots.py``).

Resume. Opening a directory that holds a sweep reads its rows first. Its
definition must equal the new one (else ValueError: another sweep lives
there). A row cut short by a kill is dropped. A point with a row is done
and is not solved again, whether it succeeded or failed: a failure is the
pre-check's verdict or that of a cold solve from the paper's profile (a
failed warm start is retried cold, ``worker.py``), both deterministic, so
it would come out the same. The exceptions are ``RETRIED_STATUSES``:
``error`` (an exception on the worker, a lost worker) and ``interrupted``
(a solve a Ctrl-C stopped on a worker): those are retried. A Ctrl-C of the
command stops it where it is: the points being solved are not recorded at
all (each row is written whole, once its point is finished), so a resume
solves them. ``retry_failed=True`` (``--retry-failed``) retries every failed
point. A retried point gets ``attempt`` + 1.

A lock (``flock`` on ``.lock``, released by the OS when the process ends,
even by a kill) keeps two sweeps from writing one directory at once.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import math
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from .. import __version__
from ..output.atomic import atomic_write
from ..output.records import dump_json
from ..output.units import OBJECTIVE_UNITS, column_units
from .points import INPUT_FIELDS, SweepDefinition, SweepPoint

__all__ = ["SweepStore", "columns", "OUTPUT_COLUMNS", "read_rows", "RETRIED_STATUS", "RETRIED_STATUSES"]

OUTPUT_COLUMNS = ("success", "valid", "status", "reasons", "objective", "T", "peak_M1", "peak_M2",
                  "peak_lam1", "peak_lam2", "min_N1", "min_N2", "min_N3", "peak_mu1", "peak_mu2", "N0",
                  "effort", "battery_energy", "drive_smoothing", "iterations", "intervals_final",
                  "solve_time", "build_time", "wall_time", "cpu_time", "start", "attempt", "worker",
                  "finished_at", "message")
RETRIED_STATUS = "error"
RETRIED_STATUSES = (RETRIED_STATUS, "interrupted")
_INT = {"index", "iterations", "attempt", "intervals_final"}
_TEXT = {"id", "layout", "status", "reasons", "start", "worker", "finished_at", "message"}
_BOOL = {"success", "valid"}
CSV_NAME, MANIFEST_NAME, LOCK_NAME = "points.csv", "sweep.json", ".lock"


def columns(definition: SweepDefinition) -> list[str]:
    """The CSV columns of ``definition``: id, index, layout, the varied design
    fields, every ``INPUT_FIELDS`` entry, then ``OUTPUT_COLUMNS``."""
    design = [s.field for s in definition.specs if s.is_param]
    return ["id", "index", "layout", *design, *INPUT_FIELDS, *OUTPUT_COLUMNS]


def _format(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, (float, np.floating)):  # numpy's repr is np.float64(...): a float's, round-trip
        return "" if math.isnan(value) else repr(float(value))
    if isinstance(value, np.integer):
        return str(int(value))
    return str(value)


def _parse(name: str, text: str):
    if name in _TEXT:
        return text
    if name in _BOOL:
        return text == "True"
    if text == "":
        return None if name in INPUT_FIELDS else math.nan
    return int(text) if name in _INT else float(text)


def read_rows(path: str | Path) -> list[dict]:
    """The rows of a ``points.csv``, typed (floats, ints, bools; empty: None or NaN).

    A last line without its newline (a write cut short) is left out.
    """
    text = Path(path).read_text()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    reader = csv.DictReader(io.StringIO(text))
    return [{k: _parse(k, v) for k, v in row.items()} for row in reader]


class SweepStore:
    """The output directory of one sweep (module notes); a context manager.

    Parameters
    ----------
    out_dir : path
    definition : SweepDefinition
    """

    def __init__(self, out_dir: str | Path, definition: SweepDefinition):
        self.out_dir = Path(out_dir)
        self.definition = definition
        self.columns = columns(definition)
        self.rows: dict[str, dict] = {}
        self._file = None
        self._lock = None

    @property
    def csv_path(self) -> Path:
        return self.out_dir / CSV_NAME

    @property
    def manifest_path(self) -> Path:
        return self.out_dir / MANIFEST_NAME

    # ------------------------------------------------------------------ open
    def check(self) -> None:
        """ValueError if ``out_dir`` cannot hold this sweep (before any work)."""
        if self.out_dir.exists() and not self.out_dir.is_dir():
            raise ValueError(f"output path {self.out_dir} exists and is not a directory")
        if self.manifest_path.exists():
            try:
                manifest = json.loads(self.manifest_path.read_text())
                old = manifest["definition"]
            except (json.JSONDecodeError, KeyError, TypeError):
                raise ValueError(f"{self.manifest_path} is not a sweep manifest; choose another --out") \
                    from None
            new = json.loads(json.dumps(self.definition.describe()))
            if old != new:
                differ = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
                raise ValueError(f"{self.out_dir} holds a different sweep ({', '.join(differ)} differ); "
                                 "choose another --out to start a new one")
            if manifest.get("columns") != self.columns:
                raise ValueError(f"{self.out_dir} holds a sweep with other columns; choose another --out")
        elif self.csv_path.exists():
            raise ValueError(f"{self.csv_path} exists but {MANIFEST_NAME} does not: not a sweep "
                             "directory; choose another --out")

    def open(self) -> dict[str, dict]:
        """Lock the directory, read the rows already there, prepare to append.

        Returns the rows by id (the last row of an id wins).
        """
        self.check()
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._lock = open(self.out_dir / LOCK_NAME, "w")  # held until close()
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            self._lock = None
            raise ValueError(f"another sweep is writing to {self.out_dir}") from None
        if self.csv_path.exists():
            self._repair()
            for row in read_rows(self.csv_path):
                self.rows[row["id"]] = row
        else:
            with open(self.csv_path, "w", newline="") as f:
                f.write(self._line(dict(zip(self.columns, self.columns, strict=True)), header=True))
        self._write_manifest("running")
        self._file = open(self.csv_path, "a", newline="")  # held until close()
        return dict(self.rows)

    def _repair(self) -> None:
        """Cut a last line that a kill left without its newline; check the header."""
        with open(self.csv_path, "rb+") as f:
            data = f.read()
            if data and not data.endswith(b"\n"):
                f.truncate(data.rfind(b"\n") + 1)
        header = self.csv_path.read_text().split("\n", 1)[0]
        if header.split(",") != self.columns:
            raise ValueError(f"{self.csv_path} has other columns than this sweep; choose another --out")

    def _line(self, row: dict, header: bool = False) -> str:
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(row[c] if header else _format(row.get(c)) for c in self.columns)
        return buffer.getvalue()

    # ------------------------------------------------------------------ resume
    def pending(self, points: list[SweepPoint], retry_failed: bool = False) -> list[SweepPoint]:
        """The points still to solve (module notes), in the order given."""
        def todo(point):
            row = self.rows.get(point.id)
            if row is None:
                return True
            if row["success"]:
                return False
            return retry_failed or row["status"] in RETRIED_STATUSES
        return [p for p in points if todo(p)]

    def next_attempt(self, point_id: str) -> int:
        row = self.rows.get(point_id)
        return 1 if row is None else int(row["attempt"]) + 1

    # ------------------------------------------------------------------ write
    def append(self, row: dict) -> None:
        """Write one finished point and flush it to the file."""
        if self._file is None:
            raise ValueError("the store is not open")
        self._file.write(self._line(row))
        self._file.flush()
        self.rows[row["id"]] = {k: row.get(k) for k in self.columns}

    def finish(self, points: list[SweepPoint]) -> dict:
        """All points done: rewrite the CSV in grid order, one row per id (atomically);
        mark the manifest complete. Returns the counts."""
        ordered = [self.rows[p.id] for p in sorted(points, key=lambda p: p.index) if p.id in self.rows]
        self._file.close()
        self._file = None
        def write(f):
            f.write(self._line(dict(zip(self.columns, self.columns, strict=True)), header=True))
            for row in ordered:
                f.write(self._line(row))

        atomic_write(self.csv_path, write)
        complete = len(ordered) == len(points)
        return self._write_manifest("complete" if complete else "running", ordered)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
        if self._lock is not None:
            self._lock.close()  # releases the flock
            self._lock = None

    def __enter__(self) -> SweepStore:
        self.open()
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is KeyboardInterrupt and self._file is not None:  # what a resume will find
            self._file.flush()
            self._write_manifest("interrupted")
        self.close()

    def _design_units(self) -> dict[str, str]:
        """The units of the columns whose unit depends on the sweep: the varied
        design fields and the objective."""
        d = self.definition
        weight = {"weight": "s/J"} if d.drive is not None else {}  # it weighs the battery energy then
        return ({s.field: d.params.unit(s.field) for s in d.specs if s.is_param}
                | {"objective": OBJECTIVE_UNITS[d.objective]} | weight)

    def _write_manifest(self, state: str, rows: list[dict] | None = None) -> dict:
        rows = list(self.rows.values()) if rows is None else rows
        counts = {"points": self.definition.size, "done": len(rows),
                  "succeeded": sum(bool(r["success"]) for r in rows),
                  "failed": sum(not r["success"] for r in rows),
                  "invalid": sum(bool(r["success"]) and not r.get("valid") for r in rows)}
        manifest = {"tool": "twr-opt sweep", "version": __version__, "state": state,
                    "updated": datetime.now(UTC).isoformat(timespec="seconds"),
                    "definition": self.definition.describe(), "columns": self.columns,
                    "counts": counts, "resume": "points with a row are not solved again, except "
                                                "status 'error' or 'interrupted' (or every failure "
                                                "with --retry-failed)",
                    "units": column_units(self.columns, self._design_units())}
        atomic_write(self.manifest_path, lambda f: f.write(dump_json(manifest)))
        return counts

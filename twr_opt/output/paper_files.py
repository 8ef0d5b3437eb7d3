"""Writing a run of the paper's case: CSV per case, ``summary.json``, PNG figures.

Writing is all or nothing: every file is first written into a temporary
sibling directory of ``DIR``; only when all of them succeeded is ``DIR``
created (if needed) and are the files moved into it (``os.replace``, same
file system). A failure on the way removes the temporary directory and
leaves ``DIR`` as it was. Should a move itself fail (a file-system error),
the files already moved that were new are removed again; files of an
earlier run that were already replaced cannot be restored.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import __version__
from ..model.params import PARAM_NAMES
from ..paper.case import CSV_COLUMNS, CaseResult, PaperResults
from ..plots.paper import figure_set, gamma_label, save_figure

__all__ = ["case_csv_name", "summary_dict", "write_case_csv", "write_results", "check_out_dir",
           "write_files"]


def case_csv_name(case: CaseResult) -> str:
    """``dragging_gamma_7.5deg.csv``."""
    return f"{case.layout.value}_gamma_{gamma_label(case.gamma)}.csv"


def write_case_csv(case: CaseResult, path: str | Path) -> None:
    """One row per sample, the columns of ``CSV_COLUMNS``, SI units, lossless (``%.17g``)."""
    columns = case.columns()
    data = np.column_stack([columns[k] for k in CSV_COLUMNS])
    np.savetxt(path, data, delimiter=",", header=",".join(CSV_COLUMNS), comments="", fmt="%.17g")


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def summary_dict(results: PaperResults, figures: list[str] | None = None) -> dict:
    """The JSON record of a run: parameters, path, settings, cases, the claim."""
    params, path = results.params, results.path
    cases = []
    for c in results.cases:
        entry = {"layout": c.layout.value, "gamma": c.gamma, "csv": case_csv_name(c),
                 "samples": int(c.trajectory.t.size), "duration": c.duration,
                 "round_trip_error_m": _finite(c.round_trip_error), "end_error_m": c.end_error,
                 "peaks": c.peaks, "rms": c.rms, "energy_J": c.energy}
        if c.round_trip is not None:
            rt = c.round_trip
            entry["round_trip"] = {"max_heading_error_rad": rt.max_heading_error,
                                   "reference_mismatch_p": _finite(rt.reference_mismatch),
                                   "tol": rt.tol, "steps": rt.steps}
        cases.append(entry)
    claim = results.claim()
    settings = results.settings.describe() | {"track_offset": results.track_offset}
    return {
        "tool": "twr-opt paper", "version": __version__,
        "params": {name: getattr(params, name) for name in PARAM_NAMES},
        "n0": "derived" if params.n0_derived else "table",
        "n0_derived": params.n0_derived,
        "settings": settings,
        "path": {"spec": path.spec, "p_end": path.p_end, "length_m": path.arc_length(),
                 "start": path.start.tolist(), "end": path.end.tolist(),
                 "curvature_jumps": [{"p": j.p, "before": j.before, "after": j.after}
                                     for j in path.curvature_jumps]},
        "cases": cases,
        "claim": {"statement": "extremum values of the driving torques and the Lagrange multipliers "
                               "are higher for the propelling system (Noga, 6.2)",
                  "checked": claim.checked,
                  "holds": {q: claim.holds(q) for q in claim.comparisons} if claim.checked else None,
                  "tie_rtol": claim.TIE_RTOL,
                  "comparisons": {q: [{"gamma": g, "dragging": d, "propelling": p,
                                       "propelling_is": claim.verdict(d, p)} for g, d, p in rows]
                                  for q, rows in claim.comparisons.items()},
                  "line": claim.line()},
        "figures": figures or [],
    }


def check_out_dir(out_dir: str | Path) -> Path:
    """``DIR`` must be a directory or not exist yet (ValueError otherwise)."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"output path {out_dir} exists and is not a directory")
    return out_dir


def _quiet(_: str) -> None:
    pass


def write_results(results: PaperResults, out_dir: str | Path, figures: bool = True,
                  progress: Callable[[str], None] = _quiet) -> list[Path]:
    """Write every CSV, ``summary.json`` and (optionally) the figures into ``out_dir``.

    Returns the paths written, in ``out_dir``. All or nothing (module notes).
    """
    out_dir = check_out_dir(out_dir)
    csv_names = [case_csv_name(c) for c in results.cases]
    if len(set(csv_names)) != len(csv_names):
        raise ValueError("two cases share a file name (gammas too close): "
                         + ", ".join(sorted(n for n in set(csv_names) if csv_names.count(n) > 1)))
    parent = out_dir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".partial", dir=parent))
    try:
        names = []
        for case, name in zip(results.cases, csv_names, strict=True):
            write_case_csv(case, staging / name)
            names.append(name)
        figure_names = []
        if figures:
            clock = time.perf_counter()
            for name, fig in figure_set(results.cases).items():
                save_figure(fig, staging / name)
                figure_names.append(name)
            progress(f"figures: {len(figure_names)} PNG ({time.perf_counter() - clock:.2f} s)")
        with open(staging / "summary.json", "w") as f:
            json.dump(summary_dict(results, figure_names), f, indent=2, allow_nan=False)
            f.write("\n")
        names += figure_names + ["summary.json"]
        _move_all(staging, out_dir, names)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out_dir / n for n in names]


def write_files(out_dir: str | Path, writers: dict[str, Callable[[Path], None]]) -> list[Path]:
    """Write a set of files into ``out_dir``, all or nothing (module notes).

    ``writers`` maps each file name to a callable that writes that file at
    the path it is given (a temporary one). Returns the paths in ``out_dir``.
    """
    out_dir = check_out_dir(out_dir)
    for name in writers:
        if not name or Path(name).name != name:
            raise ValueError(f"file names must be plain names inside the output directory, got {name!r}")
    parent = out_dir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".partial", dir=parent))
    try:
        for name, write in writers.items():
            write(staging / name)
        _move_all(staging, out_dir, list(writers))
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out_dir / n for n in writers]


def _move_all(staging: Path, out_dir: Path, names: list[str]) -> None:
    created_dir = not out_dir.exists()
    out_dir.mkdir(exist_ok=True)
    moved_new = []
    try:
        for name in names:
            target = out_dir / name
            existed = target.exists()
            os.replace(staging / name, target)
            if not existed:
                moved_new.append(target)
    except OSError:
        for target in moved_new:
            target.unlink(missing_ok=True)
        if created_dir:
            try:
                out_dir.rmdir()  # only if empty: never remove what others put there
            except OSError:
                pass
        raise

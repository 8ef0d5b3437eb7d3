"""The comparison report: ``report.md``, its figures, and the data behind every number.

``write_report`` writes, all or nothing (``output.atomic.write_files``):

- ``report.md``: the setup, the comparison table, which layout does better,
  findings, the figures, solver notes and a list of the files
  (``report_text``);
- ``comparison.csv``: one row per run, every figure of merit at full precision
  (the table and ``summary.png`` are drawn from it);
- ``comparison.json``: the same rows plus the settings, the parameters, the
  load model, the unit of every column (``units``), the solver records, each
  run's verdict, the min-time without the traction limits (``unlimited``),
  the layout differences, the paper's claim and the findings;
- one CSV of samples per run (``{layout}_gamma_{g}_{profile}.csv``, the
  columns of ``studies.metrics.SAMPLE_COLUMNS``): every figure of merit of
  that run is ``max`` or ``sum(w * ...)`` over its rows, and
  ``profiles_*.png`` plot them;
- ``profiles_{layout}_gamma_{g}.png`` and ``summary.png``.

On a route that sets the grade of every segment no single gamma applies
(``path.grade_label``): the files are named ``{layout}_route-grades_{profile}.csv``
and ``profiles_{layout}_route-grades.png``, the ``gamma`` and ``gamma_deg``
columns are empty (``null`` in the JSON), and ``comparison.json`` holds the
grades under ``route_grades`` (rad, one per segment; ``null`` otherwise).
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

from .. import __version__
from ..paper.case import COLUMN_UNITS, LOAD_MODEL_TEXT
from ..path.grade_label import gamma_value, grade_label, route_grades
from ..plots.comparison import profiles_figure, profiles_figure_name, summary_figure
from ..plots.paper import case_name, save_figure
from ..studies.comparison import PROFILES, Comparison, ProfileRun
from ..studies.metrics import SAMPLE_COLUMNS
from ..util.progress import Progress, quiet
from .atomic import write_files
from .drives_section import drives_markdown
from .records import finite, params_record, route_figure_writers, route_record, write_columns, write_json
from .report_text import findings, render_markdown

__all__ = ["CSV_FIELDS", "FIELD_UNITS", "UNITS", "run_csv_name", "report_json", "write_report"]

#: Columns of ``comparison.csv``.
CSV_FIELDS = ("layout", "gamma", "gamma_deg", "profile", "success", "valid", "reasons", "status", "duration",
              "peak_M1", "peak_M2", "rms_M1", "rms_M2", "peak_lambda", "peak_wheel_speed", "energy",
              "positive_work", "effort", "friction_needed", "mu1_needed", "mu2_needed", "least_load",
              "peak_torque", "rms_torque", "saving", "time_saved", "duration_unlimited", "traction_cost",
              "objective")
#: The unit of each column of ``comparison.csv`` (``"-"``: dimensionless, ``""``: text or a flag);
#: ``saving`` and ``time_saved`` are fractions (0.062 = 6.2 %); ``objective`` is N^2 m^2 s
#: for min-torque, s for min-time.
FIELD_UNITS = {"layout": "", "gamma": "rad", "gamma_deg": "deg", "profile": "", "success": "", "valid": "",
               "reasons": "", "status": "", "duration": "s", "peak_M1": "N m", "peak_M2": "N m",
               "rms_M1": "N m", "rms_M2": "N m", "peak_lambda": "N", "peak_wheel_speed": "rad/s",
               "energy": "J", "positive_work": "J", "effort": "N^2 m^2 s", "friction_needed": "-",
               "mu1_needed": "-", "mu2_needed": "-", "least_load": "N", "peak_torque": "N m",
               "rms_torque": "N m", "saving": "-", "time_saved": "-", "duration_unlimited": "s",
               "traction_cost": "s", "objective": "N^2 m^2 s (min-torque) or s (min-time)"}
#: Units of every CSV the report writes: the samples' columns and ``comparison.csv``'s.
UNITS = {"samples": {k: COLUMN_UNITS[k] for k in SAMPLE_COLUMNS}, "comparison_csv": FIELD_UNITS}


def run_csv_name(run: ProfileRun, grades=None) -> str:
    """``dragging_gamma_7.5deg_min-time.csv`` (``dragging_route-grades_min-time.csv`` on a route's
    own ``grades``, ``path.grade_label.route_grades``)."""
    return f"{case_name(run.layout, run.gamma, grades)}_{run.profile}.csv"


def _written(row: dict, grades) -> dict:
    """A row of ``Comparison.rows()`` (or ``layout_differences``) as written: its ``gamma`` and
    ``gamma_deg`` None (empty, ``null``) on the route's own ``grades``; the rows keep their key."""
    return row if grades is None else row | {k: None for k in ("gamma", "gamma_deg") if k in row}


def _run_record(comparison: Comparison, run: ProfileRun) -> dict:
    figures = None if not run.success else {k: _json_value(v) for k, v in run.figures.as_dict().items()}
    grades = route_grades(comparison.paper.path)
    return {"layout": run.layout.value, "gamma": gamma_value(run.gamma, grades), "profile": run.profile,
            "csv": run_csv_name(run, grades) if run.success else None, "success": run.success,
            "valid": run.valid,
            "reasons": run.reasons, "findings": [f.as_dict() for f in run.verdict.findings],
            "checks": list(run.verdict.checks), "figures": figures, "saving": comparison.saving(run),
            "time_saved": comparison.time_saved(run), "solver": _solver_record(run), "note": run.note}


def _solver_record(run: ProfileRun) -> dict:
    if run.optimal is None:
        case = run.case
        return {"kind": "inverse kinematics and dynamics", "samples": int(case.trajectory.t.size),
                "round_trip_error_m": case.round_trip_error, "end_error_m": case.end_error}
    o = run.optimal
    record = {"kind": f"{o.objective_name}, {o.scheme}, N = {o.intervals}", "success": o.success,
              "status": o.status, "message": o.message, "iterations": o.iterations,
              "solve_time_s": o.solve_time, "start": o.start, "limits": o.limits}
    if o.success:
        record |= {"objective": o.objective, "duration_s": o.duration,
                   "effort_solver_quadrature": o.effort, "model_error_Nm": o.model_error,
                   "wait_s": {"start": o.dwell[0], "end": o.dwell[1]},
                   "overshoot": o.overshoot.as_dict(), "samples": int(run.samples["t"].size)}
    return record


def _json_value(x):
    return finite(x) if isinstance(x, float) else x


def report_json(comparison: Comparison, figures: dict[str, dict], files: list[str]) -> dict:
    """The JSON record of a comparison."""
    params = comparison.params
    paper = comparison.paper
    s = comparison.settings
    grades = route_grades(paper.path)
    runs = [_run_record(comparison, run) for run in comparison.runs]
    unlimited = [_run_record(comparison, run) for run in comparison.unlimited.values()]
    rows = [{k: _json_value(v) for k, v in _written(row, grades).items()} for row in comparison.rows()]
    gammas = {"gammas": None} if grades is not None else {}  # the route's grades, not one gamma
    claim = paper.claim()
    return {
        "tool": "twr-opt compare", "version": __version__,
        **params_record(params),
        "wheel_loads": s.wheel_loads, "wheel_loads_text": LOAD_MODEL_TEXT[s.wheel_loads],
        "valid": not comparison.invalid,
        "traction_limits": {"friction": s.friction, "lift_off_N": s.lift_off,
                            "source": "ocp.spec.DEFAULT_TRACTION unless --friction / --lift-off",
                            "applies_to": "a limit of the min-time profiles; every run is judged against it"},
        "settings": s.describe() | gammas,
        "paper_settings": paper.settings.describe() | {"track_offset": paper.track_offset} | gammas,
        "route_grades": None if grades is None else list(grades),
        "path": {"spec": paper.path.spec, "p_end": paper.path.p_end, "length_m": paper.path.arc_length()},
        "route": route_record(paper.path),
        "columns": {"samples": list(SAMPLE_COLUMNS), "comparison_csv": list(CSV_FIELDS)},
        "units": UNITS,
        "rows": rows,
        "runs": runs,
        "unlimited": unlimited,
        "layout_differences": [{k: _json_value(v) for k, v in _written(d, grades).items()}
                               for d in comparison.layout_differences()],
        "claim": {"line": claim.line(), "holds": {q: claim.holds(q) for q in claim.comparisons}
                  if claim.checked else None},
        "findings": findings(comparison),
        "figures": figures,
        "files": files,
        "build_times_s": comparison.build_times,
        "compute_time_s": comparison.wall_time,
    }


def _figure_captions(comparison: Comparison) -> dict[str, dict]:
    captions = {}
    grades = route_grades(comparison.paper.path)
    for layout in comparison.settings.layouts:
        for gamma in comparison.settings.gammas:
            runs = [comparison.run(layout, gamma, p) for p in PROFILES]
            captions[profiles_figure_name(layout, gamma, grades)] = {
                "caption": f"{layout.value}, {grade_label(gamma, grades, 'γ = {deg:.4g}°')}: speed of A, "
                           "driving torques, the friction each drive wheel needs and the least normal load, "
                           "the paper's motion against the min-torque and min-time profiles, over the "
                           "position x_H of the tracked point (left) and over time (right: the waits at rest "
                           "show)"
                           + ("" if all(r.valid for r in runs) else "; INVALID runs are not drawn") + ".",
                "data": [run_csv_name(r, grades) for r in runs if r.valid]}
    captions["summary.png"] = {"caption": "The figures of merit of every valid run, dragging against "
                                          "propelling.", "data": ["comparison.csv"]}
    return captions


def _write_rows(comparison: Comparison, path: Path) -> None:
    grades = route_grades(comparison.paper.path)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        writer.writeheader()  # units: FIELD_UNITS, in comparison.json
        for row in comparison.rows():
            writer.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v)
                             for k, v in _written(row, grades).items()})


def write_report(comparison: Comparison, out_dir: str | Path,
                 progress: Progress = quiet, drives: list | None = None) -> list[Path]:
    """Write the report into ``out_dir`` (module notes), all or nothing; returns the paths.

    ``drives``: the drives' verdicts on the runs (``studies.compare_drives``), for a
    drives section in ``report.md`` and ``comparison.json``."""
    clock = time.perf_counter()
    writers: dict[str, Callable[[Path], None]] = {}
    grades = route_grades(comparison.paper.path)
    for run in comparison.runs:
        if run.success:
            writers[run_csv_name(run, grades)] = partial(write_columns, run.samples, SAMPLE_COLUMNS)
    writers["comparison.csv"] = lambda path: _write_rows(comparison, path)
    figures = _figure_captions(comparison)
    for layout in comparison.settings.layouts:
        for gamma in comparison.settings.gammas:
            writers[profiles_figure_name(layout, gamma, grades)] = (
                lambda path, layout=layout, gamma=gamma:
                save_figure(profiles_figure(comparison, layout, gamma), path))
    writers["summary.png"] = lambda path: save_figure(
        summary_figure([r for r in comparison.rows() if r["valid"]], grades), path)
    paper = comparison.paper
    writers |= route_figure_writers(paper.path, comparison.params, comparison.settings.layouts,
                                    paper.settings.track_offset)
    files = list(writers) + ["comparison.json", "report.md"]
    record = report_json(comparison, figures, files)
    text = render_markdown(comparison, figures, files, UNITS)
    if drives:
        record["drives"] = [row.as_dict() for row in drives]
        text += "\n" + drives_markdown(drives)
    writers["comparison.json"] = lambda path: write_json(path, record)
    writers["report.md"] = lambda path: path.write_text(text)
    written = write_files(out_dir, writers)
    progress(f"report: {len(written)} files ({time.perf_counter() - clock:.2f} s)")
    return written

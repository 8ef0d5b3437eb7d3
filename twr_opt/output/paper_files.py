"""Writing a run of the paper's case: CSV per case, ``summary.json``, PNG figures.

Writing is all or nothing (``output.atomic.write_files``): an error on the
way leaves ``DIR`` as it was.

On a route that sets the grade of every segment no single gamma applies
(``path.grade_label``): the files are named ``{layout}_route-grades.csv`` (and
``dynamics_``, ``loads_{layout}_route-grades.png``), a case's ``gamma`` in
``summary.json`` is ``null`` and ``route_grades`` lists the grades (rad).
"""

from __future__ import annotations

import time
from functools import partial
from pathlib import Path

from .. import __version__
from ..model.validity import FRICTION_CEILING
from ..paper.case import COLUMN_UNITS, CSV_COLUMNS, LOAD_MODEL_TEXT, ROUND_TRIP_TOL, CaseResult, PaperResults
from ..paper.verdict import verdict_samples
from ..path.grade_label import gamma_value, route_grades
from ..path.route import Route
from ..plots.paper import case_name, figure_set, save_figure
from ..util.progress import Progress, quiet
from .atomic import check_out_dir, write_files
from .records import finite, params_record, route_figure_writers, route_record, write_columns, write_json

__all__ = ["case_csv_name", "summary_dict", "write_case_csv", "write_results"]


def case_csv_name(case: CaseResult) -> str:
    """``dragging_gamma_7.5deg.csv`` (``dragging_route-grades.csv`` on the route's own grades)."""
    return f"{case_name(case.layout, case.gamma, case.route_grades)}.csv"


def write_case_csv(case: CaseResult, path: str | Path) -> None:
    """One row per sample, the columns of ``CSV_COLUMNS``, SI units."""
    write_columns(case.columns(), CSV_COLUMNS, path)


def summary_dict(results: PaperResults, figures: list[str] | None = None,
                 friction: float | None = None) -> dict:
    """The JSON record of a run: parameters, load model, column units, path, settings,
    cases with their verdicts, the claim."""
    params, path = results.params, results.path
    grades = route_grades(path)
    cases = []
    for c in results.cases:
        judged = c.judged if c.judged is not None else verdict_samples(c.trajectory, c.dynamics)
        entry = {"layout": c.layout.value, "gamma": gamma_value(c.gamma, grades), "csv": case_csv_name(c),
                 "wheel_loads": c.wheel_loads, "valid": c.valid, "reasons": c.verdict.reasons,
                 "findings": [f.as_dict() for f in c.verdict.findings], "checks": list(c.verdict.checks),
                 "samples": int(c.trajectory.t.size), "verdict_samples": int(judged["t"].size),
                 "duration": c.duration,
                 "round_trip_error_m": finite(c.round_trip_error), "end_error_m": c.end_error,
                 "peaks": c.peaks, "rms": c.rms, "energy_J": c.energy,
                 "friction_needed": {k: float(max(judged[k].max(), 0.0)) for k in ("mu1", "mu2")},
                 "least_load_N": {k: float(judged[k].min()) for k in ("N1", "N2", "N3")}}
        if c.gammas is not None:
            entry["gamma_per_sample"] = {"min": float(c.gammas.min()), "max": float(c.gammas.max()),
                                         "note": "a route segment's own gamma applies to its samples"}
        if c.round_trip is not None:
            rt = c.round_trip
            entry["round_trip"] = {"max_heading_error_rad": rt.max_heading_error,
                                   "reference_mismatch_p": finite(rt.reference_mismatch),
                                   "tol": rt.tol, "steps": rt.steps, "window_s": rt.window,
                                   "restarts_s": list(rt.restarts)}
        cases.append(entry)
    claim = results.claim()
    settings = results.settings.describe() | {"track_offset": results.track_offset} \
        | ({"gammas": None} if grades is not None else {})  # the route's grades, not one gamma
    wheel_loads = results.settings.wheel_loads
    record = {
        "tool": "twr-opt paper", "version": __version__,
        **params_record(params),
        "n0_derived": params.n0_derived,
        "wheel_loads": wheel_loads, "wheel_loads_text": LOAD_MODEL_TEXT[wheel_loads],
        "valid": all(c.valid for c in results.cases),
        "verdict_limits": {"friction": friction if friction is not None else "the ceiling",
                           "friction_note": "a route segment's own friction applies on its samples",
                           "friction_ceiling": FRICTION_CEILING, "lift_off_N": 0.0,
                           "round_trip_tol_m": ROUND_TRIP_TOL},
        "columns": {k: COLUMN_UNITS[k] for k in CSV_COLUMNS},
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
                  "comparisons": {q: [{"gamma": gamma_value(g, grades), "dragging": d, "propelling": p,
                                       "propelling_is": claim.verdict(d, p)} for g, d, p in rows]
                                  for q, rows in claim.comparisons.items()},
                  "line": claim.line()},
        "figures": figures or [],
    }
    if isinstance(path, Route):
        record["route"] = route_record(path)
        record["route_grades"] = None if grades is None else list(grades)
    return record


def write_results(results: PaperResults, out_dir: str | Path, figures: bool = True,
                  progress: Progress = quiet, friction: float | None = None) -> list[Path]:
    """Write every CSV, ``summary.json`` and (optionally) the figures into ``out_dir``.

    ``friction``: the coefficient the verdicts were judged against, if one was given.

    Returns the paths written, in ``out_dir``. All or nothing (``output.atomic.write_files``).
    """
    out_dir = check_out_dir(out_dir)
    csv_names = [case_csv_name(c) for c in results.cases]
    if len(set(csv_names)) != len(csv_names):
        raise ValueError("two cases share a file name (gammas too close): "
                         + ", ".join(sorted(n for n in set(csv_names) if csv_names.count(n) > 1)))
    clock = time.perf_counter()
    drawn = figure_set(results.cases) if figures else {}
    writers = {name: partial(write_case_csv, c) for c, name in zip(results.cases, csv_names, strict=True)}
    writers |= {name: partial(_save, fig) for name, fig in drawn.items()}
    if figures:
        routes = route_figure_writers(results.path, results.params, results.settings.layouts,
                                      results.settings.track_offset)
        writers |= routes
        drawn = {**drawn, **routes}
    writers["summary.json"] = partial(write_json, data=summary_dict(results, list(drawn), friction))
    written = write_files(out_dir, writers)
    if figures:
        progress(f"figures: {len(drawn)} PNG ({time.perf_counter() - clock:.2f} s with the data)")
    return written


def _save(fig, path: Path) -> None:
    save_figure(fig, path)  # looked up at call time: tests replace it

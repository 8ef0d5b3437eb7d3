"""The files and the table of ``twr-opt optimize``: a CSV and a figure per case, ``summary.json``.

Writing is all or nothing (``output.atomic.write_files``). A failed solve is
a *failed case* in ``summary.json`` (``success`` false, the solver's status
and which limit binds where), never a CSV nor a figure.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

from .. import __version__
from ..model.params import RobotParams
from ..paper.case import CSV_COLUMNS, CaseResult
from ..plots.optimal import optimal_figure, optimal_figure_name
from ..plots.paper import case_name, gamma_label, save_figure
from ..studies.optimization import CaseOutcome, OptimizeSettings
from .atomic import write_files
from .records import finite, params_record, write_columns, write_json

__all__ = ["check_case_names", "summary_dict", "write_outputs", "optimize_table"]


def check_case_names(gammas) -> None:
    """ValueError if two inclinations (rad) would give their cases one file name."""
    labels = [gamma_label(g) for g in gammas]
    if len(set(labels)) != len(labels):
        raise ValueError("inclinations too close to tell apart in file names: "
                         + ", ".join(f"{g!r}" for g in gammas))


def _paper_record(paper: CaseResult) -> dict:
    return {"duration": paper.duration, "effort_N2m2s": paper.effort, "peaks": paper.peaks}


def _case_record(outcome: CaseOutcome, csv: str | None, figure: str | None) -> dict:
    pr = outcome.profile
    return {"layout": outcome.layout.value, "gamma": outcome.gamma, "csv": csv,
            "success": bool(pr.success), "status": pr.status, "message": pr.message,
            "objective": finite(pr.objective), "duration": finite(pr.duration),
            "iterations": int(pr.iterations), "solve_time_s": float(pr.solve_time), "start": pr.start,
            "peaks": pr.peaks, "overshoot": pr.overshoot.as_dict(),
            "effort_N2m2s": finite(pr.effort),
            "model_error_Nm": finite(pr.model_error), "limits": pr.limits,
            "wait_s": {"start": float(pr.dwell[0]), "end": float(pr.dwell[1])},
            "figure": figure, "paper": _paper_record(outcome.paper)}


def summary_dict(params: RobotParams, settings: OptimizeSettings, outcomes: list[CaseOutcome],
                 build_times: dict, files: dict) -> dict:
    """The JSON record of a run; ``files[case name] = (csv, figure)`` (None where not written)."""
    path = settings.paper.path()
    d = params.l5 if settings.paper.track_offset is None else settings.paper.track_offset
    return {
        "tool": "twr-opt optimize", "version": __version__,
        "objective": settings.objective, "scheme": settings.scheme, "intervals": settings.intervals,
        "limits": settings.limits(), "duration_requested": settings.duration,
        **params_record(params),
        "track_offset": d,
        "path": {"spec": path.spec, "p_end": path.p_end},
        "build_time_s": build_times,
        "cases": [_case_record(o, *files[case_name(o.layout, o.gamma)]) for o in outcomes],
        "all_succeeded": all(o.profile.success for o in outcomes),
    }


def write_outputs(params: RobotParams, settings: OptimizeSettings, outcomes: list[CaseOutcome],
                  build_times: dict, out_dir: str | Path, figures: bool = True) -> list[Path]:
    """Every CSV (the histories on the solution grid, ``CSV_COLUMNS``), figure and
    ``summary.json`` into ``out_dir``, all or nothing; returns the paths."""
    writers, files = {}, {}
    for o in outcomes:
        name, csv, figure = case_name(o.layout, o.gamma), None, None
        if o.profile.success:
            csv = f"{name}.csv"
            writers[csv] = partial(write_columns, o.profile.histories, CSV_COLUMNS)
            if figures:
                figure = optimal_figure_name(o.layout, o.gamma)
                writers[figure] = partial(_write_figure, o)
        files[name] = (csv, figure)
    writers["summary.json"] = partial(write_json, data=summary_dict(params, settings, outcomes,
                                                                    build_times, files))
    return write_files(out_dir, writers)


def _write_figure(outcome: CaseOutcome, path: Path) -> None:
    save_figure(optimal_figure(outcome.profile, outcome.paper), path)


def optimize_table(outcomes: list[CaseOutcome]) -> str:
    """The layouts side by side, one block of rows per inclination; the failures below."""
    layouts = list(dict.fromkeys(o.layout for o in outcomes))
    gammas = list(dict.fromkeys(o.gamma for o in outcomes))
    by_key = {(o.layout, o.gamma): o for o in outcomes}
    width = 16

    def ok(fn):
        return lambda o: fn(o.profile) if o.profile.success else "-"

    quantities = [
        ("status", lambda o: "ok" if o.profile.success else "FAILED"),
        ("objective", ok(lambda p: f"{p.objective:.6g}")),
        ("T [s]", ok(lambda p: f"{p.duration:.4f}")),
        ("wait start/end [s]", ok(lambda p: f"{p.dwell[0]:.3f}/{p.dwell[1]:.3f}")),
        ("int M^2 dt [N^2 m^2 s]", ok(lambda p: f"{p.effort:.5g}")),
        ("|M1| max [N m]", ok(lambda p: f"{p.peaks['M1']:.4f}")),
        ("|M2| max [N m]", ok(lambda p: f"{p.peaks['M2']:.4f}")),
        ("|lam| max [N]", ok(lambda p: f"{max(p.peaks['lam1'], p.peaks['lam2']):.4f}")),
        ("overshoot M [N m]", ok(lambda p: f"{p.overshoot.torque:.2e}")),
        ("overshoot da [rad/s]", ok(lambda p: f"{p.overshoot.wheel_speed:.2e}")),
        ("iterations", lambda o: f"{o.profile.iterations}"),
        ("solve [ms]", lambda o: f"{o.profile.solve_time * 1e3:.0f} {o.profile.start.split()[-1]}"),
        ("paper T [s]", lambda o: f"{o.paper.duration:.4f}"),
        ("paper int M^2 dt", lambda o: f"{o.paper.effort:.5g}"),
    ]
    rows = [f"{'gamma[rad]':>10}  {'':<22}" + "".join(f"{x.value:>{width}}" for x in layouts)]
    for g in gammas:
        for i, (label, what) in enumerate(quantities):
            lead = f"{g:>10.6g}" if i == 0 else f"{'':>10}"
            cells = [by_key.get((x, g)) for x in layouts]
            rows.append(f"{lead}  {label:<22}" + "".join(f"{'-' if o is None else what(o):>{width}}"
                                                         for o in cells))
    for o in outcomes:
        if not o.profile.success:
            rows.append(f"FAILED {o.layout.value}, gamma = {o.gamma:.6g}: {o.profile.status}: "
                        f"{o.profile.message}")
    return "\n".join(rows)

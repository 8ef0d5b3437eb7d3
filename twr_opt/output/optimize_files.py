"""The files and the table of ``twr-opt optimize``: a CSV and a figure per case, ``summary.json``.

Writing is all or nothing (``output.atomic.write_files``). A failed solve is
a *failed case* in ``summary.json`` (``success`` false, the solver's status
and which limit binds where), never a CSV nor a figure. A solved case whose
verdict fails (``OptimalProfile.verdict``: a wheel lifts off, it slips, a
limit is exceeded between the nodes) is *invalid*: ``valid`` false with its
``reasons`` and ``findings`` in ``summary.json``, its CSV written for a look,
and its figure titled ``INVALID`` with the reasons in red, never drawn as if
it were fine.

Each CSV holds ``ocp.histories.HISTORY_COLUMNS`` on the solution grid,
with a drive ``drive.electrical.ELECTRICAL_COLUMNS`` (the drive's exact
model on the same samples), and ``quadrature_weight`` (s, ``case_columns``);
``summary.json`` gives the unit of every column
(``units``, from ``output.units``), the load model (``wheel_loads``), the
route as read (``route``), the drive as read (``drive``) and per case its
verdict, battery energy and the solves of its mesh.

On a route that sets the grade of every segment no single gamma applies
(``path.grade_label``): a case's files are named ``{layout}_route-grades.csv``
and ``optimal_{layout}_route-grades.png``, its ``gamma`` in ``summary.json``
is ``null``, and ``route_grades`` lists the grades (rad; ``null`` otherwise).
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np

from .. import __version__
from ..drive.electrical import ELECTRICAL_COLUMNS, electrical
from ..drive.params import DRIVE_FIELDS, DriveParams
from ..model.params import RobotParams
from ..ocp.histories import HISTORY_COLUMNS
from ..ocp.result import OptimalProfile
from ..ocp.spec import auto_scheme
from ..path.grade_label import gamma_value, grade_label, route_grades
from ..plots.optimal import optimal_figure, optimal_figure_name
from ..plots.paper import case_name, gamma_label, save_figure
from ..studies.optimization import CaseOutcome, OptimizeSettings
from ..util.quadrature import interpolatory_weights
from .atomic import write_files
from .records import finite, params_record, route_figure_writers, route_record, write_columns, write_json
from .units import OBJECTIVE_UNITS, column_units

__all__ = ["check_case_names", "summary_dict", "write_outputs", "optimize_table", "csv_columns",
           "case_columns", "history_weights", "drive_record", "INVALID_TITLE"]

INVALID_TITLE = "INVALID"


def check_case_names(gammas) -> None:
    """ValueError if two inclinations (rad) would give their cases one file name."""
    labels = [gamma_label(g) for g in gammas]
    if len(set(labels)) != len(labels):
        raise ValueError("inclinations too close to tell apart in file names: "
                         + ", ".join(f"{g!r}" for g in gammas))


def csv_columns(drive: DriveParams | None) -> tuple[str, ...]:
    """The columns of a case's CSV: the histories, the drive's electrical side with one, and
    each sample's quadrature weight (s)."""
    return HISTORY_COLUMNS + (ELECTRICAL_COLUMNS if drive is not None else ()) + ("quadrature_weight",)


def case_columns(profile: OptimalProfile) -> dict:
    """The CSV columns of a solved profile (arrays on its solution grid), with
    ``quadrature_weight`` (``history_weights``): ``sum(quadrature_weight * y)`` is ``int y dt``
    as the optimiser integrates it (a trapezoid over the rows missed its int M^2 dt on the slope
    by 0.02 % on radau-3 to 1.1 % on the trapezoidal scheme, whose wait it smeared)."""
    h = profile.histories
    weights = {"quadrature_weight": history_weights(profile)}
    if profile.drive is None:
        return h | weights
    return h | electrical(profile.drive, h["t"], h["dalpha1"], h["dalpha2"], h["ddalpha1"], h["ddalpha2"],
                          h["M1"], h["M2"]) | weights


def history_weights(profile: OptimalProfile) -> np.ndarray:
    """The quadrature weight (s) of each row of ``profile.histories``: the motion's intervals
    by the polynomial through their rows (``util.quadrature.interpolatory_weights``), a wait
    at rest on its row at the path's end (the torques jump where the motion sets off)."""
    t, (wait_start, wait_end) = profile.histories["t"], profile.dwell
    moving = (t >= profile.node_times[0]) & (t <= profile.node_times[-1])
    w = np.zeros(t.size)
    w[moving] = interpolatory_weights(t[moving], profile.node_times)
    w[0] += wait_start
    w[-1] += wait_end
    return w


def drive_record(drive: DriveParams | None) -> dict | None:
    """The drive as read (SI units of ``DriveParams``), None without one."""
    if drive is None:
        return None
    return {"name": drive.name} | {k: getattr(drive, k) for k in DRIVE_FIELDS}


def _paper_record(outcome: CaseOutcome) -> dict:
    """The paper's motion on the same path: by the model of the optimisation (to compare
    with), and as the paper computes it (its wheel loads, eqs. 18/24)."""
    paper = outcome.paper
    same = outcome.reference or {"duration": paper.duration, "effort_N2m2s": paper.effort,
                                 "peaks": paper.peaks, "wheel_loads": "paper"}
    return same | {"paper_wheel_loads": {"effort_N2m2s": paper.effort, "peaks": paper.peaks}}


def _case_record(outcome: CaseOutcome, csv: str | None, figure: str | None) -> dict:
    pr = outcome.profile
    verdict = pr.verdict.as_dict()
    return {"layout": outcome.layout.value, "gamma": gamma_value(outcome.gamma, outcome.paper.route_grades),
            "csv": csv, "success": bool(pr.success), "valid": bool(pr.valid),
            "reasons": verdict["reasons"] if pr.success else [f"{pr.status}: {pr.message}"],
            "findings": verdict["findings"], "checks": verdict["checks"],
            "status": pr.status, "message": pr.message,
            "objective": finite(pr.objective), "duration": finite(pr.duration),
            "battery_energy_J": finite(pr.battery_energy) if pr.drive is not None else None,
            "drive_smoothing_W": finite(pr.drive_eps) if pr.drive is not None else None,
            "iterations": sum(r["iterations"] for r in outcome.rounds) if outcome.rounds
            else int(pr.iterations),
            "solve_time_s": sum(r["solve_time_s"] for r in outcome.rounds) if outcome.rounds
            else float(pr.solve_time), "start": pr.start,
            "wall_time_s": float(outcome.wall_time),
            "mesh": {"intervals": int(pr.intervals), "solves": list(outcome.rounds)},
            "peaks": pr.peaks, "overshoot": pr.overshoot.as_dict(),
            "effort_N2m2s": finite(pr.effort),
            "model_error_Nm": finite(pr.model_error), "limits": pr.limits,
            "wait_s": {"start": float(pr.dwell[0]), "end": float(pr.dwell[1])},
            "figure": figure, "paper": _paper_record(outcome)}


def summary_dict(params: RobotParams, settings: OptimizeSettings, outcomes: list[CaseOutcome],
                 build_times: dict, files: dict) -> dict:
    """The JSON record of a run; ``files[case name] = (csv, figure)`` (None where not written)."""
    path = settings.path()
    grades = route_grades(path)
    d = params.l5 if settings.paper.track_offset is None else settings.paper.track_offset
    columns = csv_columns(settings.drive)
    return {
        "tool": "twr-opt optimize", "version": __version__,
        "objective": settings.objective, "objective_unit": OBJECTIVE_UNITS[settings.objective],
        "scheme": auto_scheme(settings.objective, settings.scheme), "mesh": settings.mesh,
        "intervals": settings.intervals, "resolution_per_m": settings.resolution,
        "limits": settings.limits(), "problem_limits": list(settings.problem_limits),
        "duration_requested": settings.duration, "wheel_loads": settings.wheel_loads,
        **params_record(params),
        "track_offset": d,
        "route": route_record(path),
        "route_grades": None if grades is None else list(grades),
        "path": {"spec": path.spec, "p_end": path.p_end},
        "drive": drive_record(settings.drive), "rms_current": settings.rms_current,
        "columns": list(columns), "units": column_units(columns),
        "build_time_s": build_times,
        "cases": [_case_record(o, *files[case_name(o.layout, o.gamma, grades)]) for o in outcomes],
        "all_succeeded": all(o.profile.success for o in outcomes),
        "all_valid": all(o.profile.valid for o in outcomes),
    }


def write_outputs(params: RobotParams, settings: OptimizeSettings, outcomes: list[CaseOutcome],
                  build_times: dict, out_dir: str | Path, figures: bool = True) -> list[Path]:
    """Every CSV (``csv_columns``), figure and ``summary.json`` into ``out_dir``,
    all or nothing; returns the paths."""
    writers, files = {}, {}
    columns = csv_columns(settings.drive)
    grades = route_grades(settings.path())
    for o in outcomes:
        name, csv, figure = case_name(o.layout, o.gamma, grades), None, None
        if o.profile.success:
            csv = f"{name}.csv"
            writers[csv] = partial(write_columns, case_columns(o.profile), columns)
            if figures:
                figure = optimal_figure_name(o.layout, o.gamma, grades)
                writers[figure] = partial(_write_figure, o)
        files[name] = (csv, figure)
    if figures:
        writers |= route_figure_writers(settings.path(), params, settings.paper.layouts,
                                        settings.paper.track_offset)
    writers["summary.json"] = partial(write_json, data=summary_dict(params, settings, outcomes,
                                                                    build_times, files))
    return write_files(out_dir, writers)


def _write_figure(outcome: CaseOutcome, path: Path) -> None:
    profile = outcome.profile
    if profile.valid:
        save_figure(optimal_figure(profile, outcome.paper), path)
        return
    reasons = "\n".join(r if len(r) <= 150 else r[:147] + "..." for r in profile.verdict.reasons[:4])
    fig = optimal_figure(profile, outcome.paper)
    fig.suptitle(f"{INVALID_TITLE}: {profile.objective_name}, {outcome.layout.value}, "
                 f"{grade_label(outcome.gamma, outcome.paper.route_grades)}, not to be trusted\n{reasons}",
                 color="red", fontsize=8, fontweight="bold")
    fig.subplots_adjust(top=0.80)
    save_figure(fig, path)


def optimize_table(outcomes: list[CaseOutcome]) -> str:
    """The layouts side by side, one block of rows per inclination; the failures and
    the reasons of the invalid results below."""
    layouts = list(dict.fromkeys(o.layout for o in outcomes))
    gammas = list(dict.fromkeys(o.gamma for o in outcomes))
    by_key = {(o.layout, o.gamma): o for o in outcomes}
    grades = outcomes[0].paper.route_grades if outcomes else None
    width = 16
    drive = any(o.profile.drive is not None for o in outcomes)

    def ok(fn):
        return lambda o: fn(o.profile) if o.profile.success else "-"

    quantities = [
        ("status", lambda o: "ok" if o.profile.success else "FAILED"),
        ("valid", lambda o: "yes" if o.profile.valid else "NO"),
        ("objective", ok(lambda p: f"{p.objective:.6g}")),
        ("T [s]", ok(lambda p: f"{p.duration:.4f}")),
        ("wait start/end [s]", ok(lambda p: f"{p.dwell[0]:.3f}/{p.dwell[1]:.3f}")),
        ("int M^2 dt [N^2 m^2 s]", ok(lambda p: f"{p.effort:.5g}")),
        ("|M1| max [N m]", ok(lambda p: f"{p.peaks['M1']:.4f}")),
        ("|M2| max [N m]", ok(lambda p: f"{p.peaks['M2']:.4f}")),
        ("|lam| max [N]", ok(lambda p: f"{max(p.peaks['lam1'], p.peaks['lam2']):.4f}")),
        ("min N1/N2/N3 [N]", ok(lambda p: "/".join(f"{p.histories[k].min():.3g}"
                                                    for k in ("N1", "N2", "N3")))),
        ("max mu1/mu2 [-]", ok(lambda p: f"{p.histories['mu1'].max():.3f}/{p.histories['mu2'].max():.3f}")),
        ("overshoot M [N m]", ok(lambda p: f"{p.overshoot.torque:.2e}")),
        ("overshoot da [rad/s]", ok(lambda p: f"{p.overshoot.wheel_speed:.2e}")),
        *([("battery energy [J]", ok(lambda p: f"{p.battery_energy:.4g}"))] if drive else []),
        ("N (final)", lambda o: f"{o.profile.intervals}"),
        ("iterations", lambda o: f"{o.profile.iterations}"),
        ("solve [ms]", lambda o: f"{o.profile.solve_time * 1e3:.0f} {o.profile.start.split()[-1]}"),
        ("paper T [s]", lambda o: f"{o.paper.duration:.4f}"),
        ("paper int M^2 dt", lambda o: f"{o.reference.get('effort_N2m2s', o.paper.effort):.5g}"),
    ]
    rows = [f"{'gamma[rad]':>10}  {'':<22}" + "".join(f"{x.value:>{width}}" for x in layouts)]
    for g in gammas:
        for i, (label, what) in enumerate(quantities):
            lead = f"{grade_label(g, grades, '{rad:.6g}', 'cell'):>10}" if i == 0 else f"{'':>10}"
            cells = [by_key.get((x, g)) for x in layouts]
            rows.append(f"{lead}  {label:<22}" + "".join(f"{'-' if o is None else what(o):>{width}}"
                                                         for o in cells))
    for o in outcomes:
        if not o.profile.success:
            rows.append(f"FAILED {o.layout.value}, {grade_label(o.gamma, grades, 'gamma = {rad:.6g}')}: "
                        f"{o.profile.status}: {o.profile.message}")
        elif not o.profile.valid:
            rows.append(f"INVALID {o.layout.value}, {grade_label(o.gamma, grades, 'gamma = {rad:.6g}')}: "
                        + "; ".join(o.profile.verdict.reasons))
    return "\n".join(rows)

"""The comparison report: ``report.md``, its figures, and the data behind every number.

``write_report`` writes, all or nothing (``output.write_files``):

- ``report.md``: the setup, the comparison table, which layout does better,
  findings, the figures, solver notes and a list of the files;
- ``comparison.csv``: one row per run, every figure of merit at full precision
  (the table and ``summary.png`` are drawn from it);
- ``comparison.json``: the same rows plus the settings, the parameters, the
  solver records, the layout differences, the paper's claim and the findings;
- one CSV of samples per run (``{layout}_gamma_{g}_{profile}.csv``, the
  columns of ``compare.SAMPLE_COLUMNS``): every figure of merit of that run is
  ``max`` or ``sum(w * ...)`` over its rows, and ``profiles_*.png`` plot them;
- ``profiles_{layout}_gamma_{g}.png`` and ``summary.png``.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import __version__
from ..model.params import PARAM_NAMES, RobotParams
from ..plots.comparison import profiles_figure, profiles_figure_name, summary_figure
from ..plots.paper import gamma_label, save_figure
from ..studies.comparison import LAYOUT_QUANTITIES, PROFILES, SAMPLE_COLUMNS, Comparison, ProfileRun
from .paper_files import write_files

__all__ = ["TABLE_COLUMNS", "table_cells", "format_table", "markdown_table", "findings", "run_csv_name",
           "report_json", "render_markdown", "write_report", "CSV_FIELDS"]

# (key of Comparison.rows(), text header, unit, markdown header, format)
TABLE_COLUMNS = (
    ("layout", "layout", "", "layout", "{}"),
    ("gamma_deg", "gamma", "[deg]", "γ [deg]", "{:.4g}"),
    ("profile", "profile", "", "profile", "{}"),
    ("duration", "T", "[s]", "T [s]", "{:.3f}"),
    ("peak_M1", "|M1|max", "[N m]", "max \\|M1\\| [N m]", "{:.4f}"),
    ("peak_M2", "|M2|max", "[N m]", "max \\|M2\\| [N m]", "{:.4f}"),
    ("rms_M1", "M1rms", "[N m]", "RMS M1 [N m]", "{:.4f}"),
    ("rms_M2", "M2rms", "[N m]", "RMS M2 [N m]", "{:.4f}"),
    ("peak_lambda", "|lam|max", "[N]", "max \\|λ\\| [N]", "{:.3f}"),
    ("peak_wheel_speed", "|dalp|max", "[rad/s]", "max \\|dα_i\\| [rad/s]", "{:.3f}"),
    ("energy", "energy", "[J]", "energy [J]", "{:.3f}"),
    ("effort", "int M^2", "[N2m2s]", "∫(M1²+M2²)dt [N² m² s]", "{:.4f}"),
    ("saving", "saving", "[%]", "saving [%]", "{:+.1f}"),
    ("friction_needed", "mu_req", "[-]", "μ needed", "{:.3f}"),
)
_WIDTHS = (10, 6, 10, 7, 8, 8, 7, 7, 9, 9, 8, 8, 7, 7)
#: Columns of ``comparison.csv``.
CSV_FIELDS = ("layout", "gamma", "gamma_deg", "profile", "success", "status", "duration", "peak_M1",
              "peak_M2", "rms_M1", "rms_M2", "peak_lambda", "peak_wheel_speed", "energy", "effort",
              "friction_needed", "peak_torque", "rms_torque", "saving", "objective")
_LABELS = {"duration": "T", "peak_torque": "peak torque", "rms_torque": "RMS torque",
           "peak_lambda": "peak \\|λ\\|", "peak_wheel_speed": "peak wheel speed", "effort": "∫(M1²+M2²)dt",
           "energy": "energy", "friction_needed": "μ needed"}


def _cell(key: str, fmt: str, value) -> str:
    if value is None:
        return "-"
    if key == "saving":
        return fmt.format(100 * value)
    return fmt.format(value)


def table_cells(comparison: Comparison) -> list[list[str]]:
    """The table as text cells, one list per run (``TABLE_COLUMNS``); a failed
    run has its status in the ``T`` column and ``-`` after it."""
    out = []
    for row in comparison.rows():
        cells = [_cell(key, fmt, row[key]) for key, _, _, _, fmt in TABLE_COLUMNS]
        if not row["success"]:
            cells[3] = f"FAILED:{row['status']}"
        out.append(cells)
    return out


def format_table(comparison: Comparison) -> str:
    """The comparison table as printed by ``twr-opt compare`` (fixed width)."""
    def line(cells):
        return " ".join(c.ljust(w) if i < 3 else c.rjust(w)
                        for i, (c, w) in enumerate(zip(cells, _WIDTHS, strict=True))).rstrip()

    lines = [line([c[1] for c in TABLE_COLUMNS]), line([c[2] for c in TABLE_COLUMNS])]
    lines += [line(cells) for cells in table_cells(comparison)]
    return "\n".join(lines)


def markdown_table(comparison: Comparison) -> str:
    """The comparison table in Markdown, the same cells as ``format_table``."""
    head = [c[3] for c in TABLE_COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" if i < 3 else "---:"
                                                            for i in range(len(head))) + "|"]
    lines += ["| " + " | ".join(cells) + " |" for cells in table_cells(comparison)]
    return "\n".join(lines)


def _verdict(diff: float) -> str:
    """Which layout has the lower value, from ``(propelling - dragging)/dragging``."""
    if not math.isfinite(diff):
        return "-"
    if abs(diff) < 5e-4:
        return "equal"
    if diff > 0:
        return f"dragging, {100 * diff / (1 + diff):.1f}% lower"
    return f"propelling, {-100 * diff:.1f}% lower"


def differences_table(comparison: Comparison) -> str:
    """Markdown: per inclination and profile, the layout with the lower value of each quantity."""
    head = ["γ [deg]", "profile"] + [_LABELS[q] for q in LAYOUT_QUANTITIES]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for d in comparison.layout_differences():
        lines.append("| " + " | ".join([f"{math.degrees(d['gamma']):.4g}", d["profile"]]
                                       + [_verdict(d[q]) for q in LAYOUT_QUANTITIES]) + " |")
    return "\n".join(lines)


def _pair(comparison: Comparison, gamma: float, profile: str, attr: str, fmt: str) -> str:
    values = []
    for layout in comparison.settings.layouts:
        run = comparison.run(layout, gamma, profile)
        values.append(fmt.format(getattr(run.figures, attr)) if run.success else "failed")
    return " / ".join(values)


def findings(comparison: Comparison) -> list[str]:
    """What the numbers say, one sentence each (computed, nothing assumed)."""
    out = []
    layouts = " / ".join(x.value for x in comparison.settings.layouts)
    settings = comparison.settings
    for gamma in settings.gammas:
        g = f"At γ = {math.degrees(gamma):.4g}°"
        savings = []
        for layout in settings.layouts:
            run = comparison.run(layout, gamma, "min-torque")
            savings.append("failed" if not run.success else f"{100 * comparison.saving(run):.1f}%")
        out.append(f"{g} the min-torque profile, in the paper's time "
                   f"({_pair(comparison, gamma, 'paper', 'duration', '{:.2f}')} s), lowers ∫(M1²+M2²)dt "
                   f"by {' / '.join(savings)} ({layouts}) against the paper's motion; its peak torque is "
                   f"{_pair(comparison, gamma, 'min-torque', 'peak_M1', '{:.3f}')} N m (M1) against "
                   f"{_pair(comparison, gamma, 'paper', 'peak_M1', '{:.3f}')} N m for the paper's motion.")
        waits = [comparison.run(layout, gamma, "min-torque") for layout in settings.layouts]
        waits = [(run.layout.value, run.optimal.dwell) for run in waits if run.success]
        if any(sum(w) > 1e-2 for _, w in waits):
            out.append(f"{g} the min-torque profile waits at rest before it moves: "
                       + ", ".join(f"{name} {w[0]:.2f} s at the start and {w[1]:.2f} s at the end"
                                   for name, w in waits)
                       + " (holding the robot there costs less than spreading the motion over the "
                         "whole time).")
        out.append(f"{g} the min-time profile (|M_i| ≤ {settings.torque_limit:g} N m, "
                   f"|dα_i| ≤ {settings.wheel_speed_limit:g} rad/s) takes "
                   f"{_pair(comparison, gamma, 'min-time', 'duration', '{:.3f}')} s ({layouts}) and needs "
                   "a friction coefficient of "
                   f"{_pair(comparison, gamma, 'min-time', 'friction_needed', '{:.2f}')} to roll without "
                   f"slipping, against {_pair(comparison, gamma, 'paper', 'friction_needed', '{:.2f}')} "
                   "for the paper's motion.")
    spreads = []
    for layout in settings.layouts:
        for gamma in settings.gammas:
            energies = [comparison.run(layout, gamma, p).figures.energy for p in PROFILES
                        if comparison.run(layout, gamma, p).success]
            if len(energies) > 1:
                spreads.append((max(energies) - min(energies)) / abs(np.mean(energies)))
    if spreads:
        worst = max(spreads)
        if worst < 1e-4:
            out.append(f"The mechanical work ∫(M1 dα1 + M2 dα2)dt is the same for the three profiles of a "
                       f"layout and inclination (largest relative spread {worst:.1e}): in this model the "
                       "wheel loads depend on the position on the path, not on the accelerations, so the "
                       "work is the climb plus the rolling resistance along the path, whatever the speed "
                       "profile. ∫(M1²+M2²)dt (a proxy of the motors' copper losses) is the energy figure "
                       "that tells the profiles apart.")
        else:
            out.append(f"The mechanical work differs between the profiles by up to {100 * worst:.2f}%.")
    for run in comparison.runs:
        if run.profile != "min-time" or not run.success:
            continue
        over = run.optimal.overshoot
        if over.torque > 1e-6 or over.wheel_speed > 1e-6:
            out.append(f"{run.layout.value}, γ = {math.degrees(run.gamma):.4g}°, min-time: the limits hold "
                       f"at the collocation points; between them the profile exceeds the torque limit by "
                       f"{over.torque:.3g} N m ({100 * over.torque / settings.torque_limit:.1f}%) and the "
                       f"wheel-speed limit by {over.wheel_speed:.3g} rad/s (dense sampling; the table's "
                       "peaks include it).")
    # The min-torque optimum is smooth: its jumps are discretisation, not switches (min-time has those).
    jumps = [(run.torque_jump, run) for run in comparison.runs
             if run.success and run.profile == "min-torque" and run.torque_jump]
    if jumps and max(j for j, _ in jumps) > 1e-3:
        value, run = max(jumps, key=lambda x: x[0])
        out.append(f"The torques of the min-torque profiles, smooth at the optimum, jump at the collocation "
                   f"interval boundaries by up to {value:.3g} N m ({run.layout.value}, "
                   f"γ = {math.degrees(run.gamma):.4g}°; {settings.scheme}'s states meet only in value "
                   "there): their peaks carry a discretisation error of that order, which more "
                   "intervals shrink (--intervals).")
    mu = [(run.figures.friction_needed, run) for run in comparison.runs if run.success]
    if mu:
        value, run = max(mu, key=lambda x: x[0])
        out.append(f"For every run to roll without slipping the friction coefficient must be at least "
                   f"{value:.2f}, set by {run.layout.value} at γ = {math.degrees(run.gamma):.4g}°, "
                   f"{run.profile}.")
    out.append(comparison.paper.claim().line() + ".")
    failed = comparison.failures
    out.append("Every solve converged." if not failed else
               "Failed solves (no numbers reported): " + "; ".join(
                   f"{r.layout.value}, γ = {math.degrees(r.gamma):.4g}°, {r.profile}: {r.status} "
                   f"({r.optimal.message})" for r in failed))
    return out


def run_csv_name(run: ProfileRun) -> str:
    """``dragging_gamma_7.5deg_min-time.csv``."""
    return f"{run.layout.value}_gamma_{gamma_label(run.gamma)}_{run.profile}.csv"


def _solver_record(run: ProfileRun) -> dict:
    if run.optimal is None:
        case = run.case
        return {"kind": "inverse kinematics and dynamics", "samples": int(case.trajectory.t.size),
                "round_trip_error_m": case.round_trip_error, "end_error_m": case.end_error}
    o = run.optimal
    record = {"kind": f"{o.objective_name}, {o.scheme}, N = {o.intervals}", "success": o.success,
              "status": o.status, "message": o.message, "iterations": o.iterations,
              "solve_time_s": o.solve_time, "attempts": list(run.attempts), "limits": o.limits}
    if o.success:
        record |= {"objective": o.objective, "duration_s": o.duration,
                   "effort_solver_quadrature": o.effort, "model_error_Nm": o.model_error,
                   "wait_s": {"start": o.dwell[0], "end": o.dwell[1]},
                   "overshoot": o.overshoot.as_dict(), "samples": int(run.samples["t"].size),
                   "torque_jump_Nm": run.torque_jump}
    return record


def _json_value(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def report_json(comparison: Comparison, figures: dict[str, dict], files: list[str]) -> dict:
    """The JSON record of a comparison."""
    params = comparison.params
    paper = comparison.paper
    runs = []
    for run in comparison.runs:
        runs.append({"layout": run.layout.value, "gamma": run.gamma, "profile": run.profile,
                     "csv": run_csv_name(run) if run.success else None, "success": run.success,
                     "figures": run.figures.as_dict() if run.success else None,
                     "saving": comparison.saving(run), "solver": _solver_record(run)})
    rows = [{k: _json_value(v) for k, v in row.items()} for row in comparison.rows()]
    for run in runs:
        if run["figures"]:
            run["figures"] = {k: _json_value(v) for k, v in run["figures"].items()}
    claim = paper.claim()
    return {
        "tool": "twr-opt compare", "version": __version__,
        "params": {name: getattr(params, name) for name in PARAM_NAMES},
        "n0": "derived" if params.n0_derived else "table",
        "settings": comparison.settings.describe(),
        "paper_settings": paper.settings.describe() | {"track_offset": paper.track_offset},
        "path": {"spec": paper.path.spec, "p_end": paper.path.p_end, "length_m": paper.path.arc_length()},
        "columns": {"samples": list(SAMPLE_COLUMNS), "comparison_csv": list(CSV_FIELDS)},
        "rows": rows,
        "runs": runs,
        "layout_differences": [{k: _json_value(v) for k, v in d.items()}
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
    for layout in comparison.settings.layouts:
        for gamma in comparison.settings.gammas:
            runs = [comparison.run(layout, gamma, p) for p in PROFILES]
            captions[profiles_figure_name(layout, gamma)] = {
                "caption": f"{layout.value}, γ = {math.degrees(gamma):.4g}°: speed of A, driving torques "
                           "and the friction coefficient needed, the paper's motion against the "
                           "min-torque and min-time profiles, over the position x_H of the tracked point.",
                "data": [run_csv_name(r) for r in runs if r.success]}
    captions["summary.png"] = {"caption": "The figures of merit of every run, dragging against propelling.",
                               "data": ["comparison.csv"]}
    return captions


def _path_text(paper) -> str:
    spec = paper.path.spec
    if spec.get("type") != "paper":
        return "a custom path"
    return (f"one period of y = {spec['amplitude']:g} sin(2π x / {spec['period']:g}) between tangent lines "
            f"of {spec['lead_in']:g} m and {spec['lead_out']:g} m")


def _overrides(params: RobotParams) -> str:
    table = RobotParams.paper()
    changed = [f"{n} = {getattr(params, n):g} {params.unit(n)}".rstrip() for n in PARAM_NAMES
               if not (n == "N0" and params.n0_derived) and getattr(params, n) != getattr(table, n)]
    return f" with {', '.join(changed)}" if changed else ""


def render_markdown(comparison: Comparison, figures: dict[str, dict], files: list[str]) -> str:
    """The text of ``report.md``."""
    s, params, paper = comparison.settings, comparison.params, comparison.paper
    n0 = ("derived from the masses and g" if params.n0_derived
          else f"the table's {params.N0:g} N (made with g = 10), g = {params.g:g} in the gravity terms")
    lines = [
        "# Dragging vs propelling: the paper's motion against optimal velocity profiles",
        "",
        "Which layout of the two-wheeled robot (Noga: the *dragging* system, centre of mass behind the "
        "drive axle, or the *propelling* system, ahead of it) needs less torque, less effort, less grip, "
        "and how much time and effort an optimal velocity profile saves over the paper's prescribed motion, "
        "on the paper's path, on a slope and on the level.",
        "",
        "## Setup",
        "",
        f"- Path: {_path_text(paper)}, {paper.path.arc_length():.4g} m long; the tracked point H is "
        f"d = {paper.track_offset:g} m ahead of the axle.",
        f"- Robot: the paper's table{_overrides(params)}; N0: {n0}.",
        f"- *paper*: the paper's motion (take-off {paper.settings.take_off:g} s, "
        f"{paper.settings.speed:g} m/s, braking {paper.settings.braking:g} s), inverse kinematics and "
        f"dynamics on {s.samples} samples"
        f"{', checked by a forward-dynamics round trip' if s.round_trip else ''}.",
        f"- *min-torque*: min ∫(M1²+M2²)dt in the paper's time T; *min-time*: min T under |M_i| ≤ "
        f"{s.torque_limit:g} N m and |dα_i| ≤ {s.wheel_speed_limit:g} rad/s. Both rest to rest, "
        f"{s.scheme} collocation, N = {s.intervals} intervals, IPOPT; one problem per layout and objective, "
        "re-solved warm across the inclinations.",
        f"- Figures of merit from the time histories: peaks over every sample, integrals by Simpson's rule "
        f"(paper) or {s.quadrature_points} Gauss-Legendre points per collocation interval (optimal); "
        "*energy* is ∫(M1 dα1 + M2 dα2)dt, *saving* is 1 − ∫(M1²+M2²)dt / that of the paper's motion, "
        "*μ needed* is max |λ|/(N1+N2).",
        "",
        "## Comparison",
        "",
        markdown_table(comparison),
        "",
        "## Which layout does better",
        "",
        "Lower is better for every quantity (the shorter time, for min-time).",
        "",
        differences_table(comparison),
        "",
        "## Findings",
        "",
    ]
    lines += [f"- {f}" for f in findings(comparison)]
    lines += ["", "## Figures", ""]
    for name, info in figures.items():
        lines += [f"![{info['caption']}]({name})", "",
                  f"*{info['caption']}* Data: {', '.join(f'`{d}`' for d in info['data'])}.", ""]
    lines += ["## Solver notes", "",
              "| layout | γ [deg] | profile | status | iterations | solve [ms] | start | objective | "
              "∫(M1²+M2²)dt, solver's quadrature | model error [N m] | wait at start/end [s] |",
              "|---|---|---|---|---:|---:|---|---:|---:|---:|---:|"]
    for run in comparison.runs:
        if run.optimal is None:
            continue
        o = run.optimal
        numbers = (f"{o.objective:.6g} | {o.effort:.6g} | {o.model_error:.2e} | "
                   f"{o.dwell[0]:.3f} / {o.dwell[1]:.3f}" if o.success else "- | - | - | -")
        lines.append(f"| {run.layout.value} | {math.degrees(run.gamma):.4g} | {run.profile} | {o.status} | "
                     f"{o.iterations} | {1e3 * o.solve_time:.0f} | {' then '.join(run.attempts)} | "
                     f"{numbers} |")
    rt = [c.round_trip_error for c in paper.cases if c.round_trip_error is not None]
    if rt:
        lines += ["", f"Round trip of the paper's case: H stays within {max(rt):.2e} m of the path."]
    builds = ", ".join(f"{k} {v:.2f} s" for k, v in comparison.build_times.items())
    lines += ["", f"Problem builds: {builds}. Computed in {comparison.wall_time:.1f} s.", "",
              "## Files", "",
              "- `comparison.csv`: one row per run, the figures of merit at full precision.",
              "- `comparison.json`: the same, with the settings, parameters, solver records, layout "
              "differences and findings.",
              "- One CSV of samples per run, columns " + ", ".join(f"`{c}`" for c in SAMPLE_COLUMNS)
              + " (SI units): each figure of merit is a maximum over the rows or a sum of `w` (s) times "
              "the integrand: " + ", ".join(f"`{f}`" for f in files if f.endswith(".csv")
                                            and f != "comparison.csv") + ".",
              "", f"Written by twr-opt {__version__} (`twr-opt compare`).", ""]
    return "\n".join(lines)


def _write_samples(run: ProfileRun, path: Path) -> None:
    data = np.column_stack([run.samples[k] for k in SAMPLE_COLUMNS])
    np.savetxt(path, data, delimiter=",", header=",".join(SAMPLE_COLUMNS), comments="", fmt="%.17g")


def _write_rows(comparison: Comparison, path: Path) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        writer.writeheader()
        for row in comparison.rows():
            writer.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v)
                             for k, v in row.items()})


def _quiet(_: str) -> None:
    pass


def write_report(comparison: Comparison, out_dir: str | Path,
                 progress: Callable[[str], None] = _quiet) -> list[Path]:
    """Write the report into ``out_dir`` (module notes), all or nothing; returns the paths."""
    clock = time.perf_counter()
    writers: dict[str, Callable[[Path], None]] = {}
    for run in comparison.runs:
        if run.success:
            writers[run_csv_name(run)] = lambda path, run=run: _write_samples(run, path)
    writers["comparison.csv"] = lambda path: _write_rows(comparison, path)
    figures = _figure_captions(comparison)
    for layout in comparison.settings.layouts:
        for gamma in comparison.settings.gammas:
            writers[profiles_figure_name(layout, gamma)] = (
                lambda path, layout=layout, gamma=gamma:
                save_figure(profiles_figure(comparison, layout, gamma), path))
    writers["summary.png"] = lambda path: save_figure(
        summary_figure([r for r in comparison.rows() if r["success"]]), path)
    files = list(writers) + ["comparison.json", "report.md"]
    writers["comparison.json"] = lambda path: path.write_text(
        json.dumps(report_json(comparison, figures, files), indent=2, allow_nan=False) + "\n")
    writers["report.md"] = lambda path: path.write_text(render_markdown(comparison, figures, files))
    written = write_files(out_dir, writers)
    progress(f"report: {len(written)} files ({time.perf_counter() - clock:.2f} s)")
    return written

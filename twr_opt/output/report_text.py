"""The text of the comparison report: its tables, its findings, ``report.md``.

Every sentence and cell is computed from a ``Comparison``, nothing assumed;
``report.py`` writes the files.
"""

from __future__ import annotations

import math

import numpy as np

from .. import __version__
from ..model.params import PARAM_NAMES, RobotParams
from ..studies.comparison import LAYOUT_QUANTITIES, PROFILES, Comparison
from ..studies.metrics import SAMPLE_COLUMNS
from .records import N0_SOURCES

__all__ = ["TABLE_COLUMNS", "table_cells", "comparison_table", "markdown_table", "differences_table",
           "findings", "render_markdown"]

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


def comparison_table(comparison: Comparison) -> str:
    """The comparison table as printed by ``twr-opt compare`` (fixed width)."""
    def line(cells):
        return " ".join(c.ljust(w) if i < 3 else c.rjust(w)
                        for i, (c, w) in enumerate(zip(cells, _WIDTHS, strict=True))).rstrip()

    lines = [line([c[1] for c in TABLE_COLUMNS]), line([c[2] for c in TABLE_COLUMNS])]
    lines += [line(cells) for cells in table_cells(comparison)]
    return "\n".join(lines)


def markdown_table(comparison: Comparison) -> str:
    """The comparison table in Markdown, the same cells as ``comparison_table``."""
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


def _path_text(paper) -> str:
    spec = paper.path.spec
    if spec.get("type") != "paper":
        return "a custom path"
    return (f"one period of y = {spec['amplitude']:g} sin(2π x / {spec['period']:g}) between tangent lines "
            f"of {spec['lead_in']:g} m and {spec['lead_out']:g} m")


def _overrides(params: RobotParams) -> str:
    table = RobotParams.paper()
    changed = [f"{n} = {getattr(params, n):g} {params.unit(n)}".rstrip() for n in PARAM_NAMES
               if not (n == "N0" and params.n0_mode != "set") and getattr(params, n) != getattr(table, n)]
    return f" with {', '.join(changed)}" if changed else ""


def render_markdown(comparison: Comparison, figures: dict[str, dict], files: list[str]) -> str:
    """The text of ``report.md``."""
    s, params, paper = comparison.settings, comparison.params, comparison.paper
    n0 = f"{params.N0:g} N, {N0_SOURCES[params.n0_mode]}; g = {params.g:g} in the gravity terms"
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
                     f"{o.iterations} | {1e3 * o.solve_time:.0f} | {o.start} | "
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

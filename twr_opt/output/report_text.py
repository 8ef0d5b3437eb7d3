"""The text of the comparison report: its tables, its findings, ``report.md``.

Every sentence and cell is computed from a ``Comparison``, nothing assumed;
``report.py`` writes the files.
"""

from __future__ import annotations

import math

import numpy as np

from .. import __version__
from ..paper.case import LOAD_MODEL_TEXT
from ..path.grade_label import grade_label, route_grades
from ..studies.comparison import LAYOUT_QUANTITIES, PROFILES, Comparison
from .records import N0_SOURCES
from .report_setup import grades_lines, overrides, path_text

__all__ = ["TABLE_COLUMNS", "table_cells", "comparison_table", "markdown_table", "differences_table",
           "traction_table", "traction_markdown", "findings", "render_markdown"]

# (key of Comparison.rows(), text header, unit, markdown header, format)
TABLE_COLUMNS = (
    ("layout", "layout", "", "layout", "{}"),
    ("gamma_deg", "gamma", "[deg]", "γ [deg]", "{:.4g}"),
    ("profile", "profile", "", "profile", "{}"),
    ("duration", "T", "[s]", "T [s]", "{:.3f}"),
    ("peak_M1", "|M1|max", "[N m]", "max \\|M1\\| [N m]", "{:.4f}"),
    ("peak_M2", "|M2|max", "[N m]", "max \\|M2\\| [N m]", "{:.4f}"),
    ("rms_torque", "Mrms", "[N m]", "RMS torque [N m]", "{:.4f}"),
    ("peak_lambda", "|lam|max", "[N]", "max \\|λ\\| [N]", "{:.3f}"),
    ("peak_wheel_speed", "|dalp|max", "[rad/s]", "max \\|dα_i\\| [rad/s]", "{:.3f}"),
    ("energy", "Wnet", "[J]", "net work [J]", "{:.3f}"),
    ("positive_work", "W+", "[J]", "work put in [J]", "{:.3f}"),
    ("effort", "int M^2", "[N2m2s]", "∫(M1²+M2²)dt [N² m² s]", "{:.4f}"),
    ("saving", "saving", "[%]", "saving [%]", "{:+.1f}"),
    ("mu1_needed", "mu1", "[-]", "μ1 needed", "{:.3f}"),
    ("mu2_needed", "mu2", "[-]", "μ2 needed", "{:.3f}"),
    ("least_load", "Nmin", "[N]", "least load [N]", "{:.2f}"),
    ("valid", "verdict", "", "verdict", "{}"),
)
_WIDTHS = (10, 6, 10, 7, 8, 8, 7, 9, 9, 8, 8, 8, 7, 6, 6, 6, 7)
_LABELS = {"duration": "T", "peak_torque": "peak torque", "rms_torque": "RMS torque",
           "peak_lambda": "peak \\|λ\\|", "peak_wheel_speed": "peak wheel speed", "effort": "∫(M1²+M2²)dt",
           "energy": "net work", "positive_work": "work put in", "friction_needed": "μ needed (worst wheel)"}


def _cell(key: str, fmt: str, value) -> str:
    if key == "valid":
        return "ok" if value else "INVALID"
    if value is None:
        return "-"
    if key == "saving":
        return fmt.format(100 * value)
    return fmt.format(value)


def table_cells(comparison: Comparison) -> list[list[str]]:
    """The table as text cells, one list per run (``TABLE_COLUMNS``); a failed
    run has its status in the ``T`` column and ``-`` after it; an invalid one
    ``INVALID`` in the last (its reasons: ``findings``, ``Comparison.invalid``)."""
    out = []
    for row in comparison.rows():
        cells = [_cell(key, fmt, row[key]) for key, _, _, _, fmt in TABLE_COLUMNS]
        cells[1] = _at(comparison, row["gamma"])
        if not row["success"]:
            cells[3] = f"FAILED:{row['status']}"
        out.append(cells)
    return out


def _fixed(rows: list[list[str]], widths, left: int) -> list[str]:
    return [" ".join(c.ljust(w) if i < left else c.rjust(w)
                     for i, (c, w) in enumerate(zip(cells, widths, strict=True))).rstrip() for cells in rows]


def comparison_table(comparison: Comparison) -> str:
    """The comparison table as printed by ``twr-opt compare`` (fixed width)."""
    head = [[c[1] for c in TABLE_COLUMNS], [c[2] for c in TABLE_COLUMNS]]
    return "\n".join(_fixed(head + table_cells(comparison), _WIDTHS, 3))


def markdown_table(comparison: Comparison) -> str:
    """The comparison table in Markdown, the same cells as ``comparison_table``."""
    return _markdown([c[3] for c in TABLE_COLUMNS], table_cells(comparison), text_columns=3)


_TRACTION_HEAD = (("layout", "", "layout"), ("gamma", "[deg]", "γ [deg]"), ("T", "[s]", "T [s]"),
                  ("T without", "[s]", "T without the traction limits [s]"), ("cost", "[s]", "cost [s]"),
                  ("cost", "[%]", "cost [%]"), ("mu1", "[-]", "without: μ1 needed"),
                  ("mu2", "[-]", "without: μ2 needed"), ("Nmin", "[N]", "without: least load [N]"),
                  ("without", "", "without: verdict"))
_TRACTION_WIDTHS = (10, 6, 7, 9, 7, 6, 6, 6, 6, 8)


def _traction_cells(comparison: Comparison) -> list[list[str]]:
    out = []
    for run in comparison.runs:
        if run.profile != "min-time":
            continue
        free = comparison.unlimited.get((run.layout, run.gamma))
        cells = [run.layout.value, _at(comparison, run.gamma),
                 f"{run.figures.duration:.3f}" if run.success else "failed"]
        if free is None or not free.success:
            cells += ["failed"] + ["-"] * 6
        else:
            f = free.figures
            cost = comparison.traction_cost(run)
            cells += [f"{f.duration:.3f}", "-" if cost is None else f"{cost:+.3f}",
                      "-" if cost is None else f"{100 * cost / f.duration:+.1f}",
                      f"{f.mu1_needed:.3f}", f"{f.mu2_needed:.3f}", f"{f.least_load:.2f}",
                      "ok" if free.valid else "INVALID"]
        out.append(cells)
    return out


def traction_table(comparison: Comparison) -> str:
    """What the traction limits cost in time: the min-time ``T`` with and without them,
    and what the motion without them needs (fixed width, as printed)."""
    s = comparison.settings
    title = (f"what the traction limits (friction {s.friction:g} per drive wheel, loads >= {s.lift_off:g} N) "
             "cost in time, min-time:")
    head = [[h[0] for h in _TRACTION_HEAD], [h[1] for h in _TRACTION_HEAD]]
    return "\n".join([title] + _fixed(head + _traction_cells(comparison), _TRACTION_WIDTHS, 1))


def traction_markdown(comparison: Comparison) -> str:
    """``traction_table`` in Markdown."""
    return _markdown([h[2] for h in _TRACTION_HEAD], _traction_cells(comparison), text_columns=1)


def _markdown(head: list[str], rows: list[list[str]], text_columns: int) -> str:
    """A Markdown table, its first ``text_columns`` left-aligned, the numbers right-aligned."""
    rule = "|" + "|".join("---" if i < text_columns else "---:" for i in range(len(head))) + "|"
    return "\n".join(["| " + " | ".join(head) + " |", rule] + ["| " + " | ".join(r) + " |" for r in rows])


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
        lines.append("| " + " | ".join([_at(comparison, d["gamma"]), d["profile"]]
                                       + [_verdict(d[q]) for q in LAYOUT_QUANTITIES]) + " |")
    return "\n".join(lines)


def _pair(comparison: Comparison, gamma: float, profile: str, attr: str, fmt: str) -> str:
    values = []
    for layout in comparison.settings.layouts:
        run = comparison.run(layout, gamma, profile)
        values.append("failed" if not run.success else fmt.format(getattr(run.figures, attr))
                      + ("" if run.valid else " (INVALID)"))
    return " / ".join(values)


def findings(comparison: Comparison) -> list[str]:
    """What the numbers say, one sentence each (computed, nothing assumed)."""
    out = []
    layouts = " / ".join(x.value for x in comparison.settings.layouts)
    settings = comparison.settings
    for gamma in settings.gammas:
        g = _at(comparison, gamma, "At γ = {deg:.4g}°", "text")
        g = g[:1].upper() + g[1:]  # "On the route's grades (...)"
        savings = _per_layout(comparison, gamma, "min-torque", lambda run: _percent(comparison.saving(run)))
        out.append(f"{g} the min-torque profile, in the paper's time "
                   f"({_pair(comparison, gamma, 'paper', 'duration', '{:.2f}')} s), lowers ∫(M1²+M2²)dt "
                   f"by {' / '.join(savings)} ({layouts}) against the paper's motion"
                   f"{_LEG * comparison.moving_ends}; its peak torque is "
                   f"{_pair(comparison, gamma, 'min-torque', 'peak_torque', '{:.3f}')} N m against "
                   f"{_pair(comparison, gamma, 'paper', 'peak_torque', '{:.3f}')} N m for the paper's motion "
                   "(it minimises the integral of the squared torques, not their peak).")
        waits = [comparison.run(layout, gamma, "min-torque") for layout in settings.layouts]
        waits = [(run.layout.value, run.optimal.dwell) for run in waits if run.success]
        if any(sum(w) > 1e-2 for _, w in waits):
            out.append(f"{g} the min-torque profile waits at rest: "
                       + ", ".join(f"{name} {w[0]:.2f} s at the start and {w[1]:.2f} s at the end"
                                   for name, w in waits)
                       + " (holding the robot there costs less than spreading the motion over the "
                         "whole time; the figures against time show the waits).")
        saved = _per_layout(comparison, gamma, "min-time", lambda run: _percent(comparison.time_saved(run)))
        out.append(f"{g} the min-time profile (|M_i| ≤ {settings.torque_limit:g} N m, "
                   f"|dα_i| ≤ {settings.wheel_speed_limit:g} rad/s, μ_i ≤ {settings.friction:g}, every load "
                   f"≥ {settings.lift_off:g} N) takes "
                   f"{_pair(comparison, gamma, 'min-time', 'duration', '{:.3f}')} s ({layouts}), "
                   f"{' / '.join(saved)} less than the paper's motion{_LEG * comparison.moving_ends}, "
                   "and needs a friction coefficient of "
                   f"{_pair(comparison, gamma, 'min-time', 'friction_needed', '{:.2f}')} at the wheel that "
                   f"needs most, against {_pair(comparison, gamma, 'paper', 'friction_needed', '{:.2f}')} "
                   "for the paper's motion.")
        costs = []
        for layout in settings.layouts:
            run = comparison.run(layout, gamma, "min-time")
            free = comparison.unlimited.get((layout, gamma))
            cost = comparison.traction_cost(run)
            if cost is None or free is None:
                continue
            broken = "; ".join(free.reasons) if not free.valid else "it keeps them all the same"
            costs.append(f"{layout.value} {cost:.3f} s ({100 * cost / free.figures.duration:.1f}%: "
                         f"{free.figures.duration:.3f} s without them, where {broken})")
        if costs:
            out.append(f"{g} the traction limits cost the min-time profile " + "; ".join(costs) + ".")
    spreads = []
    for layout in settings.layouts:
        for gamma in settings.gammas:
            energies = [comparison.run(layout, gamma, p).figures.energy for p in PROFILES
                        if comparison.run(layout, gamma, p).valid]
            if len(energies) > 1:
                spreads.append((max(energies) - min(energies)) / abs(np.mean(energies)))
    if spreads:
        worst = max(spreads)
        if worst < 1e-4 and settings.wheel_loads == "paper":
            out.append("The mechanical work ∫(M1 dα1 + M2 dα2)dt is the same for the three profiles of a "
                       f"layout and inclination (largest relative spread {worst:.1e}): with the paper's "
                       "wheel loads, which depend on the position on the path, not on the accelerations, the "
                       "work is the climb plus the rolling resistance along the path, whatever the speed "
                       "profile. ∫(M1²+M2²)dt (a proxy of the motors' copper losses) is the energy figure "
                       "that tells the profiles apart.")
        else:
            out.append(f"The mechanical work ∫(M1 dα1 + M2 dα2)dt differs between the profiles of a layout "
                       f"and inclination by up to {100 * worst:.2f}%"
                       + (": with loads from the dynamics the rolling resistance, which scales with each "
                          "wheel's load, depends on the accelerations." if settings.wheel_loads == "dynamic"
                          else "."))
    between = [run for run in comparison.runs if run.profile == "min-time" and run.valid]
    if between:
        worst = max(between, key=lambda run: run.optimal.overshoot.torque / settings.torque_limit)
        out.append("The valid min-time profiles' limits hold between the collocation nodes as well (dense "
                   "sampling, the grid "
                   "refined where one did not; worst torque excess "
                   f"{worst.optimal.overshoot.torque:.2g} N m, {worst.layout.value} "
                   f"{_at(comparison, worst.gamma, 'at γ = {deg:.4g}°', 'text')}; the table's peaks "
                   "include it).")
    mu = [(run.figures.friction_needed, run) for run in comparison.runs if run.valid]
    if mu:
        value, run = max(mu, key=lambda x: x[0])
        out.append(f"For every valid run to roll without slipping each drive wheel needs a friction "
                   f"coefficient of at most {value:.2f}, set by {run.layout.value} "
                   f"{_at(comparison, run.gamma, 'at γ = {deg:.4g}°', 'text')}, {run.profile}.")
    out.append(comparison.paper.claim().line() + ".")
    invalid = comparison.invalid
    out.append("Every run is valid: every solve converged, no wheel or the caster lifts off, and each drive "
               f"wheel rolls within friction {settings.friction:g}." if not invalid else
               "INVALID runs (not drawn in the figures, marked INVALID in the table, left out of the "
               "layout comparison): " + "; ".join(
                   f"{r.layout.value}, {_at(comparison, r.gamma, 'γ = {deg:.4g}°', 'text')}, {r.profile}: "
                   f"{'; '.join(r.reasons)}"
                   for r in invalid))
    return out


def render_markdown(comparison: Comparison, figures: dict[str, dict], files: list[str],
                    units: dict[str, dict[str, str]] | None = None) -> str:
    """The text of ``report.md``; ``units`` maps each CSV's columns to their units
    (``{"samples": {...}, "comparison_csv": {...}}``)."""
    s, params, paper = comparison.settings, comparison.params, comparison.paper
    n0 = f"{params.N0:g} N, {N0_SOURCES[params.n0_mode]}; g = {params.g:g} in the gravity terms"
    ends = "between the route's end speeds" if comparison.moving_ends else "rest to rest"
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
        f"- Path: {path_text(paper)}, {paper.path.arc_length():.4g} m long; the tracked point H is "
        f"d = {paper.track_offset:g} m ahead of the axle.",
        *grades_lines(paper),
        f"- Robot: the paper's table{overrides(params)}; N0: {n0}.",
        f"- Wheel loads: {LOAD_MODEL_TEXT[s.wheel_loads]} (`--wheel-loads {s.wheel_loads}`), the same for "
        "every motion.",
        f"- *paper*: the paper's motion (take-off {paper.settings.take_off:g} s, "
        f"{paper.settings.speed:g} m/s, braking {paper.settings.braking:g} s), inverse kinematics and "
        f"dynamics on {s.samples} samples"
        f"{', checked by a forward-dynamics round trip' if s.round_trip else ''}.",
        f"- *min-torque*: minimises ∫(M1²+M2²)dt in the paper's time T (the integral of the squared "
        "torques, a proxy of the motors' copper losses, not their peak: its peak torque may be higher "
        f"than the paper's), {ends}, {s.scheme} collocation, N = {s.intervals} intervals, IPOPT, "
        "re-solved warm across the inclinations; solved without the traction limits and judged against "
        "them (solved again with them where it breaks one).",
        f"- *min-time*: minimises T under |M_i| ≤ {s.torque_limit:g} N m, |dα_i| ≤ "
        f"{s.wheel_speed_limit:g} rad/s and the traction limits: each drive wheel's friction μ_i = "
        f"\\|F_i\\|/N_i ≤ {s.friction:g} and every normal load N1, N2, N3 ≥ {s.lift_off:g} N (no "
        "wheel or caster lifts off; `ocp.spec.DEFAULT_TRACTION`), as a cone program on the trapezoidal "
        f"scheme (Clarabel; N = {s.min_time_intervals} first) with a small effort term in the objective "
        "(smooth torques), its grid refined "
        "until every limit holds between the nodes too. Beside it, the min-time without the traction "
        "limits: what they cost in time.",
        f"- Verdict: every run is judged against friction {s.friction:g} per drive wheel and loads ≥ "
        f"{s.lift_off:g} N on a dense grid (the optimal ones also for their limits between the nodes); "
        "an INVALID run is marked so in the table and left out of the figures.",
        f"- Figures of merit from the time histories: peaks over every sample, integrals by Simpson's rule "
        f"(paper) or {s.quadrature_points} Gauss-Legendre points per collocation interval (optimal); "
        "*net work* is ∫(M1 dα1 + M2 dα2)dt (all braking regenerated), *work put in* "
        "∫(max(M1 dα1, 0) + max(M2 dα2, 0))dt (none); *saving* (min-torque only) is 1 − ∫(M1²+M2²)dt / "
        "that of the paper's motion in the same time (every row by the optima's model); *μ1, μ2 needed* "
        "the largest friction each drive wheel needs to roll without slipping; *least load* the smallest "
        "of N1, N2, N3.",
        "",
        "## Comparison",
        "",
        markdown_table(comparison),
        "",
        "## What the traction limits cost in time",
        "",
        "The min-time profile with the traction limits against the same without them (torque and wheel "
        "speed only); the last columns say what the motion without them needs.",
        "",
        traction_markdown(comparison),
        "",
        "## Which layout does better",
        "",
        "Lower is better for every quantity (the shorter time, for min-time); valid runs only.",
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
              "∫(M1²+M2²)dt, solver's quadrature | model error [N m] | wait at start/end [s] | note |",
              "|---|---|---|---|---:|---:|---|---:|---:|---:|---:|---|"]
    unlimited = [comparison.unlimited[k] for k in comparison.unlimited]
    for run in list(comparison.runs) + unlimited:
        if run.optimal is None:
            continue
        o = run.optimal
        numbers = (f"{o.objective:.6g} | {o.effort:.6g} | {o.model_error:.2e} | "
                   f"{o.dwell[0]:.3f} / {o.dwell[1]:.3f}" if o.success else "- | - | - | -")
        lines.append(f"| {run.layout.value} | {_at(comparison, run.gamma)} | {run.profile} | {o.status} | "
                     f"{o.iterations} | {1e3 * o.solve_time:.0f} | {o.start} | {numbers} | {run.note} |")
    rt = [c.round_trip_error for c in paper.cases if c.round_trip_error is not None]
    if rt:
        lines += ["", f"Round trip of the paper's case: H stays within {max(rt):.2e} m of the path."]
    builds = ", ".join(f"{k} {v:.2f} s" for k, v in comparison.build_times.items())
    lines += ["", f"Problem builds: {builds}. Computed in {comparison.wall_time:.1f} s.", "",
              "## Files", "",
              "- `comparison.csv`: one row per run, the figures of merit at full precision, its verdict.",
              "- `comparison.json`: the same, with the settings, parameters, solver records, verdicts, "
              "layout differences, the min-time without the traction limits, the findings and the units.",
              "- One CSV of samples per solved run: each figure of merit is a maximum over the rows or a sum "
              "of `w` (s) times the integrand: " + ", ".join(f"`{f}`" for f in files if f.endswith(".csv")
                                                            and f != "comparison.csv") + "."]
    if units:
        lines += ["", "## Units", ""]
        for title, key in (("Columns of the samples CSVs", "samples"), ("Columns of `comparison.csv`",
                                                                       "comparison_csv")):
            cells = ", ".join(f"`{k}` [{u}]" if u else f"`{k}`" for k, u in units[key].items())
            lines += [f"- {title}: {cells}."]
    lines += ["", f"Written by twr-opt {__version__} (`twr-opt compare`).", ""]
    return "\n".join(lines)


# Where the route's ends have speeds of their own the optima keep them; the paper's motion does not.
_LEG = (" (not given: the route's leg starts or ends moving, the optima keep its end speeds and the "
        "paper's motion runs from rest to rest)")


def _at(comparison: Comparison, gamma: float, single: str = "{deg:.4g}", form: str = "cell") -> str:
    """``gamma`` as the report names it: ``single`` (``path.grade_label``), or the route's grades."""
    return grade_label(gamma, route_grades(comparison.paper.path), single, form)


def _percent(fraction: float | None) -> str:
    return "-" if fraction is None else f"{100 * fraction:.1f}%"


def _per_layout(comparison, gamma: float, profile: str, text) -> list[str]:
    """``text(run)`` of each layout's run of ``profile`` at ``gamma``; "failed" where it failed."""
    runs = (comparison.run(layout, gamma, profile) for layout in comparison.settings.layouts)
    return ["failed" if not run.success else text(run) for run in runs]

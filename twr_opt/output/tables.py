"""Fixed-width text tables, as the commands print them.

One function per table, named for what it lists: ``params_table`` (the
robot parameters), ``paper_table`` (the cases of the paper's motion). The
comparison and the optimal profiles have theirs next to their reports
(``report_text.comparison_table``, ``optimize_files.optimize_table``).
"""

from __future__ import annotations

from ..model.params import PARAM_NAMES, RobotParams
from ..paper.case import PaperResults
from ..path.grade_label import grade_label
from .records import N0_SOURCES

__all__ = ["params_table", "paper_table"]


def params_table(p: RobotParams) -> str:
    """Every parameter with its value, unit and meaning, then the derived quantities."""
    lines = [f"{'name':<6} {'value':>12}  {'unit':<8} meaning"]
    for name in PARAM_NAMES:
        lines.append(f"{name:<6} {getattr(p, name):>12.6g}  {p.unit(name):<8} {p.doc(name)}")
    lines += [
        "",
        "derived:",
        f"  total mass m1 + m2 + m4      {p.mass:.6g} kg",
        f"  h1 = l1 / r                  {p.h1:.6g}",
        f"  static wheel load N0(1-l2/l) {p.static_wheel_load:.6g} N",
        f"  N0 source                    {N0_SOURCES[p.n0_mode]}",
    ]
    return "\n".join(lines)


def paper_table(results: PaperResults) -> str:
    """The summary figures of every case of the paper's motion, one row each (gamma ``route`` on
    the route's own grades, ``path.grade_label``)."""
    head = (f"{'layout':<11} {'gamma[rad]':>10} {'T[s]':>7} {'|M1|max':>8} {'|M2|max':>8} "
            f"{'|lam1|max':>9} {'|lam2|max':>9} {'M1rms':>7} {'M2rms':>7} {'energy':>8} {'round trip':>10}")
    units = (f"{'':<11} {'':>10} {'':>7} {'[N m]':>8} {'[N m]':>8} {'[N]':>9} {'[N]':>9} "
             f"{'[N m]':>7} {'[N m]':>7} {'[J]':>8} {'[m]':>10}")
    lines = [head, units]
    for c in results.cases:
        pk, rms = c.peaks, c.rms
        rt = "-" if c.round_trip_error is None else f"{c.round_trip_error:.3e}"
        gamma = grade_label(c.gamma, c.route_grades, "{rad:.6g}", "cell")
        lines.append(f"{c.layout.value:<11} {gamma:>10} {c.duration:>7.3f} {pk['M1']:>8.4f} "
                     f"{pk['M2']:>8.4f} {pk['lam1']:>9.4f} {pk['lam2']:>9.4f} {rms['M1']:>7.4f} "
                     f"{rms['M2']:>7.4f} {c.energy:>8.3f} {rt:>10}")
    return "\n".join(lines)

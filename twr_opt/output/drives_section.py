"""The drives section of the comparison report: which drive carries which compared motion."""

from __future__ import annotations

from ..path.grade_label import grade_label
from ..studies.compare_drives import DriveRun

__all__ = ["drives_table", "drives_markdown"]

_RATIOS = ("current_peak", "current_continuous", "voltage", "no_load_speed")
_HEAD = ("drive", "layout", "gamma [deg]", "profile", "pass", "I_pk / rating", "I_rms / rating",
         "V / supply", "w / no-load", "battery energy [J]")


def _cells(row: DriveRun) -> list[str]:
    gamma = grade_label(row.gamma, row.grades, "{deg:.4g}", "cell")
    lead = [row.drive.name, row.layout.value, gamma, row.profile]
    v = row.verdict
    if v is None:
        return lead + ["-", "the run is invalid or failed", "", "", "", ""]
    ratios = [f"{v.ratios[k]:.3f}" for k in _RATIOS]
    return lead + ["ok" if v.passed else "FAIL"] + ratios + [f"{v.energy:.2f}"]


def drives_table(rows: list[DriveRun]) -> str:
    """Fixed-width text: one row per drive and run; ratios needed / rated at the worse wheel."""
    cells = [list(_HEAD)] + [_cells(r) for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(_HEAD))]
    return "\n".join("  ".join(c[i].ljust(widths[i]) if i < 5 else c[i].rjust(widths[i])
                               for i in range(len(_HEAD))) for c in cells)


def drives_markdown(rows: list[DriveRun]) -> str:
    """The report's drives section (Markdown)."""
    lines = ["## Drives", "",
             "Each drive (the same on both wheels) on each compared motion, by its exact model on the "
             "motion's own samples (docs/conventions.md, \"Drives\"): the ratios are what the motion needs "
             "over what the drive is rated for, at the worse wheel; a drive passes a motion when every "
             "ratio is at most 1. The battery energy counts the drive's regeneration.", "",
             "| " + " | ".join(_HEAD) + " |",
             "|" + "|".join("---" if i < 5 else "---:" for i in range(len(_HEAD))) + "|"]
    lines += ["| " + " | ".join(_cells(r)) + " |" for r in rows]
    return "\n".join(lines) + "\n"

"""Writing a sizing run (``twr-opt size``): ``summary.json``, a CSV and a figure per drive and layout.

All or nothing (``atomic.write_files``). ``summary.json`` holds one record
per drive and layout with ``drive`` (its name), ``layout``, ``pass``
(true/false), ``valid`` (the duty's motion holds the model's assumptions,
``duty_verdict`` its checks and findings), the ratios ``current_peak``,
``current_continuous``, ``voltage``, ``no_load_speed`` (needed / rated),
``battery_energy_J``, the minimum time the drive allows (``minimum_time_s``)
and the reasons of a failure (the duty's invalidity first); and the drives as
read. Each CSV holds the duty on its dense grid: the paper's columns, then
``ddalpha1, ddalpha2, w1, w2, tau1, tau2, I1, I2, V1, V2, P1, P2, P_battery``
and ``quadrature_weight`` (s, each sample's share of the duty's time integrals;
``w1, w2`` are the motor speeds). The unit of every column is in ``units``
(``output.units``), of the drives' fields in ``drive_units``, of the settings
in ``settings_units``, of the ratios' two sides in ``ratio_units``.
"""

from __future__ import annotations

import csv
import dataclasses
from functools import partial
from pathlib import Path

import numpy as np

from .. import __version__
from ..drive.electrical import ELECTRICAL_COLUMNS
from ..drive.params import DRIVE_FIELDS
from ..drive.sizing import RATIO_TOL
from ..model.params import RobotParams
from ..ocp.histories import HISTORY_COLUMNS
from ..path.grade_label import gamma_value
from ..plots.drive import sizing_figure
from ..plots.gear_ratio import gear_ratio_figure
from ..plots.paper import save_figure
from ..studies.gear_ratio import GearRatioStudy
from ..studies.sizing import SizingRecord, SizingSettings
from .atomic import write_files
from .records import finite, params_record, write_columns, write_json
from .units import DRIVE_UNITS, column_units

__all__ = ["SIZING_COLUMNS", "RATIO_UNITS", "check_file_names", "record_name", "sizing_record",
           "sizing_summary", "sizing_table", "write_sizing", "write_gear_csv"]

SIZING_COLUMNS = HISTORY_COLUMNS + ELECTRICAL_COLUMNS + ("quadrature_weight",)
# What each ratio compares (both sides in these units).
RATIO_UNITS = {"current_peak": "A", "current_continuous": "A (RMS)", "voltage": "V", "no_load_speed": "rad/s"}
# The settings of summary.json (SizingSettings), as the sweeps' fields name them.
SETTINGS_UNITS = {"duty": "", "gamma": "rad", "duration": "s", "layouts": "", "intervals": "",
                  "track_offset": "m", "wheel_loads": "", "friction": "-", "lift_off": "N"}


def record_name(record: SizingRecord) -> str:
    """The file stem of one drive on one layout."""
    return f"{record.layout.value}_{_drive_stem(record.drive.name)}"


def _drive_stem(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name).strip("_")


def check_file_names(drive_names, layout: str) -> None:
    """Refuse drives whose names give one file (``record_name``: every character but letters
    and digits becomes ``_``), which would leave one CSV and figure for both.

    Raises
    ------
    ValueError
        Naming the two drives and the file.
    """
    seen = {}
    for name in drive_names:
        other = seen.setdefault(_drive_stem(name), name)
        if other != name:
            raise ValueError(f"drives {other!r} and {name!r} would write the same files "
                             f"({layout}_{_drive_stem(name)}.csv): give them names that differ "
                             "in a letter or a digit")


def drive_record(record: SizingRecord) -> dict:
    """The drive as read (SI units of ``DriveParams``)."""
    return {"name": record.drive.name} | {k: getattr(record.drive, k) for k in DRIVE_FIELDS}


def sizing_record(record: SizingRecord, csv: str | None, figure: str | None) -> dict:
    """One drive on one layout, for ``summary.json``."""
    v = record.verdict
    dv = record.duty_verdict
    out = {"drive": record.drive.name, "layout": record.layout.value, "duty": record.duty,
           "pass": bool(record.passed), "valid": record.valid,
           "duty_verdict": None if dv is None else dv.as_dict(),
           "minimum_time_s": finite(record.minimum_time),
           "minimum_time_status": record.min_time.status, "csv": csv, "figure": figure}
    if v is None:
        return out | {"battery_energy_J": None, "reasons": record.reasons}
    out |= {name: finite(ratio) for name, ratio in v.ratios.items()}
    out |= {"battery_energy_J": finite(v.energy), "battery_energy_Wh": finite(v.energy_wh),
            "duration_s": finite(v.duration), "margins": {k: finite(m) for k, m in v.margins.items()},
            "needed": {k: finite(x) for k, x in v.needed.items()}, "rated": dict(v.rated),
            "limiting": v.limiting, "reasons": record.reasons}
    if record.profile is not None:
        pr = record.profile
        out["profile"] = {"status": pr.status, "iterations": pr.iterations,
                          "overshoot": pr.overshoot.as_dict(), "wait_s": list(pr.dwell)}
    return out


def sizing_summary(params: RobotParams, settings: SizingSettings, route: dict, records: list[SizingRecord],
                   files: dict, grades=None) -> dict:
    """The JSON record of a sizing run; ``files[name] = (csv, figure)``; ``grades``: the route's,
    where it grades every segment (``path.grade_label``: the settings' ``gamma`` is then null)."""
    drives = {r.drive.name: drive_record(r) for r in records}
    values = dataclasses.asdict(settings) | {"gamma": gamma_value(settings.gamma, grades)}
    return {"tool": "twr-opt size", "version": __version__,
            "settings": {k: (v if not isinstance(v, tuple) else [getattr(x, "value", x) for x in v])
                         for k, v in values.items()},
            "route_grades": None if grades is None else list(grades),
            **params_record(params), "route": route, "drives": list(drives.values()),
            "columns": list(SIZING_COLUMNS), "units": column_units(SIZING_COLUMNS),
            "drive_units": DRIVE_UNITS, "settings_units": SETTINGS_UNITS, "ratio_units": RATIO_UNITS,
            "all_valid": all(r.valid for r in records),
            "records": [sizing_record(r, *files[record_name(r)]) for r in records],
            "all_layouts_passed_by": [name for name in drives
                                      if all(r.passed for r in records if r.drive.name == name)]}


def sizing_table(records: list[SizingRecord]) -> str:
    """The verdict table: one row per drive and layout (ratios needed / rated, energy, minimum time)."""
    head = (f"{'layout':<11}{'drive':<26}{'pass':>5}{'I_pk':>7}{'I_rms':>7}{'V':>7}{'w':>7}"
            f"{'E [J]':>9}{'E [Wh]':>8}{'T_min [s]':>10}")
    rows = [head, f"{'':<11}{'':<26}{'':>5}{'[-]':>7}{'[-]':>7}{'[-]':>7}{'[-]':>7}"]
    for r in records:
        t_min = f"{r.minimum_time:10.3f}" if r.minimum_time is not None else f"{'-':>10}"
        v = r.verdict
        if v is None:
            rows.append(f"{r.layout.value:<11}{r.drive.name[:25]:<26}{'INV' if r.invalid else 'FAIL':>5}"
                        f"  {r.reason[:60]}")
            continue
        ratios = "".join(f"{v.ratios[k]:7.3f}" for k in ("current_peak", "current_continuous", "voltage",
                                                          "no_load_speed"))
        mark = "INV" if r.invalid else "ok" if r.passed else "FAIL"
        rows.append(f"{r.layout.value:<11}{r.drive.name[:25]:<26}{mark:>5}{ratios}"
                    f"{v.energy:9.2f}{v.energy_wh:8.4f}{t_min}")
    rows.append("ratios: needed / rated, at the worse wheel (I_pk peak current, I_rms RMS current over the "
                "duty, V terminal voltage, w motor speed / no-load speed); "
                f"pass: all <= 1 (to {RATIO_TOL:g}); INV: the duty itself is INVALID (below)")
    return "\n".join(rows)


def write_gear_csv(studies: list[GearRatioStudy], path) -> None:
    """``gear_ratio.csv``: layout, drive, gear_ratio, objective, value (s or J), status, valid
    and its reasons (the grid's points on its one mesh; the best ratio, refined, is in
    ``summary.json``)."""
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["layout", "drive", "gear_ratio", "objective", "value", "unit", "status", "valid",
                      "reasons"])
        for s in studies:
            for n, v, status, ok, why in zip(s.ratios, s.values, s.statuses, s.valid, s.reasons, strict=True):
                out.writerow([s.layout.value, s.drive.name, repr(float(n)), s.objective,
                              repr(float(v)) if np.isfinite(v) else "", s.unit, status, ok, why])


def write_sizing(params: RobotParams, settings: SizingSettings, route: dict, records: list[SizingRecord],
                 out_dir: str | Path, figures: bool = True,
                 gear_studies: list[GearRatioStudy] | None = None, grades=None) -> list[Path]:
    """Every CSV, figure and ``summary.json`` of a sizing run (and of its gear-ratio
    studies: ``gear_ratio.csv``, ``gear_ratio.png``), all or nothing; ``grades`` as for
    ``sizing_summary``."""
    if records:  # the file stems differ where the drives' names do (one layout tells)
        check_file_names(dict.fromkeys(r.drive.name for r in records), records[0].layout.value)
    writers, files = {}, {}
    if gear_studies:
        writers["gear_ratio.csv"] = partial(write_gear_csv, gear_studies)
        if figures:
            writers["gear_ratio.png"] = partial(_write_gear_figure, gear_studies)
    for r in records:
        name = record_name(r)
        csv = figure = None
        if r.verdict is not None:
            csv = f"{name}.csv"
            writers[csv] = partial(write_columns, r.samples, SIZING_COLUMNS)
            if figures:
                figure = f"{name}.png"
                writers[figure] = partial(_write_figure, r)
        files[name] = (csv, figure)
    summary = sizing_summary(params, settings, route, records, files, grades)
    if gear_studies:
        summary["gear_ratio"] = [s.as_dict() for s in gear_studies]
    writers["summary.json"] = partial(write_json, data=summary)
    return write_files(out_dir, writers)


def _write_gear_figure(studies: list[GearRatioStudy], path) -> None:
    save_figure(gear_ratio_figure(studies), path)


def _write_figure(record: SizingRecord, path) -> None:
    title = f"{record.drive.name}, {record.layout.value}, {record.duty} duty"
    if record.invalid:
        checks = ", ".join(dict.fromkeys(f.check for f in record.duty_verdict.findings))
        title = f"INVALID duty ({checks}): {title}"
    save_figure(sizing_figure(record.drive, record.samples, record.verdict, title=title), path)

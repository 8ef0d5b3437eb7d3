"""The unit of every column the package writes: one table for every CSV and summary.json.

Time histories (``ocp.histories.HISTORY_COLUMNS``, the paper's case and the
drives' ``drive.electrical.ELECTRICAL_COLUMNS``) and the sweeps' points
(``sweep.store``) name their columns; ``column_units(names)`` gives the unit
of each as text (SI; ``"-"`` for a dimensionless number such as ``mu1``,
``""`` for a text or a count), for the ``units`` entry of a summary. A column
without an entry here is a ``KeyError`` naming it: every new column gets its
unit here, once.

The path parameter ``p`` is in metres: the x of H from the start on the
paper's path, arc length on a route's lines, arcs and clothoids
(``path.route``).
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["COLUMN_UNITS", "DRIVE_UNITS", "OBJECTIVE_UNITS", "column_units"]

_HISTORY = {
    "t": "s", "p": "m", "dp": "m/s", "ddp": "m/s^2",
    "x_A": "m", "y_A": "m", "x_H": "m", "y_H": "m",
    "beta": "rad", "dbeta": "rad/s", "ddbeta": "rad/s^2", "psi": "rad", "dpsi": "rad/s",
    "alpha1": "rad", "alpha2": "rad", "alpha3": "rad",
    "dalpha1": "rad/s", "dalpha2": "rad/s", "dalpha3": "rad/s",
    "ddalpha1": "rad/s^2", "ddalpha2": "rad/s^2",
    "v_A": "m/s", "dv_A": "m/s^2",
    "M1": "N m", "M2": "N m", "lam1": "N", "lam2": "N", "N1": "N", "N2": "N", "N3": "N",
    "mu1": "-", "mu2": "-",
}
# The drive's electrical side (drive.electrical): motor speed, motor torque, current, voltage, power;
# and the quadrature weight of a sample (s): ``w`` in the comparison's CSVs, ``quadrature_weight``
# in a sizing CSV, where ``w1, w2`` are the motor speeds beside it.
_ELECTRICAL = {"w1": "rad/s", "w2": "rad/s", "tau1": "N m", "tau2": "N m", "I1": "A", "I2": "A",
               "V1": "V", "V2": "V", "P1": "W", "P2": "W", "P_battery": "W", "w": "s",
               "quadrature_weight": "s"}
# The fields of a drive file (drive.params.DRIVE_FIELDS), SI.
DRIVE_UNITS = {"gear_ratio": "-", "efficiency": "-", "torque_constant": "N m/A", "resistance": "ohm",
               "voltage": "V", "current_peak": "A", "current_continuous": "A", "rotor_inertia": "kg m^2",
               "regeneration": "-"}
# The columns of a sweep's points.csv besides its inputs (sweep.store.OUTPUT_COLUMNS).
_SWEEP = {
    "id": "", "index": "", "layout": "", "gamma": "rad", "duration": "s", "torque_limit": "N m",
    "wheel_speed_limit": "rad/s", "weight": "1/(N^2 m^2)", "friction": "-", "lift_off": "N",
    "amplitude": "m", "period": "m", "lead_in": "m", "lead_out": "m", "track_offset": "m",
    "gear_ratio": "-", "success": "", "valid": "", "status": "", "reasons": "", "T": "s",
    "peak_M1": "N m", "peak_M2": "N m", "peak_lam1": "N", "peak_lam2": "N",
    "min_N1": "N", "min_N2": "N", "min_N3": "N", "peak_mu1": "-", "peak_mu2": "-", "N0": "N",
    "effort": "N^2 m^2 s", "battery_energy": "J", "drive_smoothing": "W", "iterations": "",
    "intervals_final": "", "solve_time": "s", "build_time": "s", "wall_time": "s", "cpu_time": "s",
    "start": "", "attempt": "", "worker": "", "finished_at": "", "message": "",
}
#: The unit of each objective's value (``ocp.spec.OBJECTIVES``): time-energy's weight carries
#: s per (N^2 m^2 s), or s per J with a drive, so its value is in seconds.
OBJECTIVE_UNITS = {"min-torque": "N^2 m^2 s", "min-time": "s", "time-energy": "s", "min-energy": "J"}
#: Every column by name: its unit (SI), "-" for a pure number, "" for text and counts.
COLUMN_UNITS: dict[str, str] = _HISTORY | _ELECTRICAL | _SWEEP


def column_units(names: Iterable[str], extra: dict[str, str] | None = None) -> dict[str, str]:
    """``{name: unit}`` for the columns ``names``, in their order.

    ``extra`` gives the units of columns of a caller's own (a robot
    parameter varied by a sweep, say); a name found in neither is a
    ``KeyError`` naming it.
    """
    table = COLUMN_UNITS | dict(extra or {})
    missing = [n for n in names if n not in table]
    if missing:
        raise KeyError(f"no unit for the column(s) {', '.join(missing)}: add them to output/units.py")
    return {n: table[n] for n in names}

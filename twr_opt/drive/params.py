"""A DC motor with a gearbox, one per drive wheel (both wheels alike): its numbers and its file.

A drive file is TOML with one table::

    [drive]
    name = "example 12 V gearmotor"
    gear_ratio = 30.0          # n: motor turns per wheel turn
    efficiency = 0.85          # eta of the gearbox, 0 < eta <= 1
    torque_constant = 0.02     # k_t, N m/A (= back-emf constant, V s/rad)
    resistance = 1.2           # R, ohm, terminal
    voltage = 12.0             # V, supply at the drive
    current_peak = 5.0         # A
    current_continuous = 1.5   # A, thermal limit on the RMS current over the duty, <= current_peak
    rotor_inertia = 1.0e-6     # J_m, kg m^2 at the motor shaft
    regeneration = 0.0         # share of generated power returned to the battery, 0..1

Every key is required and no other is accepted: a misspelt key is an error,
not a default. The model built on these numbers is in ``electrical.py``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from ..util.checks import check_number, read_toml

__all__ = ["DriveParams", "DRIVE_FIELDS", "load_drives"]

# The numeric fields, in the order of DriveParams.vector() (the optimiser's parameter vector).
DRIVE_FIELDS = ("gear_ratio", "efficiency", "torque_constant", "resistance", "voltage",
                "current_peak", "current_continuous", "rotor_inertia", "regeneration")
# May be zero: a rotor without inertia (the box comparison), a drive that returns nothing.
_NON_NEGATIVE = ("rotor_inertia", "regeneration")


@dataclass(frozen=True)
class DriveParams:
    """One motor and gearbox; the same drive on both wheels.

    Parameters
    ----------
    name : str
        What the drive is called in reports and figures.
    gear_ratio : float
        ``n``, motor turns per wheel turn (> 0): motor speed ``w = n dalpha``.
    efficiency : float
        ``eta`` of the gearbox, ``0 < eta <= 1``: the motor gives ``M/(n eta)``
        while it drives the wheel, ``M eta/n`` while the wheel drives it.
    torque_constant : float
        ``k_t`` (N m/A), equal to the back-emf constant (V s/rad).
    resistance : float
        ``R`` (ohm), terminal resistance.
    voltage : float
        Supply at the drive (V): the bound on ``|V_i|``.
    current_peak : float
        Bound on ``|I_i|`` (A).
    current_continuous : float
        Thermal limit (A) on the RMS of ``I_i`` over the duty.
    rotor_inertia : float
        ``J_m`` (kg m^2) at the motor shaft, >= 0 (``J_m n^2`` at the wheel).
    regeneration : float
        Share of the generated electrical power returned to the battery, in [0, 1].

    Raises
    ------
    ValueError
        Naming the field: a value that is not a finite number, non-positive
        (negative for ``rotor_inertia`` and ``regeneration``), an efficiency
        outside (0, 1], a regeneration outside [0, 1], or a ``current_continuous``
        above ``current_peak``.
    """

    name: str
    gear_ratio: float
    efficiency: float
    torque_constant: float
    resistance: float
    voltage: float
    current_peak: float
    current_continuous: float
    rotor_inertia: float
    regeneration: float

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        for key in DRIVE_FIELDS:
            value = check_number(key, getattr(self, key), positive=key not in _NON_NEGATIVE,
                                 non_negative=key in _NON_NEGATIVE)
            object.__setattr__(self, key, value)
        if self.efficiency > 1:
            raise ValueError(f"efficiency must be in (0, 1], got {self.efficiency!r}")
        if self.regeneration > 1:
            raise ValueError(f"regeneration must be in [0, 1], got {self.regeneration!r}")
        if self.current_continuous > self.current_peak:
            raise ValueError(f"current_continuous ({self.current_continuous:g} A) must not exceed "
                             f"current_peak ({self.current_peak:g} A): the RMS of a current bounded by "
                             "the peak rating never exceeds it")

    # ---------------------------------------------------------------- files
    @classmethod
    def from_toml(cls, path: str | Path) -> DriveParams:
        """Read a drive file (module docstring); errors name the field and the file."""
        return cls.from_mapping(read_toml(path, "drive file"), source=str(path))

    @classmethod
    def from_mapping(cls, data: dict, source: str = "drive") -> DriveParams:
        """The same checks as ``from_toml`` on an already parsed ``{"drive": {...}}``."""
        extra = sorted(set(data) - {"drive"})
        if extra:
            raise ValueError(f"{source}: unknown table or key {', '.join(extra)} (only [drive])")
        table = data["drive"] if "drive" in data else None
        if not isinstance(table, dict):
            raise ValueError(f"{source}: no [drive] table")
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(table) - set(names))
        if unknown:
            raise ValueError(f"{source}: unknown key drive.{unknown[0]} (known: {', '.join(names)})")
        missing = [k for k in names if k not in table]
        if missing:
            raise ValueError(f"{source}: missing drive.{missing[0]}")
        try:
            return cls(**table)
        except ValueError as err:
            raise ValueError(f"{source}: drive.{err}") from err

    # ------------------------------------------------------------- numbers
    def vector(self) -> np.ndarray:
        """The numeric fields in ``DRIVE_FIELDS`` order, shape (9,)."""
        return np.array([getattr(self, k) for k in DRIVE_FIELDS])

    @property
    def no_load_speed(self) -> float:
        """``voltage / k_t`` (rad/s at the motor): the speed where the back-emf meets the supply."""
        return self.voltage / self.torque_constant

    @property
    def wheel_no_load_speed(self) -> float:
        """``voltage / (k_t n)`` (rad/s at the wheel)."""
        return self.no_load_speed / self.gear_ratio

    @property
    def stall_current(self) -> float:
        """``voltage / R`` (A): the current at rest with the full supply."""
        return self.voltage / self.resistance

    def describe(self) -> str:
        """One line: ratio, supply, ratings and what they give at the wheel."""
        peak = self.gear_ratio * self.efficiency * self.torque_constant * self.current_peak
        return (f"{self.name}: n = {self.gear_ratio:g}, eta = {self.efficiency:g}, {self.voltage:g} V, "
                f"I_peak {self.current_peak:g} A, I_cont {self.current_continuous:g} A; at the wheel "
                f"{peak:.3g} N m peak (driving), {self.wheel_no_load_speed:.3g} rad/s no-load")


def load_drives(paths: str | Path | Iterable[str | Path]) -> list[DriveParams]:
    """Drives from files, or from folders (every ``*.toml`` in one, sorted by name).

    Parameters
    ----------
    paths : path or sequence of paths
        Files and folders, in the order given.

    Raises
    ------
    ValueError
        A path that does not exist, a folder without drive files, or any file's
        error (naming the file and the field).
    """
    if isinstance(paths, (str, Path)):
        paths = [paths]
    drives = []
    for entry in paths:
        entry = Path(entry)
        if entry.is_dir():
            files = sorted(entry.glob("*.toml"))
            if not files:
                raise ValueError(f"{entry}: no *.toml drive files in the folder")
            drives.extend(DriveParams.from_toml(f) for f in files)
        elif entry.exists():
            drives.append(DriveParams.from_toml(entry))
        else:
            raise ValueError(f"{entry}: no such drive file or folder")
    if not drives:
        raise ValueError("no drive files given")
    return drives

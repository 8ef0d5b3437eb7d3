"""Does a drive carry a motion? The ratios of what the duty needs to what the drive has.

Four limits, each a ratio (needed / rated; the drive passes when every one
is at most 1, to ``RATIO_TOL``, its margin being ``1 - ratio``), taken at the worse wheel:

- ``current_peak``: ``max |I_i|`` / ``current_peak``;
- ``current_continuous``: RMS of ``I_i`` over the duty / ``current_continuous``
  (the thermal limit);
- ``voltage``: ``max |V_i|`` / ``voltage`` (the terminal voltage the motion needs);
- ``no_load_speed``: ``max |w_i|`` / ``(voltage / k_t)``: above it the back-emf
  alone exceeds the supply, even where braking keeps ``|V_i|`` below it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from .electrical import Duty, duty_figures
from .params import DriveParams

__all__ = ["LIMITS", "RATIO_TOL", "SizingVerdict", "size_duty", "size_motion"]

JOULES_PER_WH = 3600.0
# A ratio may exceed 1 by this much and pass: the tolerance to which an optimal profile holds
# its limits between the nodes (ocp/judge.py). A drive's own min-time runs at its voltage
# throughout, and the refined profile went 0.09 % over it between the nodes: it failed itself.
RATIO_TOL = 1e-3
# limit -> what is compared, in the words of the reasons
LIMITS = {"current_peak": "peak current", "current_continuous": "RMS current",
          "voltage": "terminal voltage", "no_load_speed": "motor speed"}
_UNITS = {"current_peak": "A", "current_continuous": "A", "voltage": "V", "no_load_speed": "rad/s"}


@dataclass(frozen=True)
class SizingVerdict:
    """One drive against one duty.

    Parameters
    ----------
    drive : str
        The drive's name.
    ratios : dict of str to float
        Per limit of ``LIMITS``: needed / rated, at the worse wheel (dimensionless).
    needed, rated : dict of str to float
        The two sides of each ratio (A, A, V, rad/s at the motor).
    wheels : dict of str to int
        Which wheel (1 or 2) sets each ratio.
    times : dict of str to float or None
        When the peak is (s); ``None`` for the RMS current.
    energy : float
        Battery energy of the run (J).
    duration : float
        Of the duty (s).
    """

    drive: str
    ratios: dict
    needed: dict
    rated: dict
    wheels: dict
    times: dict
    energy: float
    duration: float

    @property
    def energy_wh(self) -> float:
        """Battery energy of the run (Wh)."""
        return self.energy / JOULES_PER_WH

    @property
    def passed(self) -> bool:
        """Every ratio at most 1 (to ``RATIO_TOL``)."""
        return all(r <= 1.0 + RATIO_TOL for r in self.ratios.values())

    @property
    def margins(self) -> dict[str, float]:
        """``1 - ratio`` per limit: the share of the rating left (negative: exceeded)."""
        return {k: 1.0 - r for k, r in self.ratios.items()}

    @property
    def limiting(self) -> str:
        """The limit with the largest ratio."""
        return max(self.ratios, key=self.ratios.__getitem__)

    @property
    def reasons(self) -> tuple[str, ...]:
        """One sentence per exceeded limit (empty when the drive passes)."""
        out = []
        for k, r in self.ratios.items():
            if r > 1.0 + RATIO_TOL:
                when = "" if self.times[k] is None else f" at t = {self.times[k]:.4g} s"
                out.append(f"{LIMITS[k]} {self.needed[k]:.4g} {_UNITS[k]} on wheel {self.wheels[k]}{when} "
                           f"is {r:.0%} of {k} = {self.rated[k]:.4g} {_UNITS[k]}")
        return tuple(out)

    def line(self) -> str:
        """One line for a report: pass/fail, the ratios, the energy."""
        ratios = ", ".join(f"{LIMITS[k]} {r:.0%}" for k, r in self.ratios.items())
        head = (f"{self.drive}: {'passes' if self.passed else 'FAILS'} ({ratios}; "
                f"battery {self.energy:.4g} J = {self.energy_wh:.3g} Wh over {self.duration:.4g} s)")
        if self.passed:
            return f"{head}; limiting: {LIMITS[self.limiting]}, margin {self.margins[self.limiting]:.0%}"
        return f"{head}; " + "; ".join(self.reasons)

    def as_dict(self) -> dict:
        """Plain numbers for JSON."""
        return {"drive": self.drive, "passed": self.passed, "ratios": dict(self.ratios),
                "margins": self.margins, "needed": dict(self.needed), "rated": dict(self.rated),
                "wheels": dict(self.wheels), "times": dict(self.times), "limiting": self.limiting,
                "energy_J": self.energy, "energy_Wh": self.energy_wh, "duration_s": self.duration,
                "reasons": list(self.reasons)}


def size_duty(drive: DriveParams, duty: Duty) -> SizingVerdict:
    """The verdict of ``drive`` on a duty computed for it (``duty_figures``).

    Raises
    ------
    ValueError
        If ``duty`` was computed for another drive.
    """
    if duty.drive != drive.name:
        raise ValueError(f"the duty is of drive {duty.drive!r}, not {drive.name!r}")
    per_wheel = {"current_peak": (duty.peak_current, duty.t_peak_current),
                 "current_continuous": (duty.rms_current, (None, None)),
                 "voltage": (duty.peak_voltage, duty.t_peak_voltage),
                 "no_load_speed": (duty.peak_motor_speed, duty.t_peak_motor_speed)}
    rated = {"current_peak": drive.current_peak, "current_continuous": drive.current_continuous,
             "voltage": drive.voltage, "no_load_speed": drive.no_load_speed}
    needed, wheels, times = {}, {}, {}
    for k, (values, when) in per_wheel.items():
        i = 0 if values[0] >= values[1] else 1
        needed[k], wheels[k], times[k] = values[i], i + 1, when[i]
    ratios = {k: needed[k] / rated[k] for k in LIMITS}
    return SizingVerdict(drive=drive.name, ratios=ratios, needed=needed, rated=rated, wheels=wheels,
                         times=times, energy=duty.battery_energy, duration=duty.duration)


def size_motion(drive: DriveParams, histories: Mapping, weights=None) -> SizingVerdict:
    """``size_duty(drive, duty_figures(drive, histories, weights))``."""
    return size_duty(drive, duty_figures(drive, histories, weights))

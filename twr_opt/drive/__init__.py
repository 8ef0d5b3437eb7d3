"""DC motors with gearboxes driving the wheels: the drive file, its electrical model, its limits.

``params``: ``DriveParams`` and drive files (TOML); ``electrical``: the exact
per-sample model (motor speed, torque, current, voltage, battery power) and
the duty figures of a motion; ``sizing``: pass/fail of a drive on a duty;
``envelope``: the limits as smooth CasADi expressions for the optimiser, the
box-limit equivalent and the holding check. Depends on nothing else in the
package (it sits below ``ocp``).
"""

from .electrical import ELECTRICAL_COLUMNS, HISTORY_INPUTS, Duty, duty_figures, electrical, quadrature_weights
from .envelope import BoxLimits, box_limits, check_holding, envelope_terms, holding_message
from .params import DRIVE_FIELDS, DriveParams, load_drives
from .sizing import SizingVerdict, size_duty, size_motion

__all__ = ["DriveParams", "DRIVE_FIELDS", "load_drives", "ELECTRICAL_COLUMNS", "HISTORY_INPUTS",
           "electrical", "quadrature_weights", "Duty", "duty_figures", "SizingVerdict", "size_duty",
           "size_motion", "envelope_terms", "BoxLimits", "box_limits", "holding_message", "check_holding"]

"""Checking numbers a user gives: one rule, one wording of the error.

Every public entry point (the problem's ``solve``, the settings dataclasses,
the command line) checks its numbers here, so that the same bad value gets
the same ``ValueError`` wherever it is given.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

__all__ = ["check_number", "check_integer"]


def check_number(name: str, value, *, positive: bool = False, non_negative: bool = False,
                 required: bool = True) -> float | None:
    """``value`` as a finite float, or a ``ValueError`` that names ``name``.

    Parameters
    ----------
    name : str
        What the value is called where the user gave it (``"duration"``, ``"--gamma"``).
    value : real number or None
        ``bool`` is refused (``True`` is not a number a user means).
    positive, non_negative : bool
        ``> 0`` or ``>= 0`` required.
    required : bool
        With ``False``, None passes through as None.
    """
    if value is None:
        if required:
            raise ValueError(f"{name} is required")
        return None
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    value = float(value)
    if positive and value <= 0:
        raise ValueError(f"{name} must be positive, got {value:g}")
    if non_negative and value < 0:
        raise ValueError(f"{name} must be >= 0, got {value:g}")
    return value


def check_integer(name: str, value, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int within ``[minimum, maximum]``, or a ``ValueError`` that names ``name``."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be an integer <= {maximum}, got {value}")
    return value

"""Checking numbers a user gives: one rule, one wording of the error.

Every public entry point (the problem's ``solve``, the settings dataclasses,
the command line) checks its numbers here, so that the same bad value gets
the same ``ValueError`` wherever it is given. Numbers typed as text (an
option, a ``--vary`` list) are read by ``parse_number``, ``parse_integer``
and ``parse_angle`` and then checked by the same rules.
"""

from __future__ import annotations

import math
import re
from numbers import Integral, Real

__all__ = ["read_toml", "check_number", "check_integer", "parse_number", "parse_integer", "parse_angle"]

# [k][*]pi[/n]: "pi/24", "-pi/2", "2*pi/3", ".5 pi".
_PI = re.compile(r"^\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)?)\s*\*?\s*pi\s*(?:/\s*(\d+(?:\.\d*)?|\.\d+))?\s*$")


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
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value):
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


def parse_number(name: str, text: str, **checks) -> float | None:
    """The number typed as ``text``, checked by ``check_number(name, value, **checks)``."""
    if text is None:
        return check_number(name, None, **checks)
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {text!r}") from None
    return check_number(name, value, **checks)


def parse_integer(name: str, text: str, minimum: int | None = None, maximum: int | None = None) -> int:
    """The integer typed as ``text``, checked by ``check_integer``."""
    try:
        value = int(str(text).strip())
    except ValueError:
        raise ValueError(f"{name} must be an integer, got {text!r}") from None
    return check_integer(name, value, minimum, maximum)


def parse_angle(name: str, text: str) -> float:
    """An angle (rad) typed as a number or as ``[k*]pi[/n]`` (``pi/24``, ``-pi/2``)."""
    match = _PI.match(str(text))
    if not match:
        return parse_number(name, text)
    factor = match.group(1)
    factor = 1.0 if factor in ("", "+") else -1.0 if factor == "-" else float(factor)
    divisor = float(match.group(2)) if match.group(2) else 1.0
    if divisor == 0:
        raise ValueError(f"{name} divides by zero: {text!r}")
    return factor * math.pi / divisor


def read_toml(path, what: str) -> dict:
    """The tables of the TOML file ``path``; a missing or unreadable file, or one that is not
    TOML, is a ``ValueError`` naming ``what`` (``"route file"``) and the file."""
    import tomllib
    from pathlib import Path

    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{what} not found: {path}") from None
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the {what} ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: the {what} is not valid TOML: {exc}") from None

"""Symbolic parameter vector shared by every model function.

Every model ``casadi.Function`` takes the robot parameters as one input
``params`` (ordered as ``PARAM_NAMES``), so one function serves every design
and a sweep or an optimisation can treat any field as a parameter.
"""

from __future__ import annotations

from types import SimpleNamespace

import casadi as ca

from .params import PARAM_NAMES

__all__ = ["param_symbols", "rot", "e", "e_perp"]


def param_symbols() -> tuple[ca.SX, SimpleNamespace]:
    """A fresh ``params`` symbol and a namespace of its named entries."""
    params = ca.SX.sym("params", len(PARAM_NAMES))
    return params, SimpleNamespace(**{n: params[i] for i, n in enumerate(PARAM_NAMES)})


def e(theta):
    """Unit vector e(theta) = (cos theta, sin theta)."""
    return ca.vertcat(ca.cos(theta), ca.sin(theta))


def e_perp(theta):
    """e(theta + pi/2) = (-sin theta, cos theta), the left normal."""
    return ca.vertcat(-ca.sin(theta), ca.cos(theta))


def rot(theta):
    """2x2 rotation matrix."""
    c, s = ca.cos(theta), ca.sin(theta)
    return ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))

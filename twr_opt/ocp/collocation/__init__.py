"""Direct collocation of ``dx/dt = f(x, u)`` on ``N`` intervals, one class per scheme family.

Schemes (``Scheme.parse``):

- ``trapezoidal``: states at the nodes;
- ``hermite-simpson``: nodes and midpoints (separated form), Simpson quadrature;
- ``legendre-D`` / ``radau-D`` (``D`` = 2..5): states at the nodes and at ``D``
  Gauss-Legendre or Gauss-Radau points per interval.

``make_collocation`` builds the one a scheme names; ``base.Collocation`` says
what every family offers.
"""

from __future__ import annotations

import casadi as ca

from .base import Collocation
from .gauss import Legendre, Radau
from .hermite_simpson import HermiteSimpson
from .scheme import DEFAULT_SCHEME, SCHEME_NAMES, Scheme
from .trapezoidal import Trapezoidal

__all__ = ["Scheme", "SCHEME_NAMES", "DEFAULT_SCHEME", "Collocation", "make_collocation",
           "Trapezoidal", "HermiteSimpson", "Legendre", "Radau"]

_FAMILIES = {"trapezoidal": Trapezoidal, "hermite-simpson": HermiteSimpson,
             "legendre": Legendre, "radau": Radau}


def make_collocation(opti: ca.Opti, scheme: Scheme | str, intervals: int, ode: ca.Function,
                     durations, ode_values=None) -> Collocation:
    """The collocation of ``ode`` on ``intervals`` intervals of ``durations`` by ``scheme``
    (``ode_values``: its numpy twin, ``Collocation``)."""
    scheme = Scheme.parse(scheme)
    return _FAMILIES[scheme.family](opti, scheme, intervals, ode, durations, ode_values)

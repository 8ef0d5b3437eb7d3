"""The NLP's parameter vector from named numbers, and the constraint bounds at it, by numpy.

A warm re-solve builds both after every change of a parameter (4 ms in all at N = 200):
``pack``'s CasADi call costs ten times the numpy placement, and the bounds, affine in a few
parameters (the limits and the duration), are those coefficients' products. The bulk of the
vector, a design's path model, is the same array solve after solve (read-only: the problem's
numbers of a design), and the bounds the same for a sweep of the slope or the design: both
are kept from the call before.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..util.affine import AffineMap
from ..util.in_place import InPlaceCall

__all__ = ["ParameterValues"]


class ParameterValues:
    """``vector(numbers) -> p`` and ``bounds(p) -> (lbg, ubg)`` of an ``Opti`` problem.

    Parameters
    ----------
    opti : casadi.Opti
        The problem, its parameters ``used`` by name (``{name: opti.parameter}``).
    bounds : casadi.Function
        ``p -> (lbg, ubg)``.
    """

    def __init__(self, opti: ca.Opti, used: dict, bounds: ca.Function):
        self._np = opti.np  # (Opti recounts it at every call)
        # Where each parameter's entries sit in p (column-major).
        where = ca.Function("where", [opti.p], [ca.vec(v) for v in used.values()])(np.arange(self._np))
        where = [where] if isinstance(where, ca.DM) else where
        self._positions = {k: np.asarray(w, dtype=float).ravel().astype(int)
                           for k, w in zip(used, where, strict=True)}
        self._bounds_call = InPlaceCall(bounds)
        self._affine = AffineMap.of(bounds)
        self._last_numbers, self._last_vector, self._last_bounds = {}, None, None

    def vector(self, numbers: dict) -> np.ndarray:
        """``p`` from the named parameters' numbers: what ``pack`` gives. A read-only array
        given again is where the last vector put it: not placed again."""
        last = self._last_numbers
        p = np.empty(self._np) if self._last_vector is None else self._last_vector.copy()
        for name, positions in self._positions.items():
            value = numbers[name]
            if value is last.get(name) and isinstance(value, np.ndarray) and not value.flags.writeable:
                continue
            p[positions] = np.ravel(np.asarray(value, dtype=float), order="F")
        self._last_numbers, self._last_vector = {name: numbers[name] for name in self._positions}, p
        return p

    def bounds(self, p) -> tuple[np.ndarray, np.ndarray]:
        """``(lbg, ubg)`` at ``p``, 1-D (read-only where kept from the call before)."""
        if self._affine is None:
            lbg, ubg = self._bounds_call(p)
            return lbg.ravel(order="F"), ubg.ravel(order="F")
        key = np.asarray(p, dtype=float)[self._affine.inputs].tobytes()  # what they read of p
        if self._last_bounds is None or self._last_bounds[0] != key:
            both = self._affine(p)
            both.flags.writeable = False
            half = both.size // 2
            self._last_bounds = (key, both[:half], both[half:])
        return self._last_bounds[1], self._last_bounds[2]

"""Collocation schemes by name: ``trapezoidal``, ``hermite-simpson``, ``legendre-D``, ``radau-D``."""

from __future__ import annotations

import re
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["Scheme", "SCHEME_NAMES", "DEFAULT_SCHEME"]

SCHEME_NAMES = ("trapezoidal", "hermite-simpson",
                *(f"{family}-{d}" for family in ("legendre", "radau") for d in range(2, 6)))
# On a grid of nodes at fixed p, the trapezoidal scheme evaluates the dynamics
# at the nodes only, where they are known exactly: the cheapest NLP, and the
# model exact (ocp/problem.py). The others add points inside the intervals.
DEFAULT_SCHEME = "trapezoidal"


@dataclass(frozen=True)
class Scheme:
    """A collocation scheme: ``family`` and polynomial ``degree``."""

    family: str
    degree: int

    @classmethod
    def parse(cls, name: str | Scheme) -> Scheme:
        """A ``Scheme`` from its name (``SCHEME_NAMES``); anything else is a ValueError."""
        if isinstance(name, Scheme):
            return name
        text = str(name).strip().lower()
        if text == "trapezoidal":
            return cls("trapezoidal", 1)
        if text in ("hermite-simpson", "hermite_simpson"):
            return cls("hermite-simpson", 3)
        m = re.fullmatch(r"(legendre|radau)-?([2-5])", text)
        if m:
            return cls(m.group(1), int(m.group(2)))
        raise ValueError(f"unknown collocation scheme {name!r}: choose one of {', '.join(SCHEME_NAMES)}")

    @property
    def name(self) -> str:
        """The scheme's name as ``parse`` takes it."""
        if self.family in ("trapezoidal", "hermite-simpson"):
            return self.family
        return f"{self.family}-{self.degree}"

    @property
    def has_interior_points(self) -> bool:
        """Whether the scheme evaluates the dynamics inside the intervals (not only at the nodes)."""
        return self.family != "trapezoidal"

    def local_points(self) -> np.ndarray:
        """Evaluation points of one interval as fractions of it: (0, 1) for
        trapezoidal, (0, 1/2, 1) for Hermite-Simpson (the ends shared with the
        neighbours), the collocation points otherwise."""
        if self.family == "trapezoidal":
            return np.array([0.0, 1.0])
        if self.family == "hermite-simpson":
            return np.array([0.0, 0.5, 1.0])
        return np.array(ca.collocation_points(self.degree, self.family))

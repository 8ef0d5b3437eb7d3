"""The NLP as IPOPT evaluates it: ``(x, p) -> (f, g)``, as scalar operations (SX) or the matrix graph (MX)."""

from __future__ import annotations

import re

import casadi as ca

__all__ = ["nlp_oracle", "ipopt_solver", "SX_PER_VARIABLE"]

# IPOPT evaluates the NLP expanded to scalar operations (SX) 1.2-1.7x faster than as the
# matrix graph (MX), but generating the derivatives of a large SX graph is slow: with the
# drive or the traction limits on a Gauss or Hermite-Simpson grid (the per-interval
# polynomials of many outputs: 110-220 operations per variable) a build took 2.1-6.5 s
# against 0.8-3.1 s as MX, for a solve 1.1-1.5x slower (a refinement round, a sized drive:
# one build, one solve). Above this many operations per variable the NLP stays MX (plain
# limits on any grid, and any limits on the trapezoidal grid: 12-55).
SX_PER_VARIABLE = 100


def nlp_oracle(nlp: dict) -> ca.Function:
    """The NLP ``(x, p) -> (f, g)`` for IPOPT: expanded to scalar operations (the fastest
    to evaluate) unless that takes more than ``SX_PER_VARIABLE`` of them per variable,
    where generating its derivatives would cost more than the solve gains (see its notes)."""
    mx = ca.Function("velocity_profile", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]], ["x", "p"], ["f", "g"])
    sx = mx.expand()
    return sx if sx.n_instructions() <= SX_PER_VARIABLE * nlp["x"].numel() else mx


def ipopt_solver(oracle: ca.Function, settings: dict, own: dict) -> ca.Function:
    """``nlpsol`` of ``oracle`` by IPOPT with ``settings``; ValueError where IPOPT refuses one of
    its options (``own``: the caller's, named in it), not CasADi's RuntimeError."""
    try:
        return ca.nlpsol("velocity_profile", "ipopt", oracle, settings)
    except RuntimeError as exc:
        last = [line for line in str(exc).splitlines() if line.strip()][-1:] or [str(exc)]
        reason = re.sub(r"^.*?\.cpp:\d+:\s*", "", last[0]).strip()  # CasADi's source place
        raise ValueError(f"IPOPT refuses the options {own}: {reason}") from None

"""``WarmNewton``: a warm re-solve by Newton's method on the KKT conditions of the last active set.

After a small change of the parameters (a sweep's next ``gamma``, ``T``,
limit or design) the optimum usually keeps its active set: the same bounds
and limits bind, with other multipliers. Then the optimum is a root of the
KKT conditions with that set held as equalities and the others left out,

    grad f + J^T lam_g + lam_x = 0  (the free variables),
    x = bound  (the held ones),   g = bound  (the held rows),   lam_g = 0  (the others),

and Newton's method from the last optimum finds it in a few steps (5 at
N = 100 on the paper's path after gamma moved 0.01 rad), each a factorisation
of the KKT matrix of the free variables and the held rows
(``util.bordered_band``: 0.1-0.2 ms against IPOPT's 0.95 ms an iteration).
Where the first step does not shrink the residual enough, the way from the
last parameters to the new ones is walked in parts (halves, quarters...), each
part's root the next part's start: the continuation of the parametric NLP, as
real-time iterations use (the first step is the tangent predictor).

The root is accepted only as a minimum of the whole NLP:

- the KKT residual within ``TOLERANCE`` (IPOPT's tolerance);
- every bound and limit left out strictly inside (none reached), every held
  inequality's multiplier of its own sign (none let go);
- the KKT matrix at the root with a minimum's inertia: one negative eigenvalue
  per held row, the Hessian positive on their null space. The determinant's
  sign, from each step's factorisation, shows an odd number of negative
  curvatures (on the way too: a start too far); at the root the negative
  eigenvalues are counted (``util.second_order``), which an even number (a
  maximum of two variables) does not pass. A radau-3 grid at N = 50 on the
  slope has a root of the last active set that is a saddle (one negative
  curvature), 2.5e-7 above IPOPT's optimum, where one more inequality binds.

A root that reaches a bound or a limit, or lets a held one go (its multiplier
of the other sign), is solved again from there with the set changed so (a
primal-dual active-set step), up to ``_ACTIVE_SET_UPDATES`` times: as a torque
limit tightens step by step in a sizing sweep, more nodes bind at each step
(``benchmarks/bench_ocp.py`` part 6: 11-13 of 14-16 steps solved so). Anything else (a step
diverged, a singular KKT matrix, a saddle, the updates spent) leaves the
re-solve to IPOPT, warm as before.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import casadi as ca
import numpy as np

from ..util.bordered_band import BorderedBand
from ..util.in_place import InPlaceCall
from ..util.second_order import SecondOrderCheck

__all__ = ["WarmNewton", "NewtonAttempt", "newton_applies", "NEWTON_STATUS", "TOLERANCE", "MAX_STEPS"]

NEWTON_STATUS = "Newton_Converged"  # OptimalProfile.status of a re-solve found here
TOLERANCE = 1e-9  # largest KKT residual accepted (IPOPT's tol in IPOPT_DEFAULTS)
MAX_STEPS = 12  # Newton steps at one point of the way
# Each step must shrink the residual this much: quadratically, or by 4 a step near a
# root whose Jacobian is all but singular (on Radau grids at N = 50, where the first
# interval's duration trades against the wait at the start); less is no convergence.
_CONTRACTION = 0.5
_ON_THE_WAY = 1e-3  # the residual where a part of the way ends (the next one starts there)
_SHORTEST_PART = 1 / 8  # of the way from the last parameters
_SYSTEMS_KEPT = 8  # active sets whose ordering is kept (a sweep's few)
# A root that reaches a bound or lets one go is solved again with the set changed so, from
# there, up to this many times (a primal-dual active-set step each).
_ACTIVE_SET_UPDATES = 3


def newton_applies(fixed_duration: bool, oracle: ca.Function) -> bool:
    """Whether a warm re-solve tries Newton's method first: at a fixed duration, where the
    active set mostly stays (the time objectives' limits bind at other nodes after any change:
    it failed 5 of 6 cases, for 1.2-1.7x IPOPT's warm time), and on an NLP of scalar operations
    (as matrix operations a step took 14 ms at N = 60 with a drive, IPOPT's iteration 15 ms)."""
    return fixed_duration and oracle.is_a("SXFunction")


@dataclass(frozen=True)
class NewtonAttempt:
    """What a Newton re-solve gave: ``optimum`` (``x``, ``lam_g``, ``lam_x``, ``g`` and the
    bounds, as a warm start wants them) or ``None``, the steps and the time it took (s)."""

    optimum: dict | None
    steps: int
    seconds: float


class _KKT(NamedTuple):
    """``call(x, lam_g, p) -> (grad, g, kkt)``: the Lagrangian's gradient (the bounds' terms left
    out), the constraints and the KKT matrix's nonzeros, whose rows and columns are ``rows``,
    ``cols``; ``nx`` variables, ``ng`` constraint rows."""

    call: InPlaceCall
    rows: np.ndarray
    cols: np.ndarray
    nx: int
    ng: int


class WarmNewton:
    """Newton's method on the KKT conditions of ``oracle``, ``(x, p) -> (f, g)``.

    Parameters
    ----------
    oracle : casadi.Function
        The NLP as IPOPT sees it (SX or MX).
    """

    def __init__(self, oracle: ca.Function):
        self._oracle = oracle
        self._systems: dict[bytes, tuple] = {}  # by active set: its KKT matrix, which nonzeros

    @cached_property
    def _kkt(self) -> _KKT:
        """The KKT conditions' function and its matrix's structure, built at the first solve."""
        oracle = self._oracle
        nx, ng, npar = (oracle.nnz_in(0), oracle.nnz_out(1), oracle.nnz_in(1))
        sym = ca.SX.sym if oracle.is_a("SXFunction") else ca.MX.sym
        x, lam_g, p = sym("x", nx), sym("lam_g", ng), sym("p", npar)
        f, g = oracle(x, p)
        hessian, grad = ca.hessian(f + ca.dot(lam_g, g), x)
        jacobian = ca.jacobian(g, x)
        kkt = ca.blockcat([[hessian, jacobian.T], [jacobian, ca.DM(ng, ng)]])
        structure = kkt.sparsity()
        values = kkt.nz[:] if isinstance(kkt, ca.MX) else ca.vertcat(*kkt.nonzeros())
        call = InPlaceCall(ca.Function("kkt", [x, lam_g, p], [grad, g, values], ["x", "lam_g", "p"],
                                       ["grad", "g", "kkt"]))
        return _KKT(call, np.asarray(structure.row(), dtype=np.int64),
                    np.repeat(np.arange(nx + ng), np.diff(structure.colind())), nx, ng)

    def solve(self, last: dict, at: dict) -> NewtonAttempt:
        """The optimum at ``at`` (``p``, ``lbx``, ``ubx``, ``lbg``, ``ubg``) from ``last`` (``x``,
        ``lam_g``, ``lam_x``, ``g`` and the same of its own), by the continuation of its active
        set and up to ``_ACTIVE_SET_UPDATES`` changes of it, or none (module notes). The first
        call builds the KKT conditions' derivatives (0.03-0.3 s), outside the time reported."""
        self._kkt  # noqa: B018 (built, untimed)
        t0 = time.perf_counter()
        found, steps = self._solve(last, at["p"], at["lbx"], at["ubx"], at["lbg"], at["ubg"])
        optimum = None if found is None else dict(zip(("x", "lam_g", "lam_x", "g"), found, strict=True)) | at
        return NewtonAttempt(optimum, steps, time.perf_counter() - t0)

    def _solve(self, last: dict, pvec, lbx, ubx, lbg, ubg) -> tuple[tuple | None, int]:
        fixed, equal = lbx == ubx, lbg == ubg
        held = (*_held(last["x"], last["lam_x"], last["lbx"], last["ubx"], fixed),
                *_held(last["g"], last["lam_g"], last["lbg"], last["ubg"], equal))
        x, lam_g = _onto(held, last["x"], last["lam_g"], lbx, ubx)
        at_old = _held_values(held, last["lbg"], last["ubg"])
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(at_old))):
            return None, 0
        corrector = self._corrector(held)
        found = self._walk(corrector, x, lam_g, last["p"], pvec, at_old, _held_values(held, lbg, ubg))
        steps = corrector.steps
        for update in range(_ACTIVE_SET_UPDATES + 1):
            if found is None:
                return None, steps
            x, lam_g, grad, g = found
            lam_x = np.where(held[0] | held[1], -grad.ravel(), 0.0)
            changed = _active_set_change(held, x, g.ravel(), lam_x, lam_g, lbx, ubx, lbg, ubg, fixed, equal)
            if changed is None:  # every check passed
                return (x, lam_g, lam_x, g.ravel()), steps
            if update == _ACTIVE_SET_UPDATES:
                return None, steps
            # A bound reached or let go at the new parameters: that set, from this root.
            held = changed
            x, lam_g = _onto(held, x, lam_g, lbx, ubx)
            corrector = self._corrector(held)
            try:
                found = corrector(x, lam_g, pvec, _held_values(held, lbg, ubg), final=True)
            except _Saddle:
                found = None
            steps += corrector.steps
        return None, steps

    def _corrector(self, held: tuple) -> _Corrector:
        held_x, held_g = held[0] | held[1], held[2] | held[3]
        return _Corrector(self._kkt.call, *self._system(held_x, held_g), np.flatnonzero(~held_x),
                          np.flatnonzero(held_g))

    @staticmethod
    def _walk(corrector: _Corrector, x, lam_g, p_from, p_to, at_from, at_to) -> tuple | None:
        """The root at ``p_to`` from the one at ``p_from``: along the straight line between
        them, in as few parts as converge (gamma up 0.01 rad at N = 200 moved the wait 0.38 s,
        beyond the reach of Newton's method from the last optimum, but not from halfway)."""
        done, part = 0.0, 1.0
        while done < 1.0:
            to = min(1.0, done + part)
            try:
                found = corrector(x, lam_g, (1 - to) * p_from + to * p_to, (1 - to) * at_from + to * at_to,
                                  final=to == 1.0)
            except _Saddle:
                return None
            if found is None:
                part /= 2
                if part < _SHORTEST_PART:
                    return None
                continue
            x, lam_g, grad, g = found
            done = to
        return x, lam_g, grad, g

    @cached_property
    def _border(self) -> np.ndarray:
        """The border rows of the whole KKT matrix (every variable and row), found once: an
        active set's matrix takes those it keeps, and orders its band afresh (1.1-2.4 ms at
        N = 50-400 against 2.3-4.4 ms with a search of its own, the same bandwidths)."""
        kkt = self._kkt
        return BorderedBand(kkt.rows, kkt.cols, kkt.nx + kkt.ng).in_border

    def _system(self, held_x: np.ndarray, held_g: np.ndarray) -> tuple:
        """The KKT matrix of the free variables and the held rows, as a ``BorderedBand``,
        which of the full matrix's nonzeros are its, and its ``SecondOrderCheck``; once per
        active set."""
        key = np.packbits(np.concatenate([held_x, held_g])).tobytes()
        if key not in self._systems:
            kkt = self._kkt
            keep = np.concatenate([np.flatnonzero(~held_x), kkt.nx + np.flatnonzero(held_g)])
            index = np.full(kkt.nx + kkt.ng, -1)
            index[keep] = np.arange(keep.size)
            entries = np.flatnonzero((index[kkt.rows] >= 0) & (index[kkt.cols] >= 0))
            rows, cols = index[kkt.rows[entries]], index[kkt.cols[entries]]
            matrix = BorderedBand(rows, cols, keep.size, border=self._border[keep])  # the whole's: no search
            if len(self._systems) >= _SYSTEMS_KEPT:
                self._systems.pop(next(iter(self._systems)))
            self._systems[key] = (matrix, entries, SecondOrderCheck(matrix, rows, cols, int(np.sum(~held_x))))
        return self._systems[key]


class _Saddle(Exception):
    """The KKT matrix's inertia is not a minimum's."""


class _Corrector:
    """Newton's method on the KKT conditions of one active set, at given parameters."""

    def __init__(self, kkt: InPlaceCall, matrix: BorderedBand, entries, second_order: SecondOrderCheck,
                 free, rows):
        self._kkt, self._matrix, self._entries, self._free, self._rows = kkt, matrix, entries, free, rows
        # At a strict minimum the KKT matrix has one negative eigenvalue per held row and no
        # other (the Hessian positive on the held rows' null space), so its determinant has
        # this sign: the factorisation at each step checks it (an odd count of negative
        # curvatures), and at the root the count itself is checked (``second_order``).
        self._inertia = (-1.0) ** rows.size
        self._second_order = second_order
        self.steps = 0  # taken in all, on every part of the way

    def __call__(self, x, lam_g, pvec, at_g, final: bool):
        """``(x, lam_g, grad, g)`` within ``TOLERANCE`` (``_ON_THE_WAY`` where not ``final``),
        or ``None`` where a step fails to shrink the residual by ``_CONTRACTION`` (the start
        beyond Newton's reach) or ``MAX_STEPS`` do not reach it."""
        free, rows, n_free = self._free, self._rows, self._free.size
        tolerance = TOLERANCE if final else _ON_THE_WAY
        x, lam_g = x.copy(), lam_g.copy()
        previous = np.inf
        for steps in range(MAX_STEPS + 1):
            grad, g, kkt = self._kkt(x, lam_g, pvec)
            residual = np.concatenate([grad.ravel()[free], g.ravel()[rows] - at_g])
            with np.errstate(over="ignore", invalid="ignore"):  # a step that diverged: inf or NaN
                size = float(np.linalg.norm(residual))
            if not (np.isfinite(size) and size <= _CONTRACTION * previous):
                return None
            converged = np.max(np.abs(residual), initial=0.0) <= tolerance
            if converged and not final:  # a part of the way: only the last root's inertia counts
                return x, lam_g, grad, g
            if steps == MAX_STEPS and not converged:
                return None
            data = kkt.ravel()[self._entries]
            try:  # factored at the root too: its inertia is the one that counts
                step, sign = self._matrix.solve(data, residual)
            except np.linalg.LinAlgError:
                return None
            if sign != self._inertia:
                # Negative curvature: at the root, a saddle (no point of the way helps); on
                # the way, a start too far (the first one, the last optimum at the new
                # parameters, had it at N = 200), from which the step may lead astray.
                if converged:
                    raise _Saddle
                return None
            if converged:
                if not self._second_order.check(data):  # an even count of negative curvatures
                    raise _Saddle
                return x, lam_g, grad, g
            self.steps += 1
            x[free] -= step[:n_free]
            lam_g[rows] -= step[n_free:]
            previous = size
        return None


def _held(value, lam, lower, upper, equal) -> tuple[np.ndarray, np.ndarray]:
    """The bounds held at an interior-point optimum: those whose multiplier outweighs
    the slack (there the barrier leaves slack times multiplier tiny, so one of them is),
    and the equalities (as held at the lower bound)."""
    lo = equal | ((lam < 0) & (value - lower < -lam))
    hi = ~equal & (lam > 0) & (upper - value < lam)
    return lo, hi


def _onto(held: tuple, x, lam_g, lbx, ubx) -> tuple[np.ndarray, np.ndarray]:
    """The held variables at their bounds and the multipliers of the rows left out at zero:
    what is left to solve for is the free variables and the held rows' multipliers."""
    x_lo, x_hi, g_lo, g_hi = held
    return np.where(x_hi, ubx, np.where(x_lo, lbx, x)), np.where(g_lo | g_hi, lam_g, 0.0)


def _held_values(held: tuple, lbg, ubg) -> np.ndarray:
    """The bounds the held rows are held at."""
    _, _, g_lo, g_hi = held
    return np.where(g_hi, ubg, lbg)[g_lo | g_hi]


def _active_set_change(held: tuple, x, g, lam_x, lam_g, lbx, ubx, lbg, ubg, fixed, equal) -> tuple | None:
    """``None`` where the root is a solution of the whole NLP with this active set: every
    variable and row not held strictly inside its bounds, every held inequality's multiplier
    of its own sign (CasADi's: negative at a lower bound). Else the set with the bounds
    reached added and those let go (a multiplier of the other sign, or zero) dropped."""
    x_lo, x_hi, g_lo, g_hi = held
    free_x, free_g = ~(x_lo | x_hi), ~(g_lo | g_hi)
    reached = (free_x & (x <= lbx), free_x & (x >= ubx), free_g & (g <= lbg), free_g & (g >= ubg))
    let_go = (x_lo & ~fixed & (lam_x >= 0), x_hi & (lam_x <= 0),
              g_lo & ~equal & (lam_g >= 0), g_hi & (lam_g <= 0))
    if not any(np.any(r) for r in reached + let_go):
        return None
    return tuple(h & ~go | r for h, r, go in zip(held, reached, let_go, strict=True))

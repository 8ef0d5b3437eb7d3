"""The numbers of the min-time cone programs (``conic_min_time.py``): Clarabel's ``P, q, A, b`` and cones.

Variables, per problem of ``N`` intervals: ``u`` (N+1, d2p/dt2 at the nodes),
``b`` (N+1, ``dp^2``), ``s`` (N+1, ``s <= sqrt(b)``), ``t`` (N, interval
times). Clarabel's form is ``min 1/2 x'Px + q'x`` s.t. ``A x + s = b``, ``s``
in a product of cones: zero (equalities), non-negative (linear
inequalities), second-order. A rotated cone ``x y >= |z|^2`` (``x, y >= 0``)
is the second-order cone ``(x + y, 2 z, x - y)``.

Every output is ``Y = A u + B b + C(gamma)`` at the nodes
(``PathModel.node_values``); the pattern of the constraint matrix depends
on the grid, the limits and the stage only, never on the numbers, so a
solver built once is updated in place (``_csc`` keeps every entry, zeros too,
in one order).

Friction, per drive wheel as the NLP has it (``transcription.py``):
``F_long_i^2 + (rho_i lam_perp)^2 <= mu^2 N_i^2`` with the side force shared
in proportion to the loads, ``rho_i = N_i / (N1 + N2)``: a cone once the
shares ``rho`` are numbers, which the caller iterates to their fixed point.
(A model without ``F_long`` has the axle's cone ``|(lam1, lam2)| <= mu (N1 + N2)``.)
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy import sparse

from .conditions import RouteConditions

__all__ = ["conic_applies", "constraints", "objective", "node_output", "load_shares", "cone_list",
           "variables", "route_conditions"]


@cache
def variables(N: int) -> dict[str, np.ndarray]:
    """Positions of ``u, b, s, t`` in the primal vector of ``N`` intervals (read-only, shared)."""
    nodes = np.arange(N + 1)
    found = {"u": nodes, "b": N + 1 + nodes, "s": 2 * (N + 1) + nodes, "t": 3 * (N + 1) + np.arange(N)}
    for positions in found.values():
        positions.setflags(write=False)
    return found | {"n": 3 * (N + 1) + N}


def node_output(V: np.ndarray, columns: dict, name: str, gamma: float):
    """``(A, B, C(gamma))`` of output ``name`` at the nodes, each (N+1,)."""
    Vn = V[columns[name]]
    return Vn[0], Vn[1], Vn[2] * np.cos(gamma) + Vn[3] * np.sin(gamma)


def objective(V: np.ndarray, columns: dict, N: int, gamma: float, weights: np.ndarray | None,
              matrix: bool = True):
    """``(P, q)``: ``sum t_k``, plus the effort ``sum_k w_k (M1_k^2 + M2_k^2)`` with
    node weights ``w`` (s / (N m)^2) unless ``weights`` is None; P upper triangular.
    ``P`` does not depend on ``gamma``; without ``matrix`` it is None."""
    ix = variables(N)
    q = np.zeros(ix["n"])
    q[ix["t"]] = 1.0
    vals = np.zeros(3 * (N + 1)) if matrix else None
    if weights is not None:
        for name in ("M1", "M2"):  # w (a u + bb b + c)^2 = 1/2 x'Px + q'x + const
            a, bb, c = node_output(V, columns, name, gamma)
            if matrix:
                vals += 2 * np.tile(weights, 3) * np.r_[a * a, a * bb, bb * bb]
            q[ix["u"]] += 2 * weights * a * c
            q[ix["b"]] += 2 * weights * bb * c
    if not matrix:
        return None, q
    rows, cols = np.r_[ix["u"], ix["u"], ix["b"]], np.r_[ix["u"], ix["b"], ix["b"]]
    return _csc(rows, cols, vals, (ix["n"], ix["n"])), q


def constraints(V: np.ndarray, columns: dict, widths: np.ndarray, values: dict,
                shares: np.ndarray | None = None, matrix: bool = True):
    """``(A, b, cones, groups)``: the defects and rest at both ends, the limits of
    ``values`` (``torque_limit``, ``wheel_speed_limit``, ``friction`` with the load
    ``shares`` (2, N+1), ``lift_off``) and the time cones; ``groups`` maps each
    limit's name to its rows ``(start, stop)``. ``A`` does not depend on ``gamma``
    or the limit values other than ``friction``; without ``matrix`` it is None
    (a re-solve that changes only those needs ``b``)."""
    N, w = widths.size, widths
    ix = variables(N)
    iu, ib, is_, it = ix["u"], ix["b"], ix["s"], ix["t"]
    gamma = values["gamma"]
    rows, cols, vals, rhs, cones, groups = [], [], [], [], [], {}
    count = [0]

    def out(name):
        return node_output(V, columns, name, gamma)

    def block(J, d, entries, b):
        """``J`` repeats of ``d`` rows; ``entries``: (row in the repeat, columns (J,),
        values (J,)), empty without the matrix; ``b``: (J, d) or broadcastable."""
        for r, c, v in entries:
            rows.append(count[0] + d * np.arange(J) + r)
            cols.append(np.broadcast_to(np.asarray(c), (J,)))
            vals.append(np.broadcast_to(np.asarray(v, dtype=float), (J,)))
        b = np.asarray(b, dtype=float)
        rhs.append(b.ravel() if b.shape == (J, d) else np.broadcast_to(b, (J, d)).ravel())
        count[0] += J * d

    # ---- equalities: u_k + u_k+1 = (b_k+1 - b_k)/dp_k; rest at both ends
    block(N, 1, [(0, iu[:-1], 1.0), (0, iu[1:], 1.0), (0, ib[:-1], 1 / w), (0, ib[1:], -1 / w)]
          if matrix else (), 0.0)
    block(4, 1, [(0, [ib[0], ib[-1], is_[0], is_[-1]], 1.0)] if matrix else (), 0.0)
    cones.append(("zero", N + 4))
    # ---- linear inequalities: torque box, wheel speeds, lift-off
    tau, start = values["torque_limit"], count[0]
    groups["torque_limit"] = (start, start + 4 * (N + 1))
    for name in ("M1", "M2"):
        a, bb, c = out(name)
        for sign in (1.0, -1.0):
            block(N + 1, 1, [(0, iu, sign * a), (0, ib, sign * bb)] if matrix else (),
                  (tau - sign * c)[:, None])
    D = np.maximum(np.abs(V[columns["dalpha1"]][0]), np.abs(V[columns["dalpha2"]][0]))[1:-1]
    b_max = (values["wheel_speed_limit"] / np.maximum(D, 1e-9)) ** 2
    groups["wheel_speed_limit"] = (count[0], count[0] + N - 1)
    block(N - 1, 1, [(0, ib[1:-1], 1.0)] if matrix else (), b_max[:, None])
    if "lift_off" in values:  # N_i >= margin
        groups["lift_off"] = (count[0], count[0] + 3 * (N + 1))
        for name in ("N1", "N2", "N3"):
            a, bb, c = out(name)
            block(N + 1, 1, [(0, iu, -a), (0, ib, -bb)] if matrix else (), (c - values["lift_off"])[:, None])
    cones.append(("nonneg", count[0] - start))
    # ---- cones: friction, s^2 <= b, time
    if "friction" in values:
        mu = values["friction"]
        groups["friction"] = (count[0], count[0] + 3 * (N + 1) * (2 if "F_long1" in columns else 1))
        if "F_long1" in columns:
            (ap, bp, cp) = out("lam_perp")
            for i in (1, 2):
                (aN, bN, cN), (aF, bF, cF), rho = out(f"N{i}"), out(f"F_long{i}"), shares[i - 1]
                block(N + 1, 3, [(0, iu, -mu * aN), (0, ib, -mu * bN), (1, iu, -aF), (1, ib, -bF),
                                 (2, iu, -rho * ap), (2, ib, -rho * bp)] if matrix else (),
                      np.column_stack([mu * cN, cF, rho * cp]))
                cones.append(("soc", 3, N + 1))
        else:
            (aN1, bN1, cN1), (aN2, bN2, cN2) = out("N1"), out("N2")
            (al1, bl1, cl1), (al2, bl2, cl2) = out("lam1"), out("lam2")
            block(N + 1, 3, [(0, iu, -mu * (aN1 + aN2)), (0, ib, -mu * (bN1 + bN2)),
                             (1, iu, -al1), (1, ib, -bl1), (2, iu, -al2), (2, ib, -bl2)] if matrix else (),
                  np.column_stack([mu * (cN1 + cN2), cl1, cl2]))
            cones.append(("soc", 3, N + 1))
    # (b + 1, 2 s, b - 1): s^2 <= b
    block(N - 1, 3, [(0, ib[1:-1], -1.0), (1, is_[1:-1], -2.0), (2, ib[1:-1], -1.0)] if matrix else (),
          [1.0, 0.0, -1.0])
    cones.append(("soc", 3, N - 1))
    # (t + y, 2 sqrt(2 dp), t - y): t y >= 2 dp, y = s_k + s_k+1
    block(N, 3, [(0, it, -1.0), (0, is_[:-1], -1.0), (0, is_[1:], -1.0),
                 (2, it, -1.0), (2, is_[:-1], 1.0), (2, is_[1:], 1.0)] if matrix else (),
          _time_cone_offsets(w))
    cones.append(("soc", 3, N))
    A = _csc(*(np.concatenate(x) for x in (rows, cols, vals)), (count[0], ix["n"])) if matrix else None
    return A, np.concatenate(rhs), cones, groups


def _time_cone_offsets(w: np.ndarray) -> np.ndarray:
    """``(0, 2 sqrt(2 dp_k), 0)`` a row: the time cones' constant part."""
    offsets = np.zeros((w.size, 3))
    offsets[:, 1] = 2 * np.sqrt(2 * w)
    return offsets


def load_shares(V: np.ndarray, columns: dict, gamma: float, u, b) -> np.ndarray:
    """``rho_i = N_i / (N1 + N2)`` at the nodes for ``(u, b)``: (2, N+1)."""
    loads = [a * u + bb * b + c for a, bb, c in (node_output(V, columns, n, gamma) for n in ("N1", "N2"))]
    total = loads[0] + loads[1]
    return np.vstack(loads) / np.where(np.abs(total) > 1e-12, total, 1e-12)


def cone_list(spec, clarabel) -> list:
    """Clarabel's cone objects from ``(kind, size[, repeats])`` items."""
    made = []
    for item in spec:
        if item[0] == "zero":
            made.append(clarabel.ZeroConeT(item[1]))
        elif item[0] == "nonneg":
            made.append(clarabel.NonnegativeConeT(item[1]))
        else:
            made += [clarabel.SecondOrderConeT(item[1]) for _ in range(item[2])]
    return made


def route_conditions(path) -> list[str]:
    """What a route asks of the motion beyond the robot's limits (per-segment grades,
    speed limits, frictions; moving ends), and curvature jumps, whose torques jump at a
    node (the cone program has one output per node, the NLP one per side), by name;
    empty for a plain path."""
    c = RouteConditions.of(path)
    return [name for asks, name in ((c.has_grades, "grades"), (c.has_speed_limits, "speed limits"),
                                    (c.has_frictions, "frictions"), (c.moving_ends, "moving ends"),
                                    (bool(getattr(path, "curvature_jumps", ())), "curvature jumps"))
            if asks]


def conic_applies(path, objective: str, limits, scheme: str | None) -> bool:
    """Whether the cone program solves this problem: min-time on the trapezoidal scheme,
    a path that asks nothing of its own (``route_conditions``), no drive."""
    return (objective == "min-time" and scheme in (None, "trapezoidal") and not route_conditions(path)
            and not set(limits or ()) & {"drive", "current_rms"})


def _csc(rows, cols, vals, shape) -> sparse.csc_matrix:
    """A CSC matrix with every entry kept (zeros too) in (column, row) order: the
    same pattern gives the same ``data`` order, for Clarabel's updates."""
    order = np.lexsort((rows, cols))
    indptr = np.r_[0, np.cumsum(np.bincount(cols, minlength=shape[1]))]
    return sparse.csc_matrix((vals[order], rows[order], indptr), shape=shape)

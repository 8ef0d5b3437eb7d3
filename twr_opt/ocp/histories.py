"""Full time histories of a motion along the path from ``(t, p, dp, ddp)``.

Shared by the optimal profiles and their dense sampling: the columns are
those of the paper's case (``twr-opt paper``), computed from the path
dynamics (torques, multipliers, loads) and the geometric splines (bracket
and wheel angles).
"""

from __future__ import annotations

import numpy as np

from ..paper.case import CSV_COLUMNS
from .path_dynamics import PathDynamics

__all__ = ["motion_histories", "HISTORY_COLUMNS"]

# The columns of the paper's case (one list for every CSV of time histories).
HISTORY_COLUMNS = CSV_COLUMNS


def motion_histories(dynamics: PathDynamics, t, p, dp, ddp, gamma: float,
                     params: np.ndarray, beta=None) -> dict[str, np.ndarray]:
    """Every column of ``HISTORY_COLUMNS`` (SI units) at the samples given.

    ``p, dp, ddp``: path parameter and its first two time derivatives at the
    times ``t`` (s), 1-D arrays of one length; ``beta`` the heading (rad),
    by default the exact one of the geometry.
    """
    t, p, dp, ddp = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (t, p, dp, ddp))
    out = dynamics.evaluate(p, dp, ddp, gamma, params, beta=beta)
    tracking = dynamics.tracking
    n = p.size
    psi = out["psi"]
    geometry = tracking.functions["geometry"].map(n)
    g = [np.asarray(v).ravel() for v in geometry(p[None], out["beta"][None], psi[None])]
    dpsi_dp, dalpha3_dp = g[2], g[5]
    H = tracking.path.sample(p)["P"]
    beta = out["beta"]
    cols = {
        "t": t, "p": p,
        "x_A": H[:, 0] - tracking.d * np.cos(beta), "y_A": H[:, 1] - tracking.d * np.sin(beta),
        "x_H": H[:, 0], "y_H": H[:, 1],
        "beta": beta, "dbeta": out["dbeta"], "ddbeta": out["ddbeta"],
        "psi": psi, "dpsi": dpsi_dp * dp,
        "alpha1": dynamics.spline_at("alpha1", p),
        "alpha2": dynamics.spline_at("alpha2", p),
        "alpha3": dynamics.spline_at("alpha3", p),
        "dalpha1": out["dalpha1"], "dalpha2": out["dalpha2"], "dalpha3": dalpha3_dp * dp,
        "v_A": out["v_A"], "dv_A": out["dv_A"],
    }
    for k in ("M1", "M2", "lam1", "lam2", "N1", "N2", "N3", "mu1", "mu2"):
        cols[k] = out[k]
    cols["ddalpha1"], cols["ddalpha2"] = out["ddalpha1"], out["ddalpha2"]  # for the drives
    cols["dp"], cols["ddp"] = dp, ddp
    return cols

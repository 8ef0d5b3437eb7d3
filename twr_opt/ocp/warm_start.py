"""IPOPT's options for a warm start from the previous optimum (primal and dual)."""

from __future__ import annotations

from .collocation import Scheme
from .spec import Objective

__all__ = ["warm_start_options"]


def _warm_start(push: float, mu_oracle: str) -> dict:
    pushes = ("bound_push", "bound_frac", "slack_bound_push", "slack_bound_frac", "mult_bound_push")
    return {"warm_start_init_point": "yes", **{f"warm_start_{k}": push for k in pushes},
            "mu_init": 1e-2, "mu_oracle": mu_oracle}


# Warm starts from the previous optimum (primal and dual), a little inside the bounds: a small
# change of gamma or of the design moves the wait and the active limits. (``mu_init`` acts only
# under the monotone barrier rule: under the adaptive one, the default, 1e-2, 1e-4 and 1e-6 gave
# the same iterates at N = 100.) Measured with gamma changed by 0.01 rad and back on the
# paper's path (bench_ocp.py, and a grid of objectives, schemes, limits and N = 60, 150, 200):
# - a fixed duration on the trapezoidal grid (the default min-torque): pushes 1e-3 and LOQO's
#   barrier rule, 4 iterations (the quality-function oracle: 4-5, ~10 % slower);
# - a fixed duration on the Gauss and Hermite-Simpson grids: pushes 1e-2 and the quality
#   function, 5-9 iterations, 0.09-0.22 of a cold solve (with LOQO: 12-108, up to 1.45 of cold);
# - the time objectives: pushes 1e-3 and the quality function, 2539 iterations over the grid
#   against 3169 with pushes 1e-2 (55 against 16 on radau-3 with a drive) and 3962 cold; the
#   optimum as it is (pushes 1e-9, barrier 1e-7) took up to 1.35 of a cold solve.
_WARM_TRAPEZOIDAL_FIXED = _warm_start(1e-3, "loqo")
_WARM_FIXED = _warm_start(1e-2, "quality-function")
_WARM_TIME = _warm_start(1e-3, "quality-function")


def warm_start_options(objective: Objective, scheme: Scheme) -> dict:
    """The options a warm start of ``objective`` on ``scheme``'s grid adds to the cold ones."""
    if not objective.fixed_duration:
        return _WARM_TIME
    return _WARM_TRAPEZOIDAL_FIXED if scheme.family == "trapezoidal" else _WARM_FIXED

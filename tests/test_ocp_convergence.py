"""Paper min-torque (issue 4): convergence in N, agreement of the schemes, and the
optimum against the paper's own profile.

The instance: the paper's path and parameters, d = l5, T = 20 s, each layout,
gamma in {pi/24, 0}. One problem per (layout, scheme, N), solved for both
inclinations; each finer grid starts from the solution on the coarser one
(``guess=``: a solution seeds a solve on another grid or scheme), as a user
refining a grid would. The builds dominate the cost (about 3.5 s per radau-3
problem at N = 400 on the reference machine).
"""

import math
from functools import cache

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.paper.case import integrate, run_case
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

PARAMS = RobotParams.paper()
T = 20.0
GAMMAS = (math.pi / 24, 0.0)
LADDER = (50, 100, 200, 400)
LAYOUTS = [x.value for x in Layout]
# At N = 400 one scheme per family. Within a Gauss family the degree does not
# change the leading error: the control is piecewise linear for every
# degree, and that O(h) control error (O(h^2) in the cost) dominates, so the
# degrees differ far less than the families do (test_degrees_agree_within_each_family
# checks all eight Gauss schemes at N = 50, where a build costs a tenth as much).
FAMILY_SCHEMES = ("radau-3", "legendre-3", "hermite-simpson", "trapezoidal")


@cache
def dynamics(layout: str) -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), PARAMS, layout), wheel_loads="paper")


@cache
def solve(layout: str, scheme: str, N: int) -> dict:
    """Both inclinations on one problem, each from the next-coarser radau-3 solution."""
    problem = VelocityProfileProblem(dynamics(layout), "min-torque", scheme=scheme, intervals=N)
    coarser = solve(layout, "radau-3", N // 2) if N > min(LADDER) else None
    out = {}
    for gamma in GAMMAS:
        guess = None if coarser is None else coarser[gamma]
        result = problem.solve(gamma=gamma, duration=T, guess=guess)
        assert result.success, f"{layout} {scheme} N={N} gamma={gamma}: {result.message}"
        out[gamma] = result
    out["problem"] = problem
    return out


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("gamma", GAMMAS, ids=["pi_24", "0"])
def test_default_scheme_approaches_radau_as_N_doubles(layout, gamma):
    """The default (trapezoidal) ladder against the finest radau-3 solution: its
    error shrinks with every doubling and is below 1e-4 at N = 400 (measured
    3.2e-5 on the slope, 9e-6 on level ground)."""
    reference = solve(layout, "radau-3", max(LADDER))[gamma].objective
    J = np.array([solve(layout, "trapezoidal", N)[gamma].objective for N in LADDER])
    error = np.abs(J - reference) / reference
    print(f"\n{layout}, trapezoidal, gamma = {gamma:.4f}: " + ", ".join(
        f"N = {N}: {j:.8f}" for N, j in zip(LADDER, J, strict=True))
        + "; relative to radau-3 N = 400: " + ", ".join(f"{e:.2e}" for e in error))
    assert np.all(np.diff(error) < 0), error
    assert error[-1] < 1e-4


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("gamma", GAMMAS, ids=["pi_24", "0"])
def test_objective_converges_as_N_doubles(layout, gamma):
    J = np.array([solve(layout, "radau-3", N)[gamma].objective for N in LADDER])
    steps = np.abs(np.diff(J))
    print(f"\n{layout}, gamma = {gamma:.4f}: " + ", ".join(
        f"N = {N}: {j:.8f}" for N, j in zip(LADDER, J, strict=True))
        + "; |differences| " + ", ".join(f"{s:.2e}" for s in steps))
    assert np.all(np.diff(steps) < 0), steps  # the differences shrink ...
    assert steps[-1] < 0.5 * steps[0]          # ... by more than a factor 2 over the ladder
    assert steps[-1] / J[-1] < 2e-4            # and N = 400 is within ~0.02 % of N = 200


@pytest.mark.parametrize("layout", LAYOUTS)
def test_schemes_agree_at_N400(layout):
    for gamma in GAMMAS:
        J = {s: solve(layout, s, 400)[gamma].objective for s in FAMILY_SCHEMES}
        spread = max(J.values()) / min(J.values()) - 1
        print(f"\n{layout}, gamma = {gamma:.4f}, N = 400: "
              + ", ".join(f"{s} {j:.8f}" for s, j in J.items()) + f"; spread {spread:.2e}")
        assert spread < 1e-3


def test_degrees_agree_within_each_family():
    """The justification of FAMILY_SCHEMES: within a Gauss family the degrees 2-5
    agree within 5e-4, below the 0.1 % asked of all schemes, already at N = 50,
    and the degrees 3-5 within 1e-5 (dragging, both inclinations; measured: degrees
    2-5 2.0e-4 radau, 1.4e-5 legendre; degrees 3-5 1e-6)."""
    for gamma in GAMMAS:
        for family in ("legendre", "radau"):
            J = {d: solve("dragging", f"{family}-{d}", 50)[gamma].objective for d in (2, 3, 4, 5)}
            spread = max(J.values()) / min(J.values()) - 1
            upper = [J[d] for d in (3, 4, 5)]
            print(f"\ndragging, gamma = {gamma:.4f}, N = 50, {family}: spread {spread:.2e}: "
                  + ", ".join(f"{d}: {j:.8f}" for d, j in J.items()))
            assert spread < 5e-4
            assert max(upper) / min(upper) - 1 < 1e-5


@cache
def paper_case(layout: str, gamma: float):
    return run_case(PARAMS, layout, gamma, round_trip=False)


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("gamma", GAMMAS, ids=["pi_24", "0"])
def test_optimum_is_below_the_paper_profile(layout, gamma):
    """At the paper profile's own duration, the optimum costs less than the
    paper's profile (its torques from the paper case, Simpson's rule on 2001 samples)."""
    case = paper_case(layout, gamma)
    paper_cost = integrate(case.dynamics.M1**2 + case.dynamics.M2**2, case.trajectory.t)
    problem = solve(layout, "radau-3", 200)["problem"]
    result = problem.solve(gamma=gamma, duration=case.duration, guess=solve(layout, "radau-3", 200)[gamma])
    assert result.success, result.message
    assert result.duration == pytest.approx(case.duration, rel=1e-9)
    print(f"\n{layout}, gamma = {gamma:.4f}, T = {case.duration:.4f} s: optimum {result.objective:.6f}, "
          f"paper {paper_cost:.6f} ({100 * (1 - result.objective / paper_cost):.1f} % less)")
    # The optimum's discretisation error at N = 200 (< 0.02 %, above) is far below the gap.
    assert result.objective < paper_cost * (1 - 1e-3)

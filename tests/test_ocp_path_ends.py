"""A result whose dense samples leave the path or run back along it between the nodes is not valid.

The NLP bounds ``p`` to the path and ``dp >= 0`` at its points only; between them a
scheme's polynomials may do otherwise (Hermite-Simpson's cubic, setting off on a slope
after a wait, ran back 1.6 mm past the path's start in a result marked valid).
"""

import numpy as np
import pytest

from twr_opt import Layout, PathDynamics, PathTracking, RobotParams, VelocityProfileProblem, paper_path
from twr_opt.ocp.judge import PATH_TOL, _path_findings


def samples(p):
    p = np.asarray(p, dtype=float)
    return {"p": p, "t": np.linspace(0.0, 1.0, p.size)}


def test_samples_on_the_path_going_forward_pass():
    assert _path_findings(samples([0.0, 0.0, 0.5, 2.0, 2.0]), 0.0, 2.0) == []
    tiny = 0.5 * PATH_TOL  # rounding at the ends and at rest
    assert _path_findings(samples([-tiny, 1.0, 1.0 - tiny, 2.0 + tiny]), 0.0, 2.0) == []


@pytest.mark.parametrize("p, check, k, amount", [
    ([0.0, -2e-3, 0.5, 1.0], "back past the path's start", 1, 2e-3),
    ([0.0, 1.0, 2.003, 2.0], "on past the path's end", 2, 3e-3),
    ([0.0, 0.5, 0.499, 0.497, 0.6], "back along the path", 3, 3e-3),
    ([-2e-3, 0.5, 1.0], "back past the path's start", 0, 2e-3),  # going forward all the while
    ([0.0, 1.0, 2.003], "on past the path's end", 2, 3e-3)])
def test_leaving_the_path_or_reversing_is_a_finding_with_its_place(p, check, k, amount):
    found = _path_findings(samples(p), 0.0, 2.0)
    assert len(found) == 1 and check in found[0].message and found[0].check == "limit between nodes"
    assert found[0].amount == pytest.approx(amount) and found[0].p == p[k]
    assert found[0].t == pytest.approx(samples(p)["t"][k])


def test_a_hermite_simpson_set_off_on_a_slope_that_runs_back_past_the_start_is_invalid():
    """Min-torque on a 0.2 rad slope after a wait, N = 60: the dense samples run back past
    p = 0 (measured here from the samples themselves); at N = 120 they keep to the path."""
    dynamics = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))
    coarse = VelocityProfileProblem(dynamics, "min-torque", scheme="hermite-simpson", intervals=60)
    result = coarse.solve(gamma=0.2, duration=20.0)
    assert result.success and result.dwell[0] > 0
    behind = -float(np.min(result.dense["p"]))
    assert behind > 1e-3  # 1.6 mm
    found = [f for f in result.verdict.findings if "back past the path's start" in f.message]
    assert not result.valid and found and found[0].amount == pytest.approx(behind, rel=1e-12)
    fine = VelocityProfileProblem(dynamics, "min-torque", scheme="hermite-simpson", intervals=120)
    again = fine.solve(gamma=0.2, duration=20.0)
    assert again.valid, again.verdict.reasons
    assert np.min(again.dense["p"]) >= -PATH_TOL

"""The narrowing of the drive model's smoothing (``ocp.drive_smoothing``), on stand-in solves."""

import dataclasses
import math

from twr_opt.ocp.drive_smoothing import (
    SHARPEN_ROUNDS,
    SHARPEN_TARGET,
    from_wider,
    needs_sharpening,
    sharpened,
)
from twr_opt.ocp.judge import BATTERY_TOL
from twr_opt.ocp.result import OptimalProfile

SOLVED = OptimalProfile(success=True, status="Solve_Succeeded", message="", objective_name="min-energy",
                        scheme="hermite-simpson", intervals=10, iterations=20, solve_time=1.0, objective=10.0,
                        duration=12.0, gamma=0.0, battery_energy=10.0, drive_eps=0.2)


def at(eps: float, miss: float, ok: bool = True) -> OptimalProfile:
    """A solve at the width eps whose smoothed energy is miss (relative) off the exact one."""
    status = "Solve_Succeeded" if ok else "Maximum_Iterations_Exceeded"
    return dataclasses.replace(SOLVED, success=ok, status=status, drive_eps=eps,
                               battery_energy_smoothed=10.0 * (1 + miss))


class Solver:
    """Stands in for the warm re-solve: the smoothing's miss proportional to the width,
    failing at the widths in ``fails``; each solve 5 iterations and 0.1 s."""

    def __init__(self, miss_per_watt: float, fails=()):
        self.miss_per_watt, self.fails, self.calls = miss_per_watt, set(fails), []

    def __call__(self, eps, start, spent):
        self.calls.append(round(eps, 9))
        out = at(eps, self.miss_per_watt * eps, ok=round(eps, 9) not in self.fails)
        return dataclasses.replace(out, start=start, iterations=spent[0] + 5, solve_time=spent[1] + 0.1)


def test_a_result_within_the_target_is_left_as_it_is():
    solve = Solver(0.0)
    small = at(0.2, 0.9 * SHARPEN_TARGET * BATTERY_TOL)
    assert not needs_sharpening(small) and sharpened(small, solve) is small and not solve.calls
    assert not needs_sharpening(dataclasses.replace(SOLVED, battery_energy=math.nan))  # no drive


def test_the_width_is_halved_until_the_smoothing_meets_its_target():
    """Miss 0.25 per W: 5 % at 0.2 W, 2.5 %, 1.25 %, 0.625 %, 0.3125 % at 0.0125 W (target 0.5 %)."""
    solve = Solver(0.25)
    result = sharpened(at(0.2, 0.05), solve)
    assert solve.calls == [0.1, 0.05, 0.025, 0.0125]
    assert result.success and result.drive_eps == 0.0125 and not needs_sharpening(result)
    assert result.start == "cold then sharpened"
    assert (result.iterations, round(result.solve_time, 9)) == (20 + 4 * 5, 1.4)


def test_a_round_that_fails_is_tried_once_more_with_a_gentler_cut():
    solve = Solver(0.25, fails={0.05})
    result = sharpened(at(0.2, 0.05), solve)
    assert solve.calls[:3] == [0.1, 0.05, 0.075]
    assert result.success and not needs_sharpening(result)


def test_when_both_cuts_fail_the_last_converged_result_is_kept_with_every_rounds_cost():
    solve = Solver(0.25, fails={0.05, 0.075})
    result = sharpened(at(0.2, 0.05), solve)
    assert solve.calls == [0.1, 0.05, 0.075]
    assert result.success and result.drive_eps == 0.1  # the last that converged, still missing
    assert needs_sharpening(result)
    assert result.start == "cold then sharpened"
    assert result.message.endswith("narrowing the drive's smoothing below 0.1 W did not converge "
                                   "(Maximum_Iterations_Exceeded)")
    assert (result.iterations, round(result.solve_time, 9)) == (35, 1.3)


def test_the_rounds_are_bounded():
    solve = Solver(1e3)  # never within the target
    result = sharpened(at(0.2, 0.05), solve)
    assert len(solve.calls) == SHARPEN_ROUNDS and result.drive_eps == 0.2 / 2 ** SHARPEN_ROUNDS


class ColdFailsAtNarrowWidths(Solver):
    """Stands in for the solves of ``from_wider``: cold fails below ``cold_from`` W."""

    def __init__(self, cold_from: float, fails=()):
        super().__init__(0.0, fails)
        self.cold_from, self.kinds = cold_from, []

    def __call__(self, eps, warm, start, spent):
        self.kinds.append("warm" if warm else "cold")
        if not warm and eps < self.cold_from:
            self.fails.add(round(eps, 9))
        return super().__call__(eps, start, spent)


FAILED = dataclasses.replace(SOLVED, success=False, status="Maximum_Iterations_Exceeded", message="diagnosis",
                             iterations=300, solve_time=3.0, drive_eps=math.nan)


def test_a_failed_cold_solve_starts_again_wider_and_comes_back_by_halving():
    solve = ColdFailsAtNarrowWidths(cold_from=1.0)
    result = from_wider(FAILED, solve, 0.2)
    assert solve.calls == [1.6, 0.8, 0.4, 0.2] and solve.kinds == ["cold", "warm", "warm", "warm"]
    assert result.success and result.drive_eps == 0.2 and result.start == "cold then from 1.6 W"
    assert (result.iterations, round(result.solve_time, 9)) == (300 + 4 * 5, 3.4)


def test_when_the_way_back_fails_the_first_failure_stands_with_every_attempts_cost():
    solve = ColdFailsAtNarrowWidths(cold_from=1.0, fails={0.4})
    result = from_wider(FAILED, solve, 0.2)
    assert solve.calls == [1.6, 0.8, 0.4]
    assert not result.success and result.status == FAILED.status and result.message == "diagnosis"
    assert result.start == "cold then from 1.6 W" and result.iterations == 315

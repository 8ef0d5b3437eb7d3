"""A fast subset of benchmarks/bench_robustness.py: each instance solved, or refused naming the limit.

The quick suite (paper path, both layouts, d = l5, and the S-bend route)
runs min-time on the slope, friction 0.5 on it (where the IPOPT trapezoidal
NLP stopped at its iteration limit), min-torque near the least time and an
infeasible instance per robot: every feasible one must solve, with the limits
held between the nodes within the tolerance (the refined result's success),
every infeasible one must fail naming the limit.
"""

import importlib.util
import math
import sys
from pathlib import Path

import pytest

pytest.importorskip("clarabel")

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_robustness.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_robustness", BENCH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


@pytest.fixture(scope="module")
def suite(bench):
    return [(inst, dyn) for robot, dyn in bench.robots(quick=True).items()
            for inst in bench.instances(dyn, robot, quick=True)]


def test_the_quick_suite_has_feasible_and_infeasible_instances(suite):
    assert len(suite) >= 10
    assert any(i.expect != "solve" for i, _ in suite) and any(i.expect == "solve" for i, _ in suite)
    assert any(i.values.get("friction") == 0.5 and i.values["gamma"] == math.pi / 24 for i, _ in suite)


def test_every_instance_is_solved_or_refused_naming_the_limit(bench, suite):
    missed = []
    for inst, dyn in suite:
        rec = bench.run(inst, dyn)
        if not rec["ok"]:
            missed.append(f"{inst.robot}: {inst.name}: {rec['status']}: {rec['message']}")
    assert not missed, "\n".join(missed)


def test_steepest_slope_is_where_holding_needs_the_whole_torque(bench, suite):
    """The bisection against the holding torque by hand: just below, it holds; just above, not."""
    dyn = suite[0][1]
    g = bench.steepest(dyn)
    assert 0.2 < g < 1.2
    assert bench._holding(dyn, g * (1 - 1e-6))[0] <= bench.TORQUE < bench._holding(dyn, g * (1 + 1e-3))[0]

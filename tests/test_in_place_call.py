"""``InPlaceCall``: CasADi functions evaluated through their buffers give what a usual call gives."""

import casadi as ca
import numpy as np
import pytest

from twr_opt.util.in_place import InPlaceCall


def test_matrix_outputs_equal_a_usual_call():
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 2, 2)
    f = ca.Function("f", [x, y], [ca.sin(x) * y[0, 1], ca.mtimes(y, y.T) + y, ca.sum1(x)],
                    ["x", "y"], ["a", "b", "c"])
    xv, yv = np.array([0.1, -2.0, 3.0]), np.array([[1.0, 2.0], [-0.5, 4.0]])
    ours = InPlaceCall(f)(xv, yv)
    usual = [np.asarray(v) for v in f(xv, yv)]
    assert [o.shape for o in ours] == [(3, 1), (2, 2), (1, 1)]
    for a, b in zip(ours, usual, strict=True):
        assert np.array_equal(a, b)
    named = InPlaceCall(f).named(y=yv, x=xv)
    assert np.array_equal(named["b"], usual[1])


def _solver(**options):
    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": (x[0] - 2) ** 2 + (x[1] - 1) ** 2, "g": x[0] + x[1]}
    return ca.nlpsol("s", "ipopt", nlp, {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"},
                                         **options})


def test_a_solver_by_name_with_its_defaults_and_statistics():
    solver = _solver()
    call = InPlaceCall(solver, stats=True)
    # lbx, ubx and the multipliers left out take the solver's defaults, as in a usual call
    ours = call.named(x0=np.zeros(2), lbg=np.array([-np.inf]), ubg=np.array([2.0]))
    usual = solver(x0=0, lbg=-np.inf, ubg=2.0)
    assert np.allclose(ours["x"].ravel(), [1.5, 0.5], atol=1e-7)
    assert np.array_equal(ours["x"], np.asarray(usual["x"]))
    assert np.array_equal(ours["lam_g"], np.asarray(usual["lam_g"]))
    assert call.last_stats["success"] and call.last_stats["iter_count"] == solver.stats()["iter_count"]
    call.named(x0=np.zeros(2), lbg=np.array([5.0]), ubg=np.array([6.0]), lbx=np.full(2, -1.0),
               ubx=np.full(2, 1.0))  # x0 + x1 >= 5 with |x_i| <= 1
    assert not call.last_stats["success"]
    assert call.last_stats["return_status"] == "Infeasible_Problem_Detected"


def test_a_failure_raises_as_a_usual_call_does():
    call = InPlaceCall(_solver(error_on_fail=True), stats=True)
    with pytest.raises(RuntimeError):
        call.named(x0=np.zeros(2), lbg=np.array([5.0]), ubg=np.array([6.0]), lbx=np.full(2, -1.0),
                   ubx=np.full(2, 1.0))


def test_each_call_gives_fresh_outputs_and_threads_their_own_buffers():
    from concurrent.futures import ThreadPoolExecutor

    x = ca.SX.sym("x", 4)
    f = ca.Function("f", [x], [2.0 * x, ca.sum1(x)])
    call = InPlaceCall(f)
    first = call(np.arange(4.0))
    second = call(np.ones(4))
    assert np.array_equal(first[0].ravel(), [0.0, 2.0, 4.0, 6.0]) and first[1].item() == 6.0  # kept
    assert np.array_equal(second[0].ravel(), np.full(4, 2.0))
    with ThreadPoolExecutor(4) as pool:
        sums = list(pool.map(lambda k: call(np.full(4, float(k)))[1].item(), range(200)))
    assert sums == [4.0 * k for k in range(200)]


def test_an_input_of_the_wrong_size_is_refused_by_name():
    x = ca.SX.sym("x", 3)
    call = InPlaceCall(ca.Function("f", [x], [x], ["x"], ["y"]))
    with pytest.raises(ValueError, match="input x has 2 entries, expected 3"):
        call(np.zeros(2))

"""The optional native sample loop (twr_opt.model.native) against CasADi's virtual machine."""

import shutil

import numpy as np
import pytest

from twr_opt import Layout, Robot, RobotParams
from twr_opt.model import native as native_module
from twr_opt.model.native import NativeUnavailable, compile_loop, native_allowed
from twr_opt.model.robot import MappedEvaluator

needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TWR_OPT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("TWR_OPT_NATIVE", raising=False)


def random_inputs(function, n, seed=0):
    rng = np.random.default_rng(seed)
    values = [rng.uniform(-3, 3, n) for _ in range(function.n_in() - 1)]
    return values + [0.2]  # the last input (gamma or psi) as a broadcast scalar


@needs_cc
@pytest.mark.parametrize("layout", list(Layout))
@pytest.mark.parametrize("name", ["inverse_dynamics", "forward_dynamics", "rates", "energy"])
def test_native_equals_virtual_machine(layout, name):
    f = Robot(RobotParams.paper(), layout).bound(name)
    values = random_inputs(f, 3001)
    native = MappedEvaluator(f, native=True)
    fast = native(f.name_in(), values)
    assert native.native_status.startswith("compiled")
    slow = MappedEvaluator(f, native=False)(f.name_in(), values)
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    # Scalars in, floats out, as on the virtual machine.
    point = [v[0] if np.ndim(v) else v for v in values]
    assert native(f.name_in(), point) == pytest.approx(
        MappedEvaluator(f, native=False)(f.name_in(), point), rel=1e-12)


@needs_cc
def test_auto_compiles_only_after_enough_samples():
    f = Robot(RobotParams.paper(), "dragging").bound("inverse_dynamics")
    evaluator = MappedEvaluator(f)
    evaluator.NATIVE_AFTER = 1000
    evaluator(f.name_in(), random_inputs(f, 600))
    assert evaluator.native_status == "not compiled"
    evaluator(f.name_in(), random_inputs(f, 600))
    assert evaluator.native_status.startswith("compiled")


def test_fallback_without_compiler(monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    f = Robot(RobotParams.paper(), "dragging").bound("rates")
    evaluator = MappedEvaluator(f, native=True)
    out = evaluator(f.name_in(), random_inputs(f, 50))
    assert evaluator.native_status.startswith("virtual machine (no C compiler")
    np.testing.assert_array_equal(out, MappedEvaluator(f, native=False)(f.name_in(), random_inputs(f, 50)))
    with pytest.raises(NativeUnavailable):
        compile_loop(f)


def test_switch_off_by_environment(monkeypatch):
    monkeypatch.setenv("TWR_OPT_NATIVE", "0")
    f = Robot(RobotParams.paper(), "dragging").bound("rates")
    evaluator = MappedEvaluator(f, native=True)
    evaluator(f.name_in(), random_inputs(f, 10))
    assert "TWR_OPT_NATIVE=0" in evaluator.native_status
    monkeypatch.setenv("TWR_OPT_NATIVE", "yes please")
    with pytest.raises(ValueError, match="TWR_OPT_NATIVE"):
        native_allowed()


def test_native_option_is_checked():
    f = Robot(RobotParams.paper(), "dragging").bound("rates")
    with pytest.raises(ValueError, match="native"):
        MappedEvaluator(f, native="always")


@needs_cc
def test_loop_never_reads_past_its_inputs():
    f = Robot(RobotParams.paper(), "dragging").bound("rates")
    loop = compile_loop(f)
    wrong_blocks = (np.zeros((3, 5)), np.zeros((5, 4)).T, np.zeros((4, 5), dtype=np.float32),
                    [np.zeros(5)] * 4)
    for wrong in wrong_blocks:
        with pytest.raises(ValueError, match=r"shape \(4, n\)"):
            loop(wrong)
    assert loop(np.zeros((4, 5))).shape == (5, 5)


@needs_cc
@pytest.mark.parametrize("layout", list(Layout))
def test_path_dynamics_native_equals_virtual_machine(layout):
    """A dense check's evaluation against the along-path function bound to the design on
    CasADi's virtual machine: for the path's own design its bound function, native, to the
    last bit; for another design the library with the robot parameters as inputs. And the
    geometry's numeric splines against CasADi's of the same data."""
    from twr_opt.ocp import PathDynamics
    from twr_opt.ocp.path_dynamics import NATIVE_SAMPLES
    from twr_opt.path.geometry import paper_path
    from twr_opt.path.tracking import PathTracking

    params = RobotParams.paper().replace(m1=5.0)
    other = params.replace(m4=0.7 * params.m4, l2=1.3 * params.l2)
    dynamics = PathDynamics(PathTracking(paper_path(), params, layout))
    rng = np.random.default_rng(3)
    n = NATIVE_SAMPLES + 7
    p = np.sort(rng.uniform(0.0, dynamics.p_end, n))
    dp, ddp, gamma = rng.uniform(0.0, 0.5, n), rng.uniform(-0.5, 0.5, n), rng.uniform(-0.2, 0.2, n)
    own = dynamics.evaluate(p, dp, ddp, gamma, params.vector())
    assert dynamics._evaluators[params.vector().tobytes()].native_status.startswith("compiled")
    assert dynamics._native is None  # the parametric library: not needed for the own design
    fast = dynamics.evaluate(p, dp, ddp, gamma, other.vector())
    assert dynamics._native.native_status.startswith("compiled")
    for design, native in ((params, own), (other, fast)):
        bound = MappedEvaluator(dynamics.bound_function(design.vector()), native=False)
        slow = bound(("p", "dp", "ddp", "beta", "psi", "gamma"), (p, dp, ddp, native["beta"], native["psi"],
                                                                  gamma))
        for name, value in zip(dynamics.function.name_out(), slow, strict=True):
            if design is params:  # the same operations in the same order: the same numbers
                np.testing.assert_array_equal(native[name], value, err_msg=name)
            else:
                np.testing.assert_allclose(native[name], value, rtol=1e-11, atol=1e-11, err_msg=name)
    for name in ("beta", "psi", "alpha1", "alpha2", "alpha3"):
        casadi_spline = np.asarray(dynamics.splines[name].map(n)(p[None])).ravel()
        np.testing.assert_allclose(dynamics.spline_at(name, p), casadi_spline, rtol=0, atol=1e-11,
                                   err_msg=name)


@needs_cc
@pytest.mark.skipif(not native_module._GLIBC, reason="sincos is paired with the GNU C library only")
def test_sine_and_cosine_of_one_value_come_from_one_sincos_call_with_the_same_numbers():
    """Pairs of the value itself and of its negative (written over it, as CasADi does for
    rotations by -beta), an unpaired sine, and a cosine taken only of the negative."""
    import casadi as ca

    x, y, z = (ca.SX.sym(n) for n in "xyz")
    outputs = [ca.cos(x) * ca.sin(-x) + ca.sin(x), ca.sin(y) + 3 * ca.cos(-y), ca.sin(z) * z]
    f = ca.Function("trig", [x, y, z], outputs, {"cse": True})
    source = native_module._source(f)
    assert source.count("sincos(") == 2
    assert "=sin(" in source  # z's sine, alone: as it was
    rng = np.random.default_rng(5)
    values = [np.r_[0.0, -0.0, 1e-300, -np.pi, rng.uniform(-1e3, 1e3, 3000), rng.normal(size=3000)]
              for _ in range(3)]
    fast = MappedEvaluator(f, native=True)(f.name_in(), values)
    slow = MappedEvaluator(f, native=False)(f.name_in(), values)
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(a, b)
        assert np.array_equal(np.signbit(a), np.signbit(b))


def test_code_without_a_pair_is_left_as_it_is():
    from twr_opt.model.native_sincos import pair_sincos

    code = "static int f(void) {\n  casadi_real a00, a01;\n  a00=sin(a01);\n  a01=cos(a00);\n}"
    assert pair_sincos(code) == code  # the cosine is of another value


@needs_cc
def test_vector_code_equals_the_virtual_machine_for_every_operation_it_writes():
    """``native_vector``: four samples at a time, every operation it writes against CasADi's
    virtual machine to the last bit (and the sign of zero), at sample counts that leave a
    last block of 1-3 samples, with conditions that are NaN, zero of either sign or infinite."""
    import casadi as ca

    from twr_opt.model.native_vector import LANES

    x, y, c = (ca.SX.sym(n) for n in "xyc")
    safe = 0.5 + x * x  # positive: for the logarithm, the square root, the power
    outputs = [x + y, x - y, x * y, x / y, -x, x * x, 2 * x, x < y, x <= y, x == y, x != y,
               ca.logic_not(c), ca.if_else(c, x * 3.0, 0.0), ca.sin(x), ca.cos(y), ca.tan(x / 4),
               ca.tanh(x), ca.sqrt(safe), ca.exp(x / 8), ca.log(safe), ca.fabs(x), ca.atan(y),
               ca.sinh(x / 4), ca.cosh(y / 4), safe ** y, safe ** 1.5, ca.atan2(x, y),
               ca.sin(-x) * ca.cos(x), 1.25]
    f = ca.Function("every", [x, y, c], outputs)
    assert {f.instruction_id(k) for k in range(f.n_instructions())} >= {ca.OP_IF_ELSE_ZERO, ca.OP_NOT}
    rng = np.random.default_rng(11)
    special = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 1.0, -2.0])
    for n in (1, LANES - 1, LANES + 1, 4001):
        values = [rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), special[np.arange(n) % special.size]]
        values[1][::5] = values[0][::5]  # equal pairs, for the comparisons
        loop = compile_loop(f)  # on the block itself: an evaluator refuses non-finite inputs
        assert loop.lanes == LANES
        got = loop(np.array(values))
        want = [np.asarray(v).ravel() for v in f.map(n)(*values)]
        for k, (a, b) in enumerate(zip(got, want, strict=True)):
            np.testing.assert_array_equal(a, b, err_msg=f"output {k}, n = {n}")
            assert np.array_equal(np.signbit(a), np.signbit(b)), f"output {k}, n = {n}"


@needs_cc
def test_an_operation_vector_code_does_not_write_runs_one_sample_at_a_time():
    import casadi as ca

    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("erf_min", [x, y], [ca.erf(x) + ca.fmin(x, y)])
    loop = compile_loop(f)
    assert loop.lanes == 1
    values = [np.linspace(-2, 2, 13), np.linspace(1, -1, 13)]
    np.testing.assert_array_equal(MappedEvaluator(f, native=True)(f.name_in(), values),
                                  MappedEvaluator(f, native=False)(f.name_in(), values))


@needs_cc
@pytest.mark.parametrize("layout", list(Layout))
def test_the_models_loops_take_four_samples_at_a_time(layout):
    """Every function a result's check or the paper's case evaluates natively is written as
    vector code (an operation left out would fall back to one sample at a time, slower)."""
    from twr_opt.model.native_vector import LANES
    from twr_opt.ocp import PathDynamics
    from twr_opt.path.geometry import paper_path
    from twr_opt.path.tracking import PathTracking

    robot = Robot(RobotParams.paper(), layout)
    for name in ("inverse_dynamics", "forward_dynamics", "rates", "energy"):
        assert compile_loop(robot.bound(name)).lanes == LANES, name
    dynamics = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), layout))
    assert compile_loop(dynamics.bound_function(RobotParams.paper().vector())).lanes == LANES
    assert dynamics._native_evaluator()._loop.lanes == LANES

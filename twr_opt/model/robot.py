"""``Robot``: one layout of the chassis with numeric parameters bound.

The symbolic model is built once per layout and process (``model_functions``)
and shared by every ``Robot``; the parameters are an input of each function,
so changing a design never rebuilds anything. Array inputs are evaluated in
one call of a mapped ``casadi.Function``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from . import native
from .dynamics import build_dynamics
from .kinematics import build_kinematics
from .layout import Layout
from .params import RobotParams

__all__ = ["Robot", "InverseDynamics", "ForwardDynamics", "model_functions", "bind_params",
           "MappedEvaluator"]


@cache
def model_functions(layout: Layout) -> dict[str, ca.Function]:
    """All named model functions of a layout, built once per process."""
    layout = Layout.parse(layout)
    return build_kinematics(layout) | build_dynamics(layout)


def bind_params(function: ca.Function, params: np.ndarray) -> ca.Function:
    """``function`` with its last input (``params``) fixed to numbers.

    Constants fold and common subexpressions merge, which roughly halves the
    operations per sample against the parametric function.
    """
    inputs = [ca.SX.sym(function.name_in(i), function.sparsity_in(i))
              for i in range(function.n_in() - 1)]
    outputs = function(*inputs, ca.DM(params))
    outputs = outputs if isinstance(outputs, (list, tuple)) else [outputs]
    return ca.Function(function.name(), inputs, list(outputs),
                       function.name_in()[:-1], function.name_out(), {"cse": True})


class MappedEvaluator:
    """Zero-copy evaluation of a scalar-in, scalar-out function over n samples.

    Wraps ``function.map(n)`` with CasADi's buffer interface, so numpy arrays
    are read and written in place (the DM conversions otherwise cost more than
    the evaluation itself). Maps are cached per sample count.

    ``native``: ``"auto"`` compiles the function to a native sample loop
    (``twr_opt.model.native``: same results, ~10x faster) once this evaluator has
    seen ``NATIVE_AFTER`` samples in all, so that the compile time (~0.15 s,
    once per function and parameter set; cached on disk) is only paid where
    it is won back; ``True`` compiles at the first call; ``False`` never.
    Without a C compiler it stays on CasADi's virtual machine
    (``native_status`` says why).
    """

    NATIVE_AFTER = 100_000

    def __init__(self, function: ca.Function, native: bool | str = "auto"):
        if native not in (True, False, "auto"):
            raise ValueError(f"native must be True, False or 'auto', got {native!r}")
        self.function = function
        self._maps: dict[int, ca.Function] = {}
        self.native = native
        self.native_status = "not compiled"
        self._loop = None
        self._samples = 0

    def _native_loop(self, n: int):
        if self._loop is None and self.native is not False:
            self._samples += n
            if self.native is True or self._samples >= self.NATIVE_AFTER:
                try:
                    if not native.native_allowed():
                        raise native.NativeUnavailable("disabled by TWR_OPT_NATIVE=0")
                    self._loop = native.compile_loop(self.function)
                    self.native_status = f"compiled: {self._loop.library}"
                except native.NativeUnavailable as exc:
                    self.native, self.native_status = False, f"virtual machine ({exc})"
        return self._loop

    def __call__(self, names, values) -> list[np.ndarray | float]:
        arrays, n, scalar = _as_samples(names, values)
        loop = self._native_loop(n)
        if loop is not None:
            outputs = loop(arrays, n)
            return [float(o[0]) for o in outputs] if scalar else outputs
        fmap = self._maps.get(n)
        if fmap is None:
            fmap = self._maps[n] = self.function.map(n)
            if len(self._maps) > 16:  # keep the cache small in long sessions
                self._maps.pop(next(iter(self._maps)))
        buffer, evaluate = fmap.buffer()
        inputs = [np.ascontiguousarray(np.broadcast_to(a, (n,)), dtype=float) for a in arrays]
        outputs = [np.empty(n) for _ in range(fmap.n_out())]
        for i, a in enumerate(inputs):
            buffer.set_arg(i, memoryview(a))
        for i, o in enumerate(outputs):
            buffer.set_res(i, memoryview(o))
        evaluate()
        return [float(o[0]) for o in outputs] if scalar else outputs


def _as_samples(names, values) -> tuple[list[np.ndarray], int, bool]:
    arrays = []
    for name, value in zip(names, values, strict=True):
        a = np.asarray(value, dtype=float)
        if a.ndim > 1:
            raise ValueError(f"{name} must be a float or a 1-D array, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} contains non-finite values")
        arrays.append(a)
    lengths = {a.size for a in arrays if a.ndim == 1}
    if len(lengths) > 1:
        raise ValueError(f"array inputs must have equal lengths, got {sorted(lengths)}")
    n = lengths.pop() if lengths else 1
    scalar = all(a.ndim == 0 for a in arrays)
    return arrays, n, scalar


@dataclass(frozen=True)
class InverseDynamics:
    """Driving torques and multipliers (eqs. 19/25, derived), arrays of shape (n,).

    ``M1, M2`` in N m; ``lam1, lam2`` the constraint reactions along x and y
    (N); ``N1, N2`` the wheel loads of eqs. (18)/(24) (N).
    """

    M1: np.ndarray
    M2: np.ndarray
    lam1: np.ndarray
    lam2: np.ndarray
    N1: np.ndarray
    N2: np.ndarray


@dataclass(frozen=True)
class ForwardDynamics:
    """Accelerations (rad/s^2) and multipliers (N), arrays of shape (n,)."""

    ddbeta: np.ndarray
    ddalpha: np.ndarray
    lam1: np.ndarray
    lam2: np.ndarray


class Robot:
    """A two-wheeled robot: parameters plus layout.

    Parameters
    ----------
    params : RobotParams
    layout : Layout or {"dragging", "propelling"}
    """

    def __init__(self, params: RobotParams, layout: Layout | str):
        if not isinstance(params, RobotParams):
            raise ValueError(f"params must be a RobotParams, got {type(params).__name__}")
        self.params = params
        self.layout = Layout.parse(layout)
        self.functions = model_functions(self.layout)
        self.param_vector = params.vector()
        self._evaluators: dict[str, MappedEvaluator] = {}

    def bound(self, name: str) -> ca.Function:
        """The model function ``name`` with this robot's parameters fixed (cached)."""
        return self._evaluator(name).function

    def _evaluator(self, name: str) -> MappedEvaluator:
        if name not in self._evaluators:
            source = "inverse_dynamics_body" if name == "inverse_dynamics" else name
            self._evaluators[name] = MappedEvaluator(
                bind_params(self.functions[source], self.param_vector))
        return self._evaluators[name]

    def __repr__(self) -> str:
        return f"Robot({self.layout.value})"

    def _call(self, name: str, names, values):
        return self._evaluator(name)(names, values)

    def inverse_dynamics(self, beta, dbeta, ddbeta, dalpha, ddalpha, gamma) -> InverseDynamics:
        """Torques and multipliers that produce the given motion.

        Inputs in rad, rad/s, rad/s^2 (``dalpha`` is the formative wheel rate,
        ``v_A = r*dalpha``); ``gamma`` the inclination (rad).
        Notes: derived from eq. (11); agrees with eqs. (19)/(25).
        """
        names = ("beta", "dbeta", "ddbeta", "dalpha", "ddalpha", "gamma")
        return InverseDynamics(*self._call("inverse_dynamics", names,
                                           (beta, dbeta, ddbeta, dalpha, ddalpha, gamma)))

    def forward_dynamics(self, beta, dbeta, dalpha, M1, M2, gamma) -> ForwardDynamics:
        """Accelerations and multipliers under the torques ``M1, M2`` (N m)."""
        names = ("beta", "dbeta", "dalpha", "M1", "M2", "gamma")
        return ForwardDynamics(*self._call("forward_dynamics", names,
                                           (beta, dbeta, dalpha, M1, M2, gamma)))

    def rates(self, beta, dbeta, v_A, psi) -> dict[str, np.ndarray]:
        """Bracket and wheel rates ``dpsi, dalpha1, dalpha2, dalpha3, dalpha`` (eqs. 4-6, 9-10)."""
        out = self._call("rates", ("beta", "dbeta", "v_A", "psi"), (beta, dbeta, v_A, psi))
        return dict(zip(("dpsi", "dalpha1", "dalpha2", "dalpha3", "dalpha"), out, strict=True))

    def energy(self, beta, dbeta, dalpha):
        """Kinetic energy on the constrained motion (J), eq. (15)/(21)."""
        return self._call("energy", ("beta", "dbeta", "dalpha"), (beta, dbeta, dalpha))[0]

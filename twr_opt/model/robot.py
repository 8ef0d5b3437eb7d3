"""``Robot``: one layout of the chassis with numeric parameters bound.

The symbolic model is built once per layout, load model and process
(``model_functions``) and shared by every ``Robot``; the parameters are an
input of each function, so changing a design never rebuilds anything. Array
inputs are evaluated in one call of a mapped ``casadi.Function``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from ..util.in_place import InPlaceCall
from . import native
from .dynamic_model import build_dynamic_model
from .dynamics import FULL_OUTPUTS, build_dynamics
from .kinematics import build_kinematics
from .layout import Layout
from .loads import parse_load_model
from .params import RobotParams

__all__ = ["Robot", "InverseDynamics", "ForwardDynamics", "model_functions", "bind_params",
           "MappedEvaluator", "as_samples"]


def model_functions(layout: Layout | str, wheel_loads: str = "paper") -> dict[str, ca.Function]:
    """All named model functions of a layout and load model, built once per process.

    Parameters
    ----------
    layout : Layout or str
    wheel_loads : {"paper", "dynamic"}
        ``"paper"`` (the default here, for callers of the functions): eqs.
        (18)/(24), the functions of ``dynamics.build_dynamics``, whose
        ``inverse_dynamics(beta, dbeta, ddbeta, dalpha, ddalpha, gamma,
        params)`` gives ``(M1, M2, lam1, lam2, N1, N2)``, plus
        ``inverse_dynamics_full``. ``"dynamic"``: the loads from the dynamics,
        ``dynamic_model.build_dynamic_model``, whose ``inverse_dynamics``
        takes ``psi`` after ``gamma`` and gives ``FULL_OUTPUTS``.
        Both dicts hold the kinematics (``points``, ``rates``) and
        ``inverse_dynamics_full(_body)`` with the same inputs and outputs.
    """
    return _model_functions(Layout.parse(layout), parse_load_model(wheel_loads))


@cache
def _model_functions(layout: Layout, wheel_loads: str) -> dict[str, ca.Function]:
    build = build_dynamics if wheel_loads == "paper" else build_dynamic_model
    return build_kinematics(layout) | build(layout)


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

    def compile_now(self) -> None:
        """Compile at the next call (``native="auto"`` becomes ``True``; ``False`` stays)."""
        if self.native == "auto":
            self.native = True

    def _native_loop(self, n: int):
        if self._loop is None and self.native is not False:
            self._samples += n
            if self.native is True or self._samples >= self.NATIVE_AFTER:
                try:
                    self._loop = native.compile_loop(self.function)
                    self.native_status = f"compiled: {self._loop.library}"
                except native.NativeUnavailable as exc:
                    self.native, self.native_status = False, f"virtual machine ({exc})"
        return self._loop

    def __call__(self, names, values) -> np.ndarray | list[float]:
        """The outputs at the samples ``values`` (floats or 1-D arrays of one length, one a
        name of ``names``): an (n_out, n) array, a row an output; floats if every input is."""
        inputs, scalar = as_samples(names, values)
        outputs = self.on_block(inputs)
        return [float(o[0]) for o in outputs] if scalar else outputs

    def on_block(self, inputs: np.ndarray) -> np.ndarray:
        """The outputs (n_out, n) at the inputs as one block (n_in, n), a row each, as
        ``as_samples`` gives it (checked there)."""
        n = inputs.shape[1]
        loop = self._native_loop(n)
        if loop is not None:
            return loop(inputs)
        fmap = self._maps.get(n)
        if fmap is None:
            fmap = self._maps[n] = InPlaceCall(self.function.map(n))
            if len(self._maps) > 16:  # keep the cache small in long sessions
                self._maps.pop(next(iter(self._maps)))
        return np.vstack([o.ravel() for o in fmap(*inputs)])


def as_samples(names, values) -> tuple[np.ndarray, bool]:
    """The inputs as one block (n_in, n), a row each (a float broadcast along its row), and
    whether every one was a float; checked: 1-D arrays of one length, finite."""
    arrays = [np.asarray(value, dtype=float) for value in values]
    if len(arrays) != len(names):
        raise ValueError(f"expected {len(names)} inputs ({', '.join(names)}), got {len(arrays)}")
    for name, a in zip(names, arrays, strict=True):
        if a.ndim > 1:
            raise ValueError(f"{name} must be a float or a 1-D array, got shape {a.shape}")
    lengths = {a.size for a in arrays if a.ndim == 1}
    if len(lengths) > 1:
        raise ValueError(f"array inputs must have equal lengths, got {sorted(lengths)}")
    n = lengths.pop() if lengths else 1
    if n == 0:
        raise ValueError(f"no samples: the inputs ({', '.join(names)}) are empty arrays")
    block = np.empty((len(arrays), n))
    for row, a in zip(block, arrays, strict=True):
        row[...] = a
    if not np.isfinite(block).all():  # one test for all: name the first input that fails it
        bad = int(np.flatnonzero(~np.isfinite(block).all(axis=1))[0])
        raise ValueError(f"{names[bad]} contains non-finite values")
    return block, all(a.ndim == 0 for a in arrays)


@dataclass(frozen=True)
class InverseDynamics:
    """Driving torques, multipliers, loads and traction, arrays of shape (n,).

    ``M1, M2`` in N m (eqs. 19/25, derived); ``lam1, lam2`` the constraint
    reactions along x and y, the ground force on the drive axle (N);
    ``N1, N2, N3`` the normal loads of the drive wheels and the caster (N),
    by the robot's load model (``Robot``); ``mu1, mu2`` the friction
    coefficient each drive wheel needs, ``|F_i| / N_i`` (negative where the
    wheel would lift, ``N_i < 0``); ``F_long1, F_long2``
    and ``F_lat1, F_lat2`` the ground force on each drive wheel along and
    across the heading (N), ``F_long1 + F_long2 = lam . e(beta)``
    (``loads.traction``).
    """

    M1: np.ndarray
    M2: np.ndarray
    lam1: np.ndarray
    lam2: np.ndarray
    N1: np.ndarray
    N2: np.ndarray
    N3: np.ndarray
    mu1: np.ndarray
    mu2: np.ndarray
    F_long1: np.ndarray
    F_long2: np.ndarray
    F_lat1: np.ndarray
    F_lat2: np.ndarray


@dataclass(frozen=True)
class ForwardDynamics:
    """Accelerations (rad/s^2) and multipliers (N), arrays of shape (n,)."""

    ddbeta: np.ndarray
    ddalpha: np.ndarray
    lam1: np.ndarray
    lam2: np.ndarray


class Robot:
    """A two-wheeled robot: parameters, layout and load model.

    Parameters
    ----------
    params : RobotParams
    layout : Layout or {"dragging", "propelling"}
    wheel_loads : {"dynamic", "paper"}
        ``"dynamic"`` (default): the normal loads from the dynamics, the
        caster's at its contact below F, the rolling resistance opposing each
        wheel's rotation (``dynamic_model``). ``"paper"``: eqs. (18)/(24)
        and the paper's forward rolling resistance, for reproduction; the
        caster is massless there (``m3 > 0`` is a ValueError).
    """

    def __init__(self, params: RobotParams, layout: Layout | str, wheel_loads: str = "dynamic"):
        if not isinstance(params, RobotParams):
            raise ValueError(f"params must be a RobotParams, got {type(params).__name__}")
        self.wheel_loads = parse_load_model(wheel_loads)
        if self.wheel_loads == "paper" and params.m3 > 0:
            raise ValueError(f"parameter 'm3' ({params.m3}) > 0 needs wheel_loads='dynamic': "
                             "the paper's load model has a massless caster")
        self.params = params
        self.layout = Layout.parse(layout)
        self.functions = model_functions(self.layout, self.wheel_loads)
        self.param_vector = params.vector()
        self._evaluators: dict[str, MappedEvaluator] = {}

    def bound(self, name: str) -> ca.Function:
        """The model function ``name`` with this robot's parameters fixed (cached).

        ``"inverse_dynamics"`` is the chassis-frame form
        (``inverse_dynamics_body``): in the paper model ``(beta, dbeta,
        ddbeta, dalpha, ddalpha, gamma) -> (M1, M2, lam1, lam2, N1, N2)``, in
        the dynamic model with ``psi`` after ``gamma`` and ``FULL_OUTPUTS``.
        """
        return self._evaluator(name).function

    def _evaluator(self, name: str) -> MappedEvaluator:
        if name not in self._evaluators:
            source = {"inverse_dynamics": "inverse_dynamics_body",
                      "inverse_dynamics_full": "inverse_dynamics_full_body"}.get(name, name)
            self._evaluators[name] = MappedEvaluator(
                bind_params(self.functions[source], self.param_vector))
        return self._evaluators[name]

    def __repr__(self) -> str:
        return f"Robot({self.layout.value}, wheel_loads={self.wheel_loads!r})"

    def _call(self, name: str, names, values):
        if "gamma" in names:
            gamma = np.asarray(values[list(names).index("gamma")], dtype=float)
            gamma = gamma[np.isfinite(gamma)]  # NaN and inf: the evaluator names them
            if np.any(np.abs(gamma) >= math.pi / 2):
                worst = float(gamma.flat[np.argmax(np.abs(gamma))])
                raise ValueError(f"gamma must lie in (-pi/2, pi/2) rad, got {worst:g}")
        return self._evaluator(name)(names, values)

    def inverse_dynamics(self, beta, dbeta, ddbeta, dalpha, ddalpha, gamma, psi=0.0) -> InverseDynamics:
        """Torques, multipliers, loads and traction that go with the given motion.

        Inputs in rad, rad/s, rad/s^2 (``dalpha`` is the formative wheel rate,
        ``v_A = r*dalpha``); ``gamma`` the inclination (rad); ``psi`` the
        bracket angle (rad, 0: the caster trailing straight; it places the
        caster's contact in the dynamic load model, the paper's ignores it).
        Notes: derived from eq. (11); in the paper load model agrees with
        eqs. (19)/(25).
        """
        names = ("beta", "dbeta", "ddbeta", "dalpha", "ddalpha", "gamma", "psi")
        out = self._call("inverse_dynamics_full", names,
                         (beta, dbeta, ddbeta, dalpha, ddalpha, gamma, psi))
        return InverseDynamics(**dict(zip(FULL_OUTPUTS, out, strict=True)))

    def forward_dynamics(self, beta, dbeta, dalpha, M1, M2, gamma, psi=0.0) -> ForwardDynamics:
        """Accelerations and multipliers under the torques ``M1, M2`` (N m).

        In the dynamic load model the loads depend on the accelerations; both
        are solved together (``psi`` as in ``inverse_dynamics``).
        """
        names = ("beta", "dbeta", "dalpha", "M1", "M2", "gamma")
        values = (beta, dbeta, dalpha, M1, M2, gamma)
        if self.wheel_loads == "dynamic":
            names, values = (*names, "psi"), (*values, psi)
        out = self._call("forward_dynamics", names, values)
        return ForwardDynamics(*out[:4])

    def rates(self, beta, dbeta, v_A, psi) -> dict[str, np.ndarray]:
        """Bracket and wheel rates ``dpsi, dalpha1, dalpha2, dalpha3, dalpha`` (eqs. 4-6, 9-10)."""
        out = self._call("rates", ("beta", "dbeta", "v_A", "psi"), (beta, dbeta, v_A, psi))
        return dict(zip(("dpsi", "dalpha1", "dalpha2", "dalpha3", "dalpha"), out, strict=True))

    def energy(self, beta, dbeta, dalpha, psi=0.0):
        """Kinetic energy on the constrained motion (J), eq. (15)/(21); the caster's in the dynamic model."""
        if self.wheel_loads == "dynamic":
            return self._call("energy", ("beta", "dbeta", "dalpha", "psi"), (beta, dbeta, dalpha, psi))[0]
        return self._call("energy", ("beta", "dbeta", "dalpha"), (beta, dbeta, dalpha))[0]

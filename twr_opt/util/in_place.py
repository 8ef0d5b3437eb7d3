"""``InPlaceCall``: a ``casadi.Function`` called on numpy arrays through its buffers.

CasADi's usual call converts every input and output to a ``DM``; for the small,
frequent calls of a solve (an IPOPT solver, the NLP's parts, a mapped model) the
conversions cost more than the evaluation itself.
"""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np

__all__ = ["InPlaceCall"]


class InPlaceCall:
    """``f`` at numeric inputs, its outputs as fresh arrays of their shapes, written in
    place through CasADi's buffer interface (the DM conversions cost more than the call
    itself); a function with a sparse output is called the usual way. The outputs'
    layout is read once: querying it costs twenty times the evaluation of a small function.
    Each thread binds one buffer to arrays of its own once (binding an output costs as much
    as evaluating a small function); a call copies its inputs in and its outputs out.
    With ``stats``, ``last_stats`` holds the statistics of the last call (a solver's)."""

    def __init__(self, f: ca.Function, stats: bool = False):
        self.function, self._stats, self.last_stats = f, stats, {}
        self._names_in, self._names_out = f.name_in(), f.name_out()
        self._shapes = [f.sparsity_out(i).shape for i in range(f.n_out())]
        self._dense = all(f.sparsity_out(i).is_dense() for i in range(f.n_out()))  # the buffer holds nonzeros
        self._ends = np.cumsum([0] + [rows * cols for rows, cols in self._shapes]).tolist()
        self._local = threading.local()

    def _bound(self) -> tuple:
        """This thread's buffer, its evaluation, and the input and output arrays bound to it."""
        bound = getattr(self._local, "bound", None)
        if bound is None:
            f = self.function
            buffer, evaluate = f.buffer()
            inputs = [np.empty(f.nnz_in(i)) for i in range(f.n_in())]
            outputs = np.empty(self._ends[-1])
            for i, a in enumerate(inputs):
                buffer.set_arg(i, memoryview(a))
            for i, (start, stop) in enumerate(zip(self._ends[:-1], self._ends[1:], strict=True)):
                buffer.set_res(i, memoryview(outputs[start:stop]))
            bound = self._local.bound = (buffer, evaluate, inputs, outputs)
        return bound

    def __call__(self, *inputs) -> list[np.ndarray]:
        if not self._dense:
            return [np.asarray(v, dtype=float) for v in self.function.call(list(inputs))]
        buffer, evaluate, held, outputs = self._bound()
        for i, (into, a) in enumerate(zip(held, inputs, strict=True)):
            a = np.asarray(a, dtype=float).ravel(order="F")  # CasADi's column-major
            if a.size != into.size:  # as a usual call would refuse it
                raise ValueError(f"{self.function.name()}: input {self._names_in[i]} has {a.size} "
                                 f"entries, expected {into.size}")
            into[:] = a
        evaluate()
        if buffer.ret() != 0:  # as a usual call would raise
            raise RuntimeError(f"evaluation of {self.function.name()} failed")
        if self._stats:  # the buffer's own memory: Function.stats() may read another's
            self.last_stats = buffer.stats()
        block, ends = outputs.copy(), self._ends  # fresh: a caller keeps them
        return [block[start:stop].reshape(shape, order="F")
                for start, stop, shape in zip(ends[:-1], ends[1:], self._shapes, strict=True)]

    def named(self, **inputs) -> dict[str, np.ndarray]:
        """The outputs by name, the inputs by name (one left out: its default, as in a usual call)."""
        f = self.function
        given = [inputs[k] if k in inputs else np.full(f.nnz_in(i), f.default_in(i))
                 for i, k in enumerate(self._names_in)]
        return dict(zip(self._names_out, self(*given), strict=True))

"""``InPlaceCall``: a ``casadi.Function`` called on numpy arrays through its buffers.

CasADi's usual call converts every input and output to a ``DM``; for the small,
frequent calls of a solve (an IPOPT solver, the NLP's parts, a mapped model) the
conversions cost more than the evaluation itself.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["InPlaceCall"]


class InPlaceCall:
    """``f`` at numeric inputs, its outputs as fresh arrays of their shapes, written in
    place through CasADi's buffer interface (the DM conversions cost more than the call
    itself); a function with a sparse output is called the usual way. The outputs'
    layout is read once: querying it costs twenty times the evaluation of a small function.
    With ``stats``, ``last_stats`` holds the statistics of the last call (a solver's)."""

    def __init__(self, f: ca.Function, stats: bool = False):
        self.function, self._stats, self.last_stats = f, stats, {}
        self._names_in, self._names_out = f.name_in(), f.name_out()
        self._shapes = [f.sparsity_out(i).shape for i in range(f.n_out())]
        self._dense = all(f.sparsity_out(i).is_dense() for i in range(f.n_out()))  # the buffer holds nonzeros

    def __call__(self, *inputs) -> list[np.ndarray]:
        if not self._dense:
            return [np.asarray(v, dtype=float) for v in self.function.call(list(inputs))]
        buffer, evaluate = self.function.buffer()  # one per call: safe in threads
        arrays = [np.asarray(a, dtype=float).ravel(order="F") for a in inputs]  # CasADi's column-major
        outputs = [np.empty(rows * cols) for rows, cols in self._shapes]
        for i, a in enumerate(arrays):
            buffer.set_arg(i, memoryview(a))
        for i, o in enumerate(outputs):
            buffer.set_res(i, memoryview(o))
        evaluate()
        if buffer.ret() != 0:  # as a usual call would raise
            raise RuntimeError(f"evaluation of {self.function.name()} failed")
        if self._stats:  # the buffer's own memory: Function.stats() may read another's
            self.last_stats = buffer.stats()
        return [o.reshape(shape, order="F") for o, shape in zip(outputs, self._shapes, strict=True)]

    def named(self, **inputs) -> dict[str, np.ndarray]:
        """The outputs by name, the inputs by name (one left out: its default, as in a usual call)."""
        f = self.function
        given = [inputs[k] if k in inputs else np.full(f.nnz_in(i), f.default_in(i))
                 for i, k in enumerate(self._names_in)]
        return dict(zip(self._names_out, self(*given), strict=True))

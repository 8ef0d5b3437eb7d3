"""C for a scalar ``casadi.Function`` evaluated on four samples at a time, with vector arithmetic.

The native sample loop (``model.native``) ran CasADi's generated code one sample at a
time: some 350 additions, multiplications and divisions a sample, each waiting on the one
before, and a few sines, cosines and tangents. Written for four samples at once (GCC's
vector extension, compiled for AVX2 where the processor has it: ``vector_flags``), the
arithmetic runs on the processor's vector units, and the four chains of one instruction
interleave: 1400 samples of the path's model in 134 us against 244 us (compiled once in
0.7 s against 0.56 s). The numbers do not change: the four operations of
a vector are IEEE operations rounded as one alone (``-ffp-contract=off``, no
reassociation), comparisons and selections are exact, and the C library's functions
(sine, cosine, tangent, square root) are called for each sample as the scalar loop
calls them, the sine and cosine of one value in one ``sincos`` call where the C library
is glibc's (``native_sincos``: the same numbers there). The code is written from the
function's own instructions (``casadi.Function.instruction_id`` and its kin); a function
with an operation not written here raises ``NativeUnavailable`` (the scalar loop serves).
"""

from __future__ import annotations

import platform
from functools import cache
from pathlib import Path

import casadi as ca

from ..util.c_library import NativeUnavailable

__all__ = ["vector_source", "vector_flags", "LANES"]

LANES = 4

# Elementwise operations on vectors of doubles: as C writes them on one double.
_BINARY = {ca.OP_ADD: "({0}+{1})", ca.OP_SUB: "({0}-{1})", ca.OP_MUL: "({0}*{1})", ca.OP_DIV: "({0}/{1})"}
_UNARY = {ca.OP_NEG: "(-{0})", ca.OP_SQ: "({0}*{0})", ca.OP_TWICE: "({0}+{0})", ca.OP_ASSIGN: "{0}"}
# Comparisons: a vector of -1 (true) or 0 (false), as 1.0 or 0.0 (CasADi's values of a condition).
_COMPARE = {ca.OP_LT: "({0}<{1})", ca.OP_LE: "({0}<={1})", ca.OP_EQ: "({0}=={1})", ca.OP_NE: "({0}!={1})"}
# The C library's functions, one sample at a time, as the scalar code calls them.
_LIBRARY = {ca.OP_SIN: "sin", ca.OP_COS: "cos", ca.OP_TAN: "tan", ca.OP_TANH: "tanh", ca.OP_SQRT: "sqrt",
            ca.OP_EXP: "exp", ca.OP_LOG: "log", ca.OP_FABS: "fabs", ca.OP_ATAN: "atan",
            ca.OP_SINH: "sinh", ca.OP_COSH: "cosh"}
_LIBRARY2 = {ca.OP_POW: "pow", ca.OP_CONSTPOW: "pow", ca.OP_ATAN2: "atan2"}

_PRELUDE = f"""#define _GNU_SOURCE
#include <math.h>
#include <string.h>
typedef double vd __attribute__((vector_size({8 * LANES})));
typedef long long vl __attribute__((vector_size({8 * LANES})));
/* a condition (-1 or 0 a lane) as CasADi's 1.0 or 0.0; x where the condition holds, else +0.0 */
#define TWR_TRUTH(c) __builtin_convertvector(-(c), vd)
#define TWR_KEEP(c, x) ((vd)((c) & (vl)(x)))
"""


@cache
def vector_flags() -> tuple[str, ...]:
    """The compiler's flags for AVX2's vectors of four where the processor has them (Linux
    on x86-64 says so in /proc/cpuinfo; AVX2 brings no fused multiply-add: FMA is its own
    flag, left off), none elsewhere (the baseline's vectors of two, each vector in halves)."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return ()
    try:
        flags = next((line for line in Path("/proc/cpuinfo").read_text().splitlines()
                      if line.startswith("flags")), "")
    except OSError:
        return ()
    return ("-mavx2",) if "avx2" in flags.split() else ()


def _lanes(call: str) -> str:
    return "{" + ", ".join(call.format(lane=k) for k in range(LANES)) + "}"


def vector_source(function: ca.Function, symbol: str, pair: bool) -> str:
    """C of ``symbol(n, in, out)``: ``function`` (SX, dense scalar inputs and outputs) at the
    n samples of the block ``in`` (n_in, n), written to ``out`` (n_out, n), a row each,
    ``LANES`` samples at a time (the last few padded with the first sample's inputs); ``pair``:
    the sine and cosine of a value by one ``sincos`` (glibc's C library only)."""
    if not function.is_a("SXFunction"):
        raise NativeUnavailable("vector code is written from SX functions only")
    body = _body(function, pair)
    n_in, n_out, n_w = function.n_in(), function.n_out(), max(function.sz_w(), 1)
    return _PRELUDE + f"""
static inline __attribute__((always_inline))
void twr_block(const double* in, double* out, long long n, long long i) {{
  vd w[{n_w}];
{body}
}}

int {symbol}(long long n, const double* in, double* out) {{
  long long i, k, l;
  for (i = 0; i + {LANES} <= n; i += {LANES}) twr_block(in, out, n, i);
  if (i < n) {{  /* the last samples, in a block of their own */
    double pad_in[{n_in * LANES}], pad_out[{n_out * LANES}];
    for (k = 0; k < {n_in}; ++k)
      for (l = 0; l < {LANES}; ++l) pad_in[k * {LANES} + l] = in[k * n + (i + l < n ? i + l : 0)];
    twr_block(pad_in, pad_out, {LANES}, 0);
    for (k = 0; k < {n_out}; ++k)
      for (l = 0; i + l < n; ++l) out[k * n + i + l] = pad_out[k * {LANES} + l];
  }}
  return 0;
}}
"""


def _body(f: ca.Function, pair: bool) -> str:
    """The statements of one block: ``w[k]`` the function's work variables, as vectors."""
    lines, paired = [], _sincos_pairs(f) if pair else {}
    for k in range(f.n_instructions()):
        op, out, arg = f.instruction_id(k), f.instruction_output(k), f.instruction_input(k)
        w = [f"w[{j}]" for j in arg]
        if op == ca.OP_CONST:
            value = repr(float(f.instruction_constant(k)))
            lines.append(f"  w[{out[0]}] = (vd){_lanes(value)};")
        elif op == ca.OP_INPUT:
            lines.append(f"  memcpy(&w[{out[0]}], in + {arg[0]} * n + i, sizeof(vd));")
            _check_scalar_nz(arg[1])
        elif op == ca.OP_OUTPUT:
            _check_scalar_nz(out[1])
            lines.append(f"  memcpy(out + {out[0]} * n + i, &w[{arg[0]}], sizeof(vd));")
        elif op in _BINARY:
            lines.append(f"  w[{out[0]}] = " + _BINARY[op].format(*w) + ";")
        elif op in _UNARY:
            lines.append(f"  w[{out[0]}] = " + _UNARY[op].format(*w) + ";")
        elif op in _COMPARE:
            lines.append(f"  w[{out[0]}] = TWR_TRUTH(" + _COMPARE[op].format(*w) + ");")
        elif op == ca.OP_NOT:
            lines.append(f"  w[{out[0]}] = TWR_TRUTH({w[0]}==0);")
        elif op == ca.OP_IF_ELSE_ZERO:  # CasADi's (c ? x : 0): x where c is not 0 (NaN is not)
            lines.append(f"  w[{out[0]}] = TWR_KEEP({w[0]}!=0, {w[1]});")
        elif op in (ca.OP_SIN, ca.OP_COS) and k in paired:
            lines.extend(paired[k])
        elif op in _LIBRARY:
            lines.append(f"  w[{out[0]}] = (vd)" + _lanes(f"{_LIBRARY[op]}({w[0]}[{{lane}}])") + ";")
        elif op in _LIBRARY2:
            lines.append(f"  w[{out[0]}] = (vd)"
                         + _lanes(f"{_LIBRARY2[op]}({w[0]}[{{lane}}], {w[1]}[{{lane}}])") + ";")
        else:
            raise NativeUnavailable(f"operation {op} is not written as vector code")
    return "\n".join(lines)


def _check_scalar_nz(nz: int) -> None:
    if nz != 0:
        raise NativeUnavailable("inputs and outputs must be dense scalars")


def _sincos_pairs(f: ca.Function) -> dict[int, list[str]]:
    """The statements of each sine or cosine whose value's other function is taken too: the
    first of them one ``sincos`` call a sample into two temporaries, every use reading them
    (the sine negated where it is of the value's negative: glibc's sine is odd, its cosine
    even, bit for bit; ``native_sincos``)."""
    version, negative_of, uses = {}, {}, {}
    for k in range(f.n_instructions()):
        op, out, arg = f.instruction_id(k), f.instruction_output(k), f.instruction_input(k)
        if op in (ca.OP_SIN, ca.OP_COS):
            read = (arg[0], version.get(arg[0], 0))
            value = negative_of.get(read, read)
            uses.setdefault(value, []).append((k, op, value != read))
        if op == ca.OP_NEG:
            operand = (arg[0], version.get(arg[0], 0))
        for j in out[:1] if op != ca.OP_OUTPUT else ():
            version[j] = version.get(j, 0) + 1
            negative_of.pop((j, version[j]), None)
            if op == ca.OP_NEG:
                negative_of[(j, version[j])] = operand
    found = {}
    for n, taken in enumerate(t for t in uses.values() if {op for _, op, _ in t} == {ca.OP_SIN, ca.OP_COS}):
        first, _, first_negated = taken[0]
        s, c = f"twr_s{n}", f"twr_c{n}"
        reads = f"w[{f.instruction_input(first)[0]}]"
        call = (f"  vd {s}, {c};\n  for (int l = 0; l < {LANES}; ++l) {{ double s, c; "
                f"sincos({reads}[l], &s, &c); {s}[l] = s; {c}[l] = c; }}")
        for k, op, of_negative in taken:
            value = c if op == ca.OP_COS else (s if of_negative == first_negated else f"(-{s})")
            found[k] = ([call] if k == first else []) + [f"  w[{f.instruction_output(k)[0]}] = {value};"]
    return found

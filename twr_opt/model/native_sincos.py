"""One ``sincos`` call where CasADi's generated C takes the sine and the cosine of one value.

The model takes both of several angles, some of them negated first (rotations by
``-beta``), and the C library's transcendentals were 40 % of a sample's time in the
native loop (``model.native``). CasADi's code generator writes one assignment a line
(``aNN=sin(aMM);``), so the value a line reads is known: a variable and how many times
it was assigned before. Where the sine and the cosine of one value (or of its negative)
are both taken, the first of them becomes a ``sincos`` call into two temporaries and the
others read those. The numbers stay the library's own: glibc's sincos equals its sin and
cos, its sin is odd and cos even, bit for bit (2e7 arguments from 1e-12 to 1e12, both
signs; ``tests/test_native.py`` compares every result with CasADi's virtual machine).
Code of another form is left as it is.
"""

from __future__ import annotations

import re

__all__ = ["pair_sincos"]

_ASSIGN = re.compile(r"^  (a\d+)=(.*);$")
_TRIG = re.compile(r"^(sin|cos)\((a\d+)\)$")
_NEGATE = re.compile(r"^\(-(a\d+)\)$")
_START = re.compile(r"^\S.*\)\s*\{$")  # a function's definition, at the line's start
_DECLARE = re.compile(r"^  casadi_real a\d+(, a\d+)*;$")  # its variables (on one line or several)


def pair_sincos(source: str) -> str:
    """``source`` with the sine and cosine of each value taken by one ``sincos`` call."""
    lines = source.split("\n")
    function, version = -1, {}
    declared = {}  # function -> the line of its first declaration of variables
    negated = {}  # (function, variable, version) -> the value it is the negative of
    uses = {}  # value (function, variable, version) -> [(line, sin or cos, of its negative)]
    for k, line in enumerate(lines):
        if _START.match(line):
            function, version = function + 1, {}  # a new function: its variables start again
            continue
        if _DECLARE.match(line):
            declared.setdefault(function, k)
            continue
        found = _ASSIGN.match(line)
        if not found or function not in declared:
            continue
        target, expression = found.groups()
        trig, negation = _TRIG.match(expression), _NEGATE.match(expression)
        if trig:
            read = (function, trig.group(2), version.get(trig.group(2), 0))
            value = negated.get(read, read)
            uses.setdefault(value, []).append((k, trig.group(1), value != read))
        operand = negation and (function, negation.group(1), version.get(negation.group(1), 0))
        version[target] = version.get(target, 0) + 1
        if negation:  # what it reads is taken before the target changes (a08=(-a08);)
            negated[(function, target, version[target])] = operand
    paired = [(value[0], taken) for value, taken in uses.items()
              if {name for _, name, _ in taken} == {"sin", "cos"}]
    if not paired:
        return source
    temporaries: dict[int, list[str]] = {}  # the line of a function's declaration -> its temporaries
    for n, (function, taken) in enumerate(paired):
        s, c = f"twr_s{n}", f"twr_c{n}"
        temporaries.setdefault(declared[function], []).append(f"{s}, {c}")
        # sincos of what the first use reads (the value or its negative, as it is there);
        # a use of the other sign has the sine negated (odd), the cosine as it is (even).
        first, _, first_negated = taken[0]
        call = f"  sincos({_TRIG.match(_ASSIGN.match(lines[first]).group(2)).group(2)}, &{s}, &{c});"
        for k, name, of_negative in taken:
            target = _ASSIGN.match(lines[k]).group(1)
            read = c if name == "cos" else (s if of_negative == first_negated else f"(-{s})")
            lines[k] = f"  {target}={read};"
        lines[first] = call + "\n" + lines[first]
    for k, names in temporaries.items():
        lines[k] += f"\n  casadi_real {', '.join(names)};"
    return "#define _GNU_SOURCE\n" + "\n".join(lines)

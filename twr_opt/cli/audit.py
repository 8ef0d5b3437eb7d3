"""``twr-opt audit``: the derived model against the paper's eqs. (19) and (25)."""

from __future__ import annotations

from ..model.layout import Layout
from ..paper.audit import audit_layout
from . import common

__all__ = ["register", "run", "TOLERANCE"]

TOLERANCE = 1e-9


def register(sub) -> None:
    parser = common.add_command(
        sub, "audit", run, help="check the derived dynamics against the paper's eqs. (19)/(25)",
        description="Evaluate the derived inverse dynamics at random states and print the largest "
                    f"residual of eqs. (19)/(25); exit 1 if a relative residual exceeds {TOLERANCE:g}.")
    parser.add_argument("--states", default="1000", help="random states per layout (default 1000)")
    parser.add_argument("--seed", default="0", help="random seed (default 0)")
    common.add_params_option(parser)


def run(args) -> int:
    states = common.parse_integer("--states", args.states, minimum=1)
    seed = common.parse_integer("--seed", args.seed, minimum=0)
    params = common.load_params(args)
    if (params.m1, params.Iz1, params.Ix1, params.f1) != (params.m2, params.Iz2, params.Ix2, params.f2):
        raise ValueError("the printed eqs. (19)/(25) assume m1 = m2, Iz1 = Iz2, Ix1 = Ix2, f1 = f2")
    worst = 0.0
    print(f"{'layout':<11} {'equation':<9} {'states':>7} {'max rel. residual':>18} {'max abs. residual':>18}")
    for layout in Layout:
        result = audit_layout(params, layout, n=states, seed=seed)
        eq = "(19)" if layout is Layout.DRAGGING else "(25)"
        print(f"{layout.value:<11} {eq:<9} {result.n_states:>7} {result.max_relative_residual:>18.3e} "
              f"{result.max_absolute_residual:>18.3e}")
        worst = max(worst, result.max_relative_residual)
    ok = worst <= TOLERANCE
    print(f"{'PASS' if ok else 'FAIL'}: largest relative residual {worst:.3e} (tolerance {TOLERANCE:g})")
    return 0 if ok else 1

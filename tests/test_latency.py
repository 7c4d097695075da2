"""generator/latency.py: reassociating sums keeps the function (to rounding) and its operation
count, and shortens the dependent chain where the association was bad."""

from __future__ import annotations

import casadi as ca
import numpy as np

from generator import latency
from generator.casadi_functions import count_operations


def _same(f: ca.Function, g: ca.Function, rng: np.random.Generator) -> float:
    worst = 0.0
    for _ in range(20):
        ins = [rng.uniform(-1, 1, f.size_in(i)) for i in range(f.n_in())]
        a, b = f.call(ins), g.call(ins)
        for x, y in zip(a, b):
            x, y = np.array(x), np.array(y)
            worst = max(worst, float(np.max(np.abs(x - y))) / max(float(np.max(np.abs(x))), 1e-300))
    return worst


def test_forward_substitution_gets_shorter():
    """x = L^-1 b for a unit lower-triangular L, written the way a derivation writes it
    with each row's sum starting from the latest unknown): the latest unknown should enter
    last."""
    n = 8
    L, b = ca.SX.sym("L", n, n), ca.SX.sym("b", n)
    x = []
    for i in range(n):
        acc = b[i]
        for j in reversed(range(i)):
            acc = acc - L[i, j] * x[j]
        x.append(acc)
    f = ca.Function("solve", [L, b], [ca.vertcat(*x)], {"cse": True})
    g = latency.reassociate(f)
    assert _same(f, g, np.random.default_rng(1)) < 1e-13
    assert count_operations(g) <= count_operations(f)
    assert latency.critical_path(g) < 0.8 * latency.critical_path(f)


def test_shared_sums_and_negations_are_kept():
    a, b, c, d = (ca.SX.sym(s) for s in "abcd")
    shared = a * b + c                     # used twice: stays one node
    y1 = -(shared - d * a) - c * c
    y2 = shared * d - (-(a - b))
    f = ca.Function("f", [ca.vertcat(a, b, c, d)], [ca.vertcat(y1, y2, -(a + b))], {"cse": True})
    g = latency.reassociate(f)
    assert _same(f, g, np.random.default_rng(2)) < 1e-14
    assert count_operations(g) <= count_operations(f)


def test_forward_dynamics_as_built_against_the_graph_before_the_pass():
    """Panda's forward dynamics as emitted (reassociated) against the same expression graph
    before the pass: equal to rounding, no more operations, a shorter critical path."""
    import generator
    from generator.casadi_functions import REASSOCIATED, build_functions, core_expressions
    from generator.derive import derive
    assert "forward_dynamics" in REASSOCIATED
    dyn = derive(generator.read("panda"))
    core = core_expressions(dyn)
    s = core.symbols
    before = ca.Function("fd", [s["q"], s["qd"], s["tau"]],
                         [ca.densify(y) for y in core.outputs["forward_dynamics"]], {"cse": True})
    after = build_functions(dyn)["forward_dynamics"].function
    assert _same(before, after, np.random.default_rng(3)) < 1e-12
    assert count_operations(after) <= count_operations(before)
    assert latency.critical_path(after) < latency.critical_path(before)

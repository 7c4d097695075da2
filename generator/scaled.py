"""J with the link rotations carried in scaled columns: fewer products through inexact twists.

A fixed twist by an angle that is not a quarter turn (xarm7's URDF writes 1.5708 rad, 3.7e-6 rad
over one) has four entries that are neither 0 nor +-1, so turning a frame's columns
through it costs 12 multiplications, and the joint's own rotation 12 more. Here every column of
a link frame's rotation is carried times a constant of its own: the true rotation is
R = Rc diag(d), so a step by a local rotation K becomes Rc' = Rc (diag(d) K diag(d')^-1), and
each new scale d'_k can make one more entry of that product exactly 1 (or a plain cos q, sin q).
With the scales right, a twist costs 6 multiplications instead of 12, at the price of a
scalar product or two in the joint's rotation (cos q_i times a constant).

The scales are chosen by a beam search over the whole chain (``plan``), on a cost model that
counts the vector and scalar multiplications of each step. The columns that give an axis z_i,
which J outputs, are held at scale 1 (J would be right with any scale, but every z_i would
cost a product more); the other columns reach J only through the offsets between the joints,
whose expanded terms are numbers times cos q, sin q or q, so that a scale folds into the
numbers for free (with numeric parameters, the only ones emitted; the plan does not count the
offsets). Scales stay within [1/8, 8], so that no column is carried at a magnitude far from its
own: a carried column's norm is 1/d_k. The form is one of the candidates of
casadi_functions.jacobian_forms, emitted only where it is the quickest; on frames whose twists
are exact every scale stays 1, the form is the base one, and it is not built.
"""

from __future__ import annotations

import itertools

import sympy as sp

from .derive import Kinematics, _ParamFactory, columns_from_tip, exact, fixed_transform, joint_motion
from .program import Program, ProgramBuilder

LOW, HIGH = 0.125, 8.0          # the range of a column's scale
BEAM = 64                       # scale vectors kept per step of the search
_ONE = 1e-15                    # a product within this of +-1 is 1 (it is by construction)

Scales = tuple[float, float, float]


def _coefficient(K: sp.Matrix, j: int, k: int, dj: float, dk: float) -> sp.Expr:
    """Entry (j, k) of diag(d) K diag(d')^-1: K_jk d_j / d'_k, exactly +-1 times K_jk's
    expression when the scales cancel, and a plain +-symbol when they cancel a single term's
    constant (0.8 sin q at d_j / d'_k = 1.25), as _cost counts it."""
    x, r = K[j, k], dj / dk
    if x == 0:
        return sp.Integer(0)
    if x.is_Number:
        v = float(x) * r
        return sp.Integer(1 if v > 0 else -1) if abs(abs(v) - 1.0) <= _ONE else exact(v)
    if abs(abs(r) - 1.0) <= _ONE:
        return sp.expand(x if r > 0 else -x)
    y = sp.expand(x * exact(r))
    c, rest = y.as_coeff_Mul()                       # c * symbol whose c the scales made +-1
    if rest.is_Symbol and abs(abs(float(c)) - 1.0) <= _ONE:
        return rest if c > 0 else -rest
    return y


def _entries(K: sp.Matrix) -> list[list[tuple[int, float]]]:
    """Per entry of a step's rotation: (0, 0) zero, (1, value) a number, (2, c) a single term
    c * (symbol), (3, 1) any other expression."""
    out = []
    for j in range(3):
        row = []
        for k in range(3):
            x = K[j, k]
            if x == 0:
                row.append((0, 0.0))
            elif x.is_Number:
                row.append((1, float(x)))
            else:
                terms = sp.Add.make_args(sp.expand(x))
                c, rest = terms[0].as_coeff_Mul()
                row.append((2, float(c)) if len(terms) == 1 and rest.is_Symbol else (3, 1.0))
        out.append(row)
    return out


def _cost(E: list[list[tuple[int, float]]], d: Scales, dk: float, k: int) -> int:
    """Multiplications of column k of a step (entries E, _entries): 3 per coefficient applied
    to a vector (none for +-1), 1 more where the coefficient is a symbol times a constant."""
    ops = 0
    for j in range(3):
        kind, v = E[j][k]
        one = abs(abs(v * d[j] / dk) - 1.0) <= _ONE
        if kind == 1:
            ops += 0 if one else 3
        elif kind:
            ops += 3 if one else 4
    return ops


def _candidates(E: list[list[tuple[int, float]]], d: Scales, k: int,
                E_next: list[list[tuple[int, float]]] | None, next_exact: tuple[int, ...]) -> list[float]:
    """Scales for column k of a step: 1, each one that makes an entry of the column's product
    +-1 (or +-cos, +-sin), and each that makes an entry of an exact column of the next step 1."""
    out = [1.0]
    values = [d[j] * abs(E[j][k][1]) for j in range(3) if E[j][k][0] in (1, 2)]
    if E_next is not None:
        values += [1.0 / abs(E_next[k][m][1]) for m in next_exact if E_next[k][m][0] == 1]
    for v in values:
        if LOW <= v <= HIGH and all(abs(v - w) > _ONE * v for w in out):
            out.append(v)
    return out


def plan(steps: list[sp.Matrix], exact_columns: list[tuple[int, ...]]) -> list[Scales]:
    """The scales after each step of a chain of rotations (constant ones and the joints', over
    their cos/sin), columns ``exact_columns[t]`` of step t held at 1: a beam search (BEAM
    states per step) for the fewest multiplications by _cost."""
    entries = [_entries(K) for K in steps]
    states: dict[Scales, tuple[int, list[Scales]]] = {(1.0, 1.0, 1.0): (0, [])}
    for t, K in enumerate(entries):
        K_next = entries[t + 1] if t + 1 < len(steps) else None
        next_exact = exact_columns[t + 1] if K_next is not None else ()
        reached: dict[Scales, tuple[int, list[Scales]]] = {}
        for d, (cost, path) in states.items():
            options = [[1.0] if k in exact_columns[t] else _candidates(K, d, k, K_next, next_exact)
                       for k in range(3)]
            costs = [{s: _cost(K, d, s, k) for s in options[k]} for k in range(3)]
            for new in itertools.product(*options):
                total = cost + sum(costs[k][new[k]] for k in range(3))
                if new not in reached or reached[new][0] > total:
                    reached[new] = (total, path + [new])
        states = dict(sorted(reached.items(), key=lambda kv: kv[1][0])[:BEAM])
    return min(states.values(), key=lambda v: v[0])[1]


def _apply(C: list[sp.Matrix], d: Scales, x: sp.Matrix) -> sp.Matrix:
    """R x (R = Rc diag(d)) of a vector x of constants or expressions."""
    out = sp.zeros(3, 1)
    for j in range(3):
        if x[j] != 0:
            out += C[j] * (x[j] * exact(d[j]))
    return out.applyfunc(sp.expand)


def _step(C: list[sp.Matrix], d: Scales, K: sp.Matrix, new: Scales, b: ProgramBuilder
          ) -> list[sp.Matrix]:
    """The carried columns of R K at scales ``new``."""
    cols = []
    for k in range(3):
        v = sp.zeros(3, 1)
        for j in range(3):
            c = _coefficient(K, j, k, d[j], new[k])
            if c != 0:
                v += C[j] * c
        cols.append(b.let_matrix(v.applyfunc(sp.expand)))
    return cols


def jacobian_scaled(kin: Kinematics, only_if_scaled: bool = False
                    ) -> tuple[Program, sp.ImmutableMatrix] | None:
    """J (rows [v_tip; w], base axes) with the link rotations in scaled columns, and the
    assignments it adds after the kinematics' program (names u<k>). The arms p_e - o_i are
    summed from the tip, as in derive.kinematics. With ``only_if_scaled``, None where every
    scale is 1: the form is then the base one (kin.J), and building it again would take most of
    the 0.04-0.08 s this function takes on a 7-joint arm (the plan takes 1 ms)."""
    chain = kin.chain
    pf = _ParamFactory(kin.parameters.symbolic)
    pf.values.update(dict(kin.parameters.values))
    b = ProgramBuilder(kin.program, prefix="u")
    steps, offsets = [], []
    for i, joint in enumerate(chain.joints):
        _, Rf, cs = kin.frames[i]                      # the fixed rotation after the fold
        _, pfix = fixed_transform(joint.origin, pf)
        local_R, local_p = joint_motion(joint, cs, kin.q[i], pf)
        steps += [sp.Matrix(Rf), local_R]
        offsets.append((pfix, local_p))
    axis_columns = [tuple(k for k in range(3) if joint.axis[k] != 0) for joint in chain.joints]
    scales = plan(steps, [c for cols in axis_columns for c in (cols, ())])
    if only_if_scaled and all(v == 1.0 for d in scales for v in d):
        return None

    C = [sp.Matrix([1, 0, 0]), sp.Matrix([0, 1, 0]), sp.Matrix([0, 0, 1])]
    d: Scales = (1.0, 1.0, 1.0)
    legs, axes = [], []
    for i, joint in enumerate(chain.joints):
        pfix, local_p = offsets[i]
        fix = b.let_matrix(_apply(C, d, pfix))                          # p_{i-1} -> o_i
        C, d = _step(C, d, steps[2 * i], scales[2 * i], b), scales[2 * i]
        axes.append(b.let_matrix(_apply(C, d, sp.Matrix([exact(a) for a in joint.axis]))))
        seg = b.let_matrix(_apply(C, d, local_p))                        # o_i -> p_i
        C, d = _step(C, d, steps[2 * i + 1], scales[2 * i + 1], b), scales[2 * i + 1]
        legs.append((fix, seg))
    _, pt = fixed_transform(chain.tool, pf)
    J = columns_from_tip(chain, axes, legs, b.let_matrix(legs[-1][1] + _apply(C, d, pt)), b)
    program = Program(b.freeze().assignments[len(kin.program.assignments):])
    return program, sp.ImmutableMatrix(J)

"""Stage 3a: the derivation's SymPy program -> named CasADi Functions.

The translation walks the straight-line program once, mapping each assignment to an SX node,
so the sharing built into the derivation becomes sharing in the CasADi graph. Only the node
types the derivation produces are accepted (numbers, +, *, integer and half powers, sin, cos);
anything else is a bug and fails loudly.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable, Iterable

import casadi as ca
import sympy as sp

from . import joint_law, latency
from .derive import Dynamics, Kinematics, jacobian_from_tip
from .scaled import jacobian_scaled
from .errors import BuildError
from .functions import FUNCTIONS, Dims, FunctionDef, dimensions
from .program import Backend, UnsupportedExpression, power_by_products, walk

ARITHMETIC_OPS = {
    ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_NEG, ca.OP_SQ, ca.OP_SQRT, ca.OP_SIN,
    ca.OP_COS, ca.OP_TWICE, ca.OP_INV, ca.OP_SIGN, ca.OP_FABS, ca.OP_POW, ca.OP_CONSTPOW,
    ca.OP_TAN, ca.OP_EXP, ca.OP_LOG, ca.OP_FMIN, ca.OP_FMAX,
}


@dataclass(frozen=True)
class FunctionSpec:
    """One emitted function: its CasADi object plus what the loader needs to call it."""

    name: str                                      # e.g. "M"
    function: ca.Function                          # named "<robot>_<name>"
    inputs: tuple[tuple[str, int], ...]            # (name, length)
    outputs: tuple[tuple[str, tuple[int, int]], ...]  # (name, (rows, cols))
    doc: str
    vector: tuple[bool, ...] = ()                  # per output: a vector, returned as (rows,)

    @functools.cached_property
    def operations(self) -> int:
        """Arithmetic operations of one call (a graph of calls counted with its callees inlined);
        counted once per spec (the build asks for it when it emits, compiles and records)."""
        return count_operations(self.scalar_function)

    @property
    def scalar_function(self) -> ca.Function:
        """The function as one SX graph (an MX graph of calls expanded)."""
        return self.function.expand() if self.function.is_a("MXFunction") else self.function


def count_operations(f: ca.Function) -> int:
    """Arithmetic operations (add, mul, sin, ...) in an SX Function's algorithm."""
    return sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) in ARITHMETIC_OPS)


# SX.binary builds the same nodes as the operators + and *, about eight times faster from Python
# (the operators first dispatch through SWIG's overloads): the translation's time is mostly these.
CASADI = Backend("casadi", number=ca.SX, add=lambda a, b: ca.SX.binary(ca.OP_ADD, a, b),
                 mul=lambda a, b: ca.SX.binary(ca.OP_MUL, a, b),
                 power=power_by_products, sqrt=ca.sqrt, sin=ca.sin, cos=ca.cos)


def _translate(expr: sp.Basic, env: dict[sp.Symbol, ca.SX]) -> ca.SX:
    try:
        return walk(expr, env, CASADI)
    except UnsupportedExpression as exc:
        raise BuildError(str(exc)) from None


@dataclass(frozen=True)
class Factor:
    """A = L diag(d) L^T with L unit lower triangular (L[i][j] for j < i) and inv_d = 1/d."""

    L: list[list[ca.SX]]
    inv_d: list[ca.SX]


def cholesky_factor(A: ca.SX) -> Factor:
    """The square-root-free Cholesky factorization (L D L^T) of a symmetric positive definite A,
    unrolled.

    No square roots and one division per row (the reciprocals of D): the plain L L^T form takes
    n square roots and divides by them again in every solve, and those are the slowest
    operations on the factorization's critical path.
    """
    n = A.shape[0]
    L: list[list[ca.SX]] = [[None] * n for _ in range(n)]  # type: ignore[list-item]
    d: list[ca.SX] = [None] * n  # type: ignore[list-item]
    inv: list[ca.SX] = [None] * n  # type: ignore[list-item]
    for j in range(n):
        u = [L[j][k] * d[k] for k in range(j)]        # L_jk d_k, shared by the whole column
        s = A[j, j]
        for k in range(j):
            s = s - L[j][k] * u[k]
        d[j] = s
        inv[j] = 1 / s
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s = s - L[i][k] * u[k]
            L[i][j] = s * inv[j]
    return Factor(L, inv)


def cholesky_apply(F: Factor, b: ca.SX) -> ca.SX:
    """x with L D L^T x = b, for each column of b."""
    L, inv = F.L, F.inv_d
    n = len(L)
    columns = []
    for c in range(b.shape[1]):
        y: list[ca.SX] = [None] * n  # type: ignore[list-item]
        for i in range(n):
            s = b[i, c]
            for k in range(i):
                s = s - L[i][k] * y[k]
            y[i] = s
        x: list[ca.SX] = [None] * n  # type: ignore[list-item]
        for i in reversed(range(n)):
            s = y[i] * inv[i]
            for k in range(i + 1, n):
                s = s - L[k][i] * x[k]
            x[i] = s
        columns.append(ca.vertcat(*x))
    return ca.horzcat(*columns)


def _cholesky_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """Solve A x = b for symmetric positive definite A by an unrolled Cholesky factorization."""
    return cholesky_apply(cholesky_factor(A), b)


def bias_of(tau: ca.SX, qdd: ca.SX) -> ca.SX:
    """The Newton-Euler bias C qd + G: the torques ``tau`` at qdd = 0 (CasADi drops the terms
    that vanish, as a derivation with zero accelerations would)."""
    return ca.substitute(tau, qdd, ca.SX.zeros(qdd.shape))


@dataclass(frozen=True)
class CoreExpressions:
    """The translated derivation: input symbols and the expressions of every core output."""

    symbols: dict[str, ca.SX]            # q, qd, qdd, tau
    outputs: dict[str, tuple[ca.SX, ...]]
    armature: ca.DM


def translate_program(dyn: Dynamics, env: dict[sp.Symbol, ca.SX]) -> Callable[[sp.MatrixBase], ca.SX]:
    """Translate every assignment of the derivation's program into ``env`` (which holds the
    inputs' SX symbols); returns the translator of a matrix of the derivation to a dense SX."""
    for sym, expr in dyn.program.assignments:
        env[sym] = _translate(expr, env)

    def mat(m: sp.MatrixBase) -> ca.SX:
        out = ca.SX(m.rows, m.cols)
        for i in range(m.rows):
            for j in range(m.cols):
                out[i, j] = _translate(m[i, j], env)
        return ca.densify(out)

    return mat


def _fewest_operations(inputs: list[ca.SX], candidates: list[ca.SX], index: bool = False):
    """Of equal expressions built along different derivations, the one with the fewest
    operations after common subexpression elimination (the first on a tie); its index if
    ``index``."""
    ops = [count_operations(ca.Function("candidate", inputs, [ca.densify(y)], {"cse": True}))
           for y in candidates]
    best = ops.index(min(ops))
    return best if index else candidates[best]


def jacobian_forms(kin: Kinematics, env: dict[sp.Symbol, ca.SX],
                   mat: Callable[[sp.MatrixBase], ca.SX]) -> list[ca.SX]:
    """J's five forms: arms summed in base axes, in link frame 1's, from the tip in either
    (derive.jacobian_from_tip), and in base axes with the rotations in scaled columns
    (scaled.jacobian_scaled); the programs of the last three are translated into ``env`` here
    (``mat`` is translate_program's translator over ``env``). Where no scale differs from 1
    (every twist exact), the fifth is the first itself, the same object, which quickest_index
    weighs once."""
    program, tip_forms = jacobian_from_tip(kin)
    scaled = jacobian_scaled(kin, only_if_scaled=True)
    for sym, expr in program.assignments + (scaled[0].assignments if scaled else ()):
        env[sym] = _translate(expr, env)
    forms = [mat(kin.J), mat(kin.J_local), *map(mat, tip_forms)]
    return forms + [mat(scaled[1]) if scaled else forms[0]]


def quickest_index(inputs: list[ca.SX], candidates: list[ca.SX]) -> int:
    """Of equal expressions built along different derivations, the index of the one with the
    least sum of its operation count after cse and its critical path (latency.critical_path, in
    cycles; the first on a tie): J's
    forms differ more in their longest chain of dependent operations than in their number (the
    arms summed from the tip after the last link's pose, or formed in the joints' axes alongside
    it), and the two weigh about alike in their native times. `python bench/emitted.py
    --sections forms` times the forms side by side (paired native samples): the sum picks the
    fastest form or one within 1 % of it on panda, ur5, sawyer, baxter_left, xarm7 (as written and
    with its angles snapped) and the 20-joint chain; the fewest operations alone would take
    a form 1.32x slower on baxter_left, the shortest path alone one 1.08x slower on xarm7. On the
    7-joint chain, in later runs (after the sines' batch changed), it takes one 5-6 % slower than
    the fastest (both 86 cycles long; 140 operations against 149), which neither count predicts."""
    first = [next(i for i, x in enumerate(candidates) if x is y) for y in candidates]
    scores: list[float] = []
    for i, y in enumerate(candidates):
        if first[i] < i:                    # the same object again: weighed once, never picked
            scores.append(float("inf"))
            continue
        f = ca.Function("candidate", inputs, [ca.densify(y)], {"cse": True})
        scores.append(count_operations(f) + latency.critical_path(f))
    return scores.index(min(scores))


def one_angle_polynomial(dyn: Dynamics) -> sp.Matrix | None:
    """The rigid-body torques as polynomials in the cosine and sine of the one joint angle they
    depend on, in Horner's form (coefficients over qd and qdd); None when they depend on more
    than one angle (or none).

    A 2-joint arm's torques depend on q2 alone. Newton-Euler computes them through the link
    velocities and forces that follow the sine of q2, so its longest chain of dependent
    operations runs after the sine; as a polynomial in (cos q2, sin q2) every coefficient is
    computed while the sine is, and only Horner's few steps follow it (chain2: 61 operations and
    89 -> 81 cycles; against Pinocchio-CasADi natively 0.87 -> 0.66, `python bench/scaling.py
    --no-time --peer`; its bias and forward dynamics, which core_expressions builds from the
    same form, 50 -> 43 and 73 -> 66 operations). From two angles on the expanded polynomial grows
    too fast (chain3: 182 -> 426 operations), so it is not built there: the test of the
    angles reads the program's dependencies only, nothing is expanded. Nor beyond three joints,
    where prismatic joints alone (polynomials in their positions) would make the expansion
    long."""
    if dyn.kinematics.n > 3:
        return None
    tau = list(dyn.rigid_tau)
    used = dyn.program.used_by(tau)
    trig = [(sym, expr) for sym, expr in used.assignments if isinstance(expr, (sp.sin, sp.cos))]
    if len({expr.args[0] for _, expr in trig}) != 1:
        return None
    gens = [sym for sym, _ in trig]
    expanded = used.expand(sp.Matrix(tau), keep=gens)
    return sp.Matrix([sp.polys.polyfuncs.horner(sp.expand(x), *gens) for x in expanded])


# The core functions by the half of the derivation a build translates them with (derive.PARTS):
# the base-frame composite bodies, or the joint-frame recursions. fk, J and Jdot need only the
# kinematics, which both halves hold; J, whose five forms are compared (jacobian_forms), goes
# with the joint half, so that the two processes of a build take about equally long.
PART_FUNCTIONS = {"world": ("fk", "Jdot", "C", "all"),
                  "joint": ("J", "M", "G", "bias", "inverse_dynamics", "forward_dynamics")}


def core_expressions(dyn: Dynamics, names: Iterable[str] | None = None) -> CoreExpressions:
    """Translate the numeric derivation and apply the joint law (joint_law.py); ``names``: the
    outputs wanted (default all; a half-derived ``dyn`` serves its PART_FUNCTIONS)."""
    kin = dyn.kinematics
    chain = kin.chain
    if dyn.parameters.symbolic:
        raise BuildError("code is emitted from numeric derivations only")
    want = set(names) if names is not None else {d.name for d in FUNCTIONS}
    n = chain.n
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    qdd, tau = ca.SX.sym("qdd", n), ca.SX.sym("tau", n)
    env: dict[sp.Symbol, ca.SX] = {}
    for i in range(n):
        env[kin.q[i]] = q[i]
        env[kin.qd[i]] = qd[i]
        env[dyn.qdd[i]] = qdd[i]
    rhs = ca.SX.sym("rhs", len(dyn.rhs))
    for i, sym in enumerate(dyn.rhs):
        env[sym] = rhs[i]
    mat = translate_program(dyn, env)
    armature = ca.DM([j.armature for j in chain.joints])
    outputs: dict[str, tuple[ca.SX, ...]] = {}
    if want & {"fk", "J", "Jdot", "C", "all"}:
        J, Jdot, fk = mat(kin.J), mat(kin.Jdot), mat(kin.fk)
        if "J" in want:
            J_forms = jacobian_forms(kin, env, mat)
            outputs["J"] = (J_forms[quickest_index([q], J_forms)],)
        outputs.update(fk=(fk,), Jdot=(Jdot,))
    if want & {"C", "all"}:
        C = mat(dyn.C)
        outputs["C"] = (C,)
        if "all" in want:
            # M and G from C's own composite bodies; the kinematics in C's axes (link frame 1)
            # or the base frame's, whichever takes fewer operations together with the dynamics
            shared = (mat(dyn.M_shared), C, mat(dyn.G_shared))
            candidates = [shared + (J, Jdot, fk),
                          shared + (mat(kin.J_local), mat(kin.Jdot_local), mat(kin.fk_local))]
            outputs["all"] = candidates[_fewest_operations(
                [q, qd], [ca.vertcat(*map(ca.vec, c)) for c in candidates], index=True)]
    if want & {"M", "G", "bias", "inverse_dynamics", "forward_dynamics"}:
        M, G = mat(dyn.M), mat(dyn.G)
        viscous = ca.DM([j.viscous for j in chain.joints])
        coulomb = ca.DM([j.coulomb for j in chain.joints])
        # Newton-Euler terms (the check compares them with M qdd + C qd + G); the joint law adds
        # armature and friction (joint_law.py, the one definition).
        rigid_tau = mat(dyn.rigid_tau)
        polynomial = one_angle_polynomial(dyn)
        if polynomial is not None:   # the form for the inverse dynamics, its bias and forward dynamics
            forms = [rigid_tau, mat(polynomial)]
            rigid_tau = forms[quickest_index([q, qd, qdd], forms)]
        bias = bias_of(rigid_tau, qdd)
        tau_id = joint_law.inverse_dynamics(rigid_tau, qdd, qd, armature, viscous, coulomb, ca.sign)
        b_fd = joint_law.forward_dynamics_rhs(tau, bias, qd, viscous, coulomb, ca.sign)
        qdd_fd = _cholesky_solve(M + ca.diag(armature), b_fd)
        if dyn.qdd_articulated is not None:
            qdd_aba = ca.substitute(mat(dyn.qdd_articulated), rhs, b_fd)
            qdd_fd = _fewest_operations([q, qd, tau], [qdd_fd, qdd_aba])
        outputs.update(M=(M,), G=(G,), bias=(bias,), inverse_dynamics=(tau_id,),
                       forward_dynamics=(qdd_fd,))
    return CoreExpressions({"q": q, "qd": qd, "qdd": qdd, "tau": tau},
                           {k: v for k, v in outputs.items() if k in want}, armature)


def build_functions(dyn: Dynamics, names: Iterable[str] | None = None) -> dict[str, FunctionSpec]:
    """The core functions of a robot (numeric parameters only), in FUNCTIONS order; ``names``:
    only these (default all)."""
    core = core_expressions(dyn, names)
    chain = dyn.kinematics.chain
    return {d.name: make_spec(chain.name, dimensions(chain.n), d,
                              [core.symbols[a.name] for a in d.inputs], core.outputs[d.name])
            for d in FUNCTIONS if d.name in core.outputs}


# Functions whose sums are reassociated for a shorter critical path (latency.py says where it
# pays and how that was measured).
REASSOCIATED = frozenset({"forward_dynamics", "M"})


def make_spec(robot: str, dims: Dims | int, definition: FunctionDef, inputs: list[ca.SX],
              outputs: tuple[ca.SX, ...]) -> FunctionSpec:
    """The FunctionSpec of one declared function from its input symbols and output expressions;
    ``robot`` is the C symbol prefix (the robot's name, or <robot>_<group> for a group)."""
    d = definition
    shapes = d.output_shapes(dims)
    for (name, shape), y in zip(shapes, outputs):
        if tuple(y.shape) != shape:
            raise BuildError(f"{d.name}: output {name} has shape {y.shape}, declared {shape}")
    # cse: equal subexpressions built along different paths of the derivation become one node.
    f = ca.Function(f"{robot}_{d.name}", inputs, [ca.densify(y) for y in outputs],
                    [a.name for a in d.inputs], [a.name for a in d.outputs], {"cse": True})
    if d.name in REASSOCIATED:
        f = latency.reassociate(f)
    return FunctionSpec(d.name, f, d.input_sizes(dims), shapes, d.doc, d.vector_flags)


def symbolic_operation_counts(dyn: Dynamics) -> dict[str, int]:
    """Operations of M, C and G when the derivation keeps its parameters as symbols.

    The like-for-like figure to set beside SymPyBotics' counts (which keep the inertial
    parameters symbolic): each parameter becomes a CasADi input instead of a number.
    """
    kin = dyn.kinematics
    env: dict[sp.Symbol, ca.SX] = {}
    for sym in (*kin.q, *kin.qd, *dyn.qdd, *(p for p, _ in dyn.parameters.values)):
        env[sym] = ca.SX.sym(sym.name)
    inputs = list(env.values())
    mat = translate_program(dyn, env)
    out = {}
    for name, m in (("M", dyn.M), ("C", dyn.C), ("G", dyn.G)):
        out[name] = count_operations(ca.Function(name, inputs, [ca.vec(mat(m))]))
    return out

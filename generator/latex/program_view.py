"""Program form (larger arms): entries printed as the program computes them, through named
intermediate quantities, and the Christoffel symbols by forward-mode differentiation of the
program of M."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import sympy as sp

from ..program import is_trivial
from .context import Context
from .displays import Display, Entry, Equation
from .evaluate import evaluate_expr, evaluate_program, random_env
from .printer import subscript


PRINT_DERIVATIVES_MAX = 400     # derivative program of M printed only up to this many lines
ZERO_TOL = 1e-9                 # program form: |Gamma| below this (relative to |M|) is zero


def _differentiate(assignments: Sequence[tuple[sp.Symbol, sp.Expr]], q: Sequence[sp.Symbol],
                   trig_back: dict[sp.Expr, sp.Symbol]
                   ) -> tuple[list[tuple[sp.Symbol, sp.Expr]], dict[tuple[sp.Symbol, int], sp.Expr]]:
    """Forward-mode derivatives of a straight-line program with respect to each q_l.

    Returns the new assignments (derivative symbols, in program order) and D[(x, l)], the
    derivative of x by q_l as 0, a trivial expression or a new symbol.
    """
    new: list[tuple[sp.Symbol, sp.Expr]] = []
    D: dict[tuple[sp.Symbol, int], sp.Expr] = {}
    for x, f in assignments:
        free = f.free_symbols
        for l, ql in enumerate(q):
            terms = []
            for y in free:
                dy = sp.Integer(1) if y == ql else D.get((y, l))
                if dy is not None and dy != 0:
                    terms.append(sp.diff(f, y) * dy)
            if not terms:
                continue
            d = sp.Add(*terms).xreplace(trig_back)
            if d == 0:
                continue
            if not is_trivial(d):
                sym = sp.Dummy(f"d{l}{x.name}", real=True)
                new.append((sym, d))
                d = sym
            D[(x, l)] = d
    return new, D


def program_display(ctx: Context, shown: set, name: str, title: str, entries: Sequence[Entry],
                    matrix: tuple[str, sp.MatrixBase] | None = None, note: str = "",
                    skip_zero: bool = True) -> Display:
    """Entries as the program computes them: first the definitions of every intermediate
    quantity they need that is not ``shown`` yet (in program order), then the entries."""
    exprs = [e for _, e, _ in entries] + (list(matrix[1]) if matrix else [])
    sub = ctx.dyn.program.used_by([sp.sympify(e) for e in exprs])
    ctx.name_anonymous(s for s, _ in sub.assignments if s not in shown)
    defs = tuple(Equation(ctx.names[s], e, s) for s, e in sub.assignments if s not in shown)
    shown.update(s for s, _ in sub.assignments)
    ents = tuple(Equation(lhs, sp.sympify(e), None, idx) for lhs, e, idx in entries
                 if not (skip_zero and e == 0))
    mat = (matrix[0], sp.ImmutableMatrix(matrix[1])) if matrix else None
    return Display(name, title, defs, ents, mat, note=note)


def christoffel_program(ctx: Context) -> tuple[Display, dict]:
    """The non-zero Christoffel symbols through the derivative program of M (zero tested at random
    configurations, relative to ZERO_TOL max|M|), and Gamma[(k, j, i)] (both j <= i and j > i)."""
    n, dyn = ctx.n, ctx.dyn
    new, D = program_derivatives(ctx, "M")
    names = ctx.names
    sub = dyn.program.used_by(list(dyn.M))
    ctx.name_anonymous(s for s, _ in sub.assignments)
    for (x, l), d in D.items():
        if d.is_Symbol and d not in names:
            names[d] = rf"\partial_{{{l + 1}}} {names[x]}"
    # Derivatives of M that vanish at random configurations are identically zero (with
    # probability one); all dM/dq_1 are, for instance, since M does not depend on q_1.
    env = random_env(ctx, 4, 1)
    env = evaluate_program(sub.assignments, env)
    env = evaluate_program(new, env)
    scale = max(1.0, max(float(np.max(np.abs(evaluate_expr(sp.sympify(e), env)))) for e in dyn.M))
    zero_dm = 0

    def dm(a: int, b: int, l: int) -> sp.Expr:
        e = dyn.M[a, b]
        d = D.get((e, l), sp.Integer(0)) if e.is_Symbol else sp.Integer(0)
        if d != 0 and float(np.max(np.abs(evaluate_expr(d, env)))) <= ZERO_TOL * scale:
            return sp.Integer(0)
        return d

    for a in range(n):
        for b in range(a, n):
            zero_dm += sum(1 for l in range(n) if dm(a, b, l) == 0)
    gamma: dict[tuple[int, int, int], sp.Expr] = {}
    ents = []
    zero = 0
    for k in range(n):
        for i in range(n):
            for j in range(i + 1):
                e = (dm(k, j, i) + dm(k, i, j) - dm(i, j, k)) / 2
                if e == 0 or float(np.max(np.abs(evaluate_expr(e, env)))) <= ZERO_TOL * scale:
                    zero += 1
                    continue
                gamma[(k, j, i)] = gamma[(k, i, j)] = e
                ents.append(Equation(rf"\Gamma_{{{subscript(k + 1, j + 1, i + 1)}}}", e, None, (k, j, i)))
    printed = len(new) <= PRINT_DERIVATIVES_MAX
    defs = tuple(Equation(names[s], e, s) for s, e in new)
    total = n * n * (n + 1) // 2
    tol = int(math.log10(ZERO_TOL))
    note = (r"$\Gamma_{kji} = \tfrac12\bigl(\partial_i M_{kj} + \partial_j M_{ki} - \partial_k M_{ij}\bigr)$"
            r" with $\partial_l = \partial/\partial q_l$. The derivatives were computed for this document by"
            r" forward-mode differentiation of the program of $M$ (the chain rule applied to each of its"
            rf" intermediate quantities), which adds {len(new)} derivative quantities $\partial_l x$")
    if printed:
        note += ", listed first. "
    else:
        note += (r"; their defining lines are omitted here for size (each $\partial_l x$ is the derivative"
                 r" of the quantity it names). ")
    note += (rf"Of the {total} derivatives $\partial_l M_{{ij}}$ ($i \le j$), {zero_dm} vanish"
             rf" (zero at four random configurations, $|\cdot| < 10^{{{tol}}} \max|M|$; among them all"
             r" $\partial_l M_{ij}$ with $l \le \min(i, j)$) and are set to zero. "
             rf"Of the {total} symbols $\Gamma_{{kji}}$ with $j \le i$, {zero} are then zero; the other"
             rf" {len(ents)} are shown ($\Gamma_{{kji}} = \Gamma_{{kij}}$).")
    return Display("christoffel", "Christoffel symbols", defs if printed else (), tuple(ents),
                   hidden=() if printed else defs, note=note), gamma


def program_derivatives(ctx: Context, which: str) -> tuple[list, dict]:
    """Forward-mode derivatives by q of the program of M (or of the potential energies),
    computed once per context."""
    key = ("derivatives", which)
    if key not in ctx.cache:
        outputs = list(ctx.dyn.M) if which == "M" else list(ctx.dyn.potential)
        sub = ctx.dyn.program.used_by([sp.sympify(e) for e in outputs])
        trig_back = {(sp.sin if kind == "s" else sp.cos)(ctx.q[j]): s for s, (kind, j) in ctx.sc.items()}
        ctx.cache[key] = _differentiate(sub.assignments, ctx.q, trig_back)
    return ctx.cache[key]

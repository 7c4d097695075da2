"""Closed form (small arms): entries with the program substituted back, in canonical
trigonometric form, and the Christoffel symbols from the closed form of M."""

from __future__ import annotations

from typing import Sequence

import sympy as sp

from .context import Context
from .displays import Display, Entry, Equation
from .layout import matrix_fits
from .printer import make_printer, subscript


def closed_display(ctx: Context, name: str, title: str, entries: Sequence[Entry],
                   matrix: tuple[str, tuple[int, int]] | None = None, note: str = "",
                   skip_zero: bool = True) -> Display:
    """Entries with the program substituted back, in canonical form; with ``matrix`` (lhs,
    shape), shown as one matrix when it fits the line, else entry by entry."""
    tidy = ctx.tidy_all([ctx.expand(e) for _, e, _ in entries])
    ents = [Equation(lhs, t, None, idx) for (lhs, _, idx), t in zip(entries, tidy)]
    if matrix is not None:
        m = sp.ImmutableMatrix(*matrix[1], [e.rhs for e in ents])
        if matrix_fits(m, make_printer(ctx.names, ctx.q)):
            return Display(name, title, (), tuple(ents), (matrix[0], m), note=note)
    kept = tuple(e for e in ents if not (skip_zero and e.rhs == 0))
    return Display(name, title, (), kept, None, note=note)


def christoffel_closed(ctx: Context) -> tuple[Display, dict]:
    """The non-zero Christoffel symbols from the closed form of M, and Gamma[(k, j, i)] (all of them)."""
    n = ctx.n
    Mx = [[ctx.expand(ctx.dyn.M[i, j]) for j in range(n)] for i in range(n)]
    dM = [[[ctx.ddq(Mx[i][j], l) for j in range(n)] for i in range(n)] for l in range(n)]
    keys, exprs = [], []
    gamma: dict[tuple[int, int, int], sp.Expr] = {}
    for k in range(n):
        for i in range(n):
            for j in range(i + 1):
                e = (dM[i][k][j] + dM[j][k][i] - dM[k][i][j]) / 2
                gamma[(k, j, i)] = gamma[(k, i, j)] = e
                keys.append((k, j, i))
                exprs.append(e)
    tidy = ctx.tidy_all(exprs)
    ents = tuple(Equation(rf"\Gamma_{{{subscript(k + 1, j + 1, i + 1)}}}", t, None, (k, j, i))
                 for (k, j, i), t in zip(keys, tidy) if t != 0)
    note = (r"$\Gamma_{kji} = \tfrac12\bigl(\partial M_{kj}/\partial q_i + \partial M_{ki}/\partial q_j"
            r" - \partial M_{ij}/\partial q_k\bigr)$, from the closed form of $M$; "
            r"$\Gamma_{kji} = \Gamma_{kij}$, so each is shown once ($j \le i$); all others are zero.")
    return Display("christoffel", "Christoffel symbols", (), ents, note=note), gamma

"""Straight-line programs of SymPy expressions: the derivation's way to stay small.

A naive Lagrangian substitutes every link transform into every energy term and differentiates
the result: expression trees grow exponentially with the number of joints. Here every
non-trivial intermediate quantity (an entry of a rotation, a composite inertia, a spatial
velocity) is bound once to a fresh symbol ``x_k`` and later expressions refer to the symbol.
Each assignment stays a handful of operations, the whole program grows linearly with the work
done, and the emitters (CasADi, LaTeX) walk it in order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable

import sympy as sp


@dataclass(frozen=True)
class Program:
    """An ordered, immutable tuple of assignments ``symbol = expression``.

    Every expression refers only to inputs, parameters and earlier symbols.
    """

    assignments: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()

    def __len__(self) -> int:
        return len(self.assignments)

    def expand(self, exprs: sp.MatrixBase | sp.Expr, keep: Iterable[sp.Symbol] = ()) -> sp.MatrixBase | sp.Expr:
        """Substitute the program back into ``exprs`` (for small arms and tests only)."""
        kept = set(keep)
        values: dict[sp.Symbol, sp.Expr] = {}
        for sym, expr in self.assignments:
            if sym in kept:
                continue
            values[sym] = expr.xreplace(values)
        return exprs.xreplace(values)

    def used_by(self, exprs: Iterable[sp.Expr]) -> "Program":
        """The sub-program that the given expressions depend on (dead assignments dropped)."""
        needed: set[sp.Symbol] = set()
        for e in exprs:
            needed |= e.free_symbols
        kept = []
        for sym, expr in reversed(self.assignments):
            if sym in needed:
                kept.append((sym, expr))
                needed |= expr.free_symbols
        return Program(tuple(reversed(kept)))


class ProgramBuilder:
    """Appends assignments; used inside one derivation stage, then frozen with :meth:`freeze`."""

    def __init__(self, start: Program | None = None, prefix: str = "x") -> None:
        self._assignments: list[tuple[sp.Symbol, sp.Expr]] = list(start.assignments if start else ())
        self._prefix = prefix
        self._count = len(self._assignments)

    def let(self, expr: sp.Expr, name: str | None = None) -> sp.Expr:
        """Bind ``expr`` to a fresh symbol unless it is already trivial (number, symbol, -symbol)."""
        expr = sp.sympify(expr) if not isinstance(expr, sp.Basic) else expr
        if is_trivial(expr):
            return expr
        self._count += 1
        sym = sp.Symbol(name or f"{self._prefix}{self._count}", real=True)
        self._assignments.append((sym, expr))
        return sym

    def bind(self, expr: sp.Expr, name: str | None = None) -> sp.Expr:
        """Bind ``expr`` to a fresh symbol unless it is a number: for outputs whose entries
        must be symbols of the program (the LaTeX stage differentiates M through them)."""
        expr = sp.sympify(expr) if not isinstance(expr, sp.Basic) else expr
        if expr.is_Number:
            return expr
        self._count += 1
        sym = sp.Symbol(name or f"{self._prefix}{self._count}", real=True)
        self._assignments.append((sym, expr))
        return sym

    def let_all(self, exprs: Iterable[sp.Expr]) -> list[sp.Expr]:
        return [self.let(e) for e in exprs]

    def let_matrix(self, m: sp.MatrixBase) -> sp.Matrix:
        return sp.Matrix(m.rows, m.cols, self.let_all(list(m)))

    def freeze(self) -> Program:
        return Program(tuple(self._assignments))


def is_trivial(expr: sp.Expr) -> bool:
    """Numbers, symbols and their negatives need no assignment of their own."""
    if expr.is_Atom:
        return True
    if expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1 and expr.args[1].is_Atom:
        return True
    return False


# ---------------------------------------------------------------------------------------------
# One walker over the derivation's expression types; a backend is a table of operations.


@dataclass(frozen=True)
class Backend:
    """The operations a backend provides for the node types the derivation produces.

    number(x: float); add(a, b); mul(a, b); power(base, k) for an integer k; sqrt(a); sin(a);
    cos(a). The walker handles the rest, so every backend accepts exactly the same expressions.
    """

    name: str
    number: Callable[[float], Any]
    add: Callable[[Any, Any], Any]
    mul: Callable[[Any, Any], Any]
    power: Callable[[Any, int], Any]
    sqrt: Callable[[Any], Any]
    sin: Callable[[Any], Any]
    cos: Callable[[Any], Any]


class UnsupportedExpression(ValueError):
    """An expression outside the derivation's node types (a bug in the derivation)."""


def walk(expr: sp.Basic, env: dict[sp.Symbol, Any], backend: Backend) -> Any:
    """The value of ``expr`` in ``backend``, symbols looked up in ``env``.

    Node types: symbols, numbers, +, *, integer powers, the square root (power 1/2), sin, cos;
    anything else raises UnsupportedExpression.
    """
    if expr.is_Symbol:
        return env[expr]
    if expr.is_Number:
        return backend.number(float(expr))
    if expr.is_Pow:
        base, exponent = expr.args
        value = walk(base, env, backend)
        if exponent.is_Integer:
            return backend.power(value, int(exponent))
        if exponent == sp.Rational(1, 2):
            return backend.sqrt(value)
        raise UnsupportedExpression(f"unexpected power {expr} in the derivation")
    args = [walk(a, env, backend) for a in expr.args]
    if expr.is_Add or expr.is_Mul:
        combine = backend.add if expr.is_Add else backend.mul
        out = args[0]
        for a in args[1:]:
            out = combine(out, a)
        return out
    if isinstance(expr, sp.sin):
        return backend.sin(args[0])
    if isinstance(expr, sp.cos):
        return backend.cos(args[0])
    raise UnsupportedExpression(f"unexpected expression type {type(expr).__name__} in the "
                                f"derivation: {expr}")


def power_by_products(base: Any, k: int) -> Any:
    """Integer powers as the derivation produces them: squares by a product, -1 by a division."""
    if k == 2:
        return base * base
    if k == -1:
        return 1 / base
    return base ** k

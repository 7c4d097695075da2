"""What the document shows, before printing: equations, displays, checks and the derivation."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from ..derive import Dynamics
from ..description import Chain
from .evaluate import evaluate_expr


@dataclass(frozen=True)
class Equation:
    """One displayed line ``lhs = rhs``.

    symbol: the program symbol the line defines (program form), so that the lines of a display
    can be evaluated in order; index: the entry of the quantity (0-based), () for definitions.
    """

    lhs: str
    rhs: sp.Expr
    symbol: sp.Symbol | None = None
    index: tuple[int, ...] = ()


@dataclass(frozen=True)
class Display:
    """One displayed quantity: intermediate definitions, then its entries."""

    name: str
    title: str
    definitions: tuple[Equation, ...] = ()
    entries: tuple[Equation, ...] = ()
    matrix: tuple[str, sp.ImmutableMatrix] | None = None   # shown as lhs = [matrix]
    hidden: tuple[Equation, ...] = ()   # definitions needed to evaluate, too long to print
    note: str = ""                      # LaTeX prose shown before the equations


@dataclass(frozen=True)
class Check:
    """One consistency check of the derivation, stated in the document."""

    statement: str   # LaTeX
    result: str      # LaTeX
    passed: bool


@dataclass(frozen=True)
class Derivation:
    """Everything the document shows, as SymPy expressions (see :func:`derivation`)."""

    chain: Chain
    symbolic: bool
    closed: bool
    dynamics: Dynamics
    names: dict[sp.Symbol, str]
    sections: dict[str, tuple[Display, ...]]
    textbook: tuple[Display, ...] = ()
    checks: tuple[Check, ...] = ()
    parameter_values: dict[sp.Symbol, float] = field(default_factory=dict)

    def evaluate(self, env: dict[sp.Symbol, Any]) -> dict[str, list[dict[tuple[int, ...], Any]]]:
        """The value of every displayed entry: {section: [{index: value} per display]}.

        Evaluates the displayed definitions (and the hidden ones) in document order, as a reader
        would. env: values of q_i, qd_i and, for symbolic documents, of the parameters
        (``parameter_values``); numbers or numpy arrays.
        """
        env = dict(env)
        out: dict[str, list[dict[tuple[int, ...], Any]]] = {}
        for name, displays in self.sections.items():
            out[name] = []
            for d in displays:
                for eq in d.definitions + d.hidden:
                    env[eq.symbol] = evaluate_expr(eq.rhs, env)
                out[name].append({eq.index: evaluate_expr(eq.rhs, env) for eq in d.entries})
        return out

    def display(self, name: str) -> Display:
        """The single display of a quantity (M, C, G, J, fk, Jdot, christoffel, ...)."""
        shown = self.sections[name]
        if len(shown) != 1:
            raise ValueError(f"{name} has {len(shown)} displays (one per link)")
        return shown[0]


Entry = tuple[str, sp.Expr, tuple[int, ...]]

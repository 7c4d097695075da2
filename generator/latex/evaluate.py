"""Numeric evaluation of the derivation's expressions and programs, and random states to evaluate
them at."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Iterable

import numpy as np
import sympy as sp

from ..errors import BuildError
from ..program import Backend, UnsupportedExpression, power_by_products, walk

if TYPE_CHECKING:
    from .context import Context


NUMPY = Backend("numpy", number=float, add=lambda a, b: a + b, mul=lambda a, b: a * b,
                power=power_by_products, sqrt=np.sqrt, sin=np.sin, cos=np.cos)


def evaluate_expr(expr: sp.Expr, env: dict[sp.Symbol, Any]) -> Any:
    """Evaluate an expression of the derivation's node types (program.walk) with numpy."""
    try:
        return walk(expr, env, NUMPY)
    except UnsupportedExpression as exc:
        raise BuildError(f"cannot evaluate: {exc}") from None


def evaluate_program(assignments: Iterable[tuple[sp.Symbol, sp.Expr]], env: dict) -> dict:
    """``env`` extended by the value of every assignment, in order."""
    env = dict(env)
    for s, e in assignments:
        env[s] = evaluate_expr(e, env)
    return env


def random_env(ctx: Context, count: int, seed: int) -> dict[sp.Symbol, Any]:
    """``count`` random states: q_i in [-pi, pi] [rad or m], qd_i in [-1, 1], and the parameter values."""
    rng = np.random.default_rng(seed)
    env: dict[sp.Symbol, Any] = {}
    for q, qd in zip(ctx.kin.q, ctx.kin.qd):
        env[q] = rng.uniform(-np.pi, np.pi, count)
        env[qd] = rng.uniform(-1.0, 1.0, count)
    for s, v in ctx.values.items():
        env[s] = np.full(count, v)
    return env

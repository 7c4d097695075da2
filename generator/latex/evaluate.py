"""Numeric evaluation of the derivation's expressions and programs, and random states to evaluate
them at."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Iterable

import numpy as np
import sympy as sp

from ..errors import BuildError

if TYPE_CHECKING:
    from .context import Context


def evaluate_expr(expr: sp.Expr, env: dict[sp.Symbol, Any]) -> Any:
    """Evaluate an expression of the derivation's node types (numbers, +, *, powers, sin, cos)."""
    if expr.is_Symbol:
        return env[expr]
    if expr.is_Number:
        return float(expr)
    args = [evaluate_expr(a, env) for a in expr.args]
    if expr.is_Add:
        return sum(args[1:], args[0])
    if expr.is_Mul:
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out
    if expr.is_Pow:
        return args[0] ** args[1]
    if isinstance(expr, sp.sin):
        return np.sin(args[0])
    if isinstance(expr, sp.cos):
        return np.cos(args[0])
    raise BuildError(f"cannot evaluate {type(expr).__name__} in {expr}")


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

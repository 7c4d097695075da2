"""Consistency checks of the derivation stated in the document (exact in closed form, at random
states in program form)."""

from __future__ import annotations

import numpy as np
import sympy as sp

from .context import Context
from .displays import Check
from .evaluate import evaluate_expr, evaluate_program, random_env
from .printer import num_tex
from .program_view import program_derivatives


def consistency_checks(ctx: Context, gamma: dict) -> list[Check]:
    """M from T, G from U, C from the Christoffel symbols ``gamma`` and the skew symmetry of
    Mdot - 2C: exactly in closed form, at 8 random states (relative deviation < 1e-9) otherwise."""
    n, dyn, kin = ctx.n, ctx.dyn, ctx.kin
    T = sum(dyn.kinetic, sp.Integer(0))
    U = sum(dyn.potential, sp.Integer(0))
    statements = [
        r"$M_{ij} = \partial^2 T / \partial\dot q_i \partial\dot q_j$ with $T = \sum_k T_k$",
        r"$G_i = \partial U / \partial q_i$ with $U = \sum_k U_k$",
        r"$C_{kj} = \sum_i \Gamma_{kji}\,\dot q_i$",
        r"$\dot M - 2C$ is skew-symmetric",
    ]
    out = []
    if ctx.closed:
        Tx, Ux = ctx.expand(T), ctx.expand(U)
        Mx = [[ctx.expand(dyn.M[i, j]) for j in range(n)] for i in range(n)]
        ok = [all(ctx.is_zero(sp.diff(Tx, kin.qd[i], kin.qd[j]) - Mx[i][j]) for i in range(n) for j in range(n)),
              all(ctx.is_zero(ctx.ddq(Ux, i) - ctx.expand(dyn.G[i])) for i in range(n))]
        Cx = [[ctx.expand(dyn.C[k, j]) for j in range(n)] for k in range(n)]
        ok.append(all(ctx.is_zero(sum((gamma[(k, j, i)] * kin.qd[i] for i in range(n)), sp.Integer(0)) - Cx[k][j])
                      for k in range(n) for j in range(n)))
        Md = [[sum((ctx.ddq(Mx[k][j], i) * kin.qd[i] for i in range(n)), sp.Integer(0)) for j in range(n)]
              for k in range(n)]
        ok.append(all(ctx.is_zero(Md[k][j] - 2 * Cx[k][j] + Md[j][k] - 2 * Cx[j][k])
                      for k in range(n) for j in range(n)))
        for s, passed in zip(statements, ok):
            out.append(Check(s, "holds exactly (symbolic)" if passed else r"\textbf{fails}", passed))
        return out
    env = random_env(ctx, 8, 2)
    outs = list(dyn.M) + list(dyn.C) + list(dyn.G) + list(dyn.kinetic) + list(dyn.potential)
    sub = dyn.program.used_by([sp.sympify(e) for e in outs])
    env = evaluate_program(sub.assignments, env)
    newM, DM = program_derivatives(ctx, "M")
    newU, DU = program_derivatives(ctx, "U")
    env = evaluate_program(newM + newU, env)

    def val(e: sp.Expr) -> np.ndarray:
        return np.broadcast_to(np.asarray(evaluate_expr(sp.sympify(e), env), dtype=float), (8,))

    def der(e: sp.Expr, l: int, D: dict) -> np.ndarray:
        e = sp.sympify(e)
        if not e.is_Symbol:
            return np.zeros(8)
        return val(D.get((e, l), sp.Integer(0)))

    qd = [env[s] for s in kin.qd]
    M = np.array([[val(dyn.M[i, j]) for j in range(n)] for i in range(n)])
    C = np.array([[val(dyn.C[i, j]) for j in range(n)] for i in range(n)])
    scaleM = max(1.0, np.abs(M).max())
    Tnum = sum(val(t) for t in dyn.kinetic)
    err_T = np.abs(Tnum - 0.5 * np.einsum("is,ijs,js->s", np.array(qd), M, np.array(qd))).max()
    Ug = [sum((der(u, i, DU) for u in dyn.potential), np.zeros(8)) for i in range(n)]
    Gv = [val(dyn.G[i]) for i in range(n)]
    err_G = max(np.abs(Ug[i] - Gv[i]).max() for i in range(n))
    scaleG = max(1.0, max(np.abs(g).max() for g in Gv))
    gam = np.zeros((n, n, n, 8))
    for (k, j, i), e in gamma.items():
        gam[k, j, i] = val(e)
    err_C = np.abs(np.einsum("kjis,is->kjs", gam, np.array(qd)) - C).max()
    Md = np.array([[sum(der(dyn.M[k, j], i, DM) * qd[i] for i in range(n)) for j in range(n)] for k in range(n)])
    N = Md - 2 * C
    err_N = np.abs(N + N.transpose(1, 0, 2)).max()
    errs = [err_T / scaleM, err_G / scaleG, err_C / scaleM, err_N / scaleM]
    for s, e in zip(statements, errs):
        passed = e < 1e-9
        out.append(Check(s, rf"max.\ relative deviation ${num_tex(max(e, 0.0))}$"
                            r" at 8 random states", passed))
    return out

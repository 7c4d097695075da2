"""The textbook form of a planar arm with symbolic parameters: M, C, G in l_i, lc_i and I_i."""

from __future__ import annotations

import sympy as sp

from .context import Context
from .displays import Display, Equation


def is_planar_textbook(ctx: Context) -> bool:
    """A planar arm in standard DH with symbolic parameters: revolute joints about parallel z
    axes, links along x (alpha = d = offset = 0), centres of mass on the link lines."""
    ch = ctx.chain
    if not (ctx.closed and ctx.symbolic and ch.kind == "dh-standard"):
        return False
    for j, link in zip(ch.joints, ch.links):
        if j.kind != "revolute" or j.origin or any(s.kind != "tx" for s in j.post):
            return False
        if link.com[1] != 0.0 or link.com[2] != 0.0:
            return False
    return not ch.tool or all(s.kind[0] == "t" for s in ch.tool)


def textbook_displays(ctx: Context, sections: dict[str, tuple[Display, ...]]
                      ) -> tuple[tuple[Display, ...], dict[sp.Symbol, str]]:
    """M, C, G of a planar arm in l_i (link lengths), lc_i (joint i to the centre of mass of
    link i) and I_i (inertia about the centre of mass, normal to the plane): the displayed
    closed form with a_i = l_i, c_{ix} = lc_i - l_i, I_{izz} = I_i substituted. Returns the
    displays and the LaTeX names of the new symbols."""
    subs: dict[sp.Symbol, sp.Expr] = {}
    names: dict[sp.Symbol, str] = {}
    syms = {s.name: s for s in ctx.values}
    for i in range(1, ctx.n + 1):
        l = sp.Symbol(f"l_{i}", real=True)
        lc = sp.Symbol(f"lc_{i}", real=True)
        I = sp.Symbol(f"I_{i}", real=True)
        names.update({l: rf"\ell_{{{i}}}", lc: rf"\ell_{{c{i}}}", I: f"I_{{{i}}}"})
        a = syms.get(f"a_{i}")
        if a is not None:
            subs[a] = l
        if f"c_{i}x" in syms:
            subs[syms[f"c_{i}x"]] = lc - (l if a is not None else 0)
        if f"I_{i}zz" in syms:
            subs[syms[f"I_{i}zz"]] = I
    out = []
    for name in ("M", "C", "G"):
        d = sections[name][0]
        exprs = [e.rhs.xreplace(subs) for e in d.entries]
        # Back to polynomials in s_i, c_i (the closed form uses sin/cos of joint angles).
        polys = [_to_sc(ctx, e) for e in exprs]
        tidy = ctx.tidy_all(polys)
        ents = tuple(Equation(e.lhs, t, None, e.index) for e, t in zip(d.entries, tidy))
        out.append(Display(name, d.title, (), ents))
    return tuple(out), names


def _to_sc(ctx: Context, e: sp.Expr) -> sp.Expr:
    """sin/cos of sums of joint angles back into polynomials of the s_i, c_i symbols."""
    s = {j: sym for sym, (k, j) in ctx.sc.items() if k == "s"}
    c = {j: sym for sym, (k, j) in ctx.sc.items() if k == "c"}
    reps = {}
    for f in e.atoms(sp.sin, sp.cos):
        reps[f] = sp.expand_trig(f).xreplace(
            {**{sp.sin(ctx.q[j]): s[j] for j in s}, **{sp.cos(ctx.q[j]): c[j] for j in c}})
    return sp.expand(e.xreplace(reps))

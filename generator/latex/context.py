"""The context the displays are built in: the derivation of one chain, the names of its program
symbols, and (closed form) the program substituted back and brought into canonical form."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import sympy as sp

from ..derive import Dynamics, Kinematics, dynamics, kinematics
from ..description import Chain
from .fourier import arrange, chop, float_scale, fourier
from .printer import program_names


CLOSED_FORM_MAX_JOINTS = 3      # more joints: program form
CLOSED_FORM_MAX_TERMS = 40      # a closed-form entry with more terms: program form instead


@dataclass(frozen=True)
class Context:
    """One chain's derivation with what the displays need: LaTeX names of the program symbols
    (``names``, completed as anonymous symbols are shown), the s_i, c_i symbols, the masses, the
    parameter values and, in closed form, the program substituted back (``expanded``)."""

    chain: Chain
    kin: Kinematics
    dyn: Dynamics
    symbolic: bool
    closed: bool
    names: dict[sp.Symbol, str]
    sc: dict[sp.Symbol, tuple[str, int]]          # s_i, c_i symbols -> ("s" | "c", joint)
    masses: tuple[sp.Symbol, ...]
    values: dict[sp.Symbol, float]                 # parameter values
    expanded: dict[sp.Symbol, sp.Expr]             # closed form: program substituted back
    cache: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.chain.n

    @property
    def q(self) -> tuple[sp.Symbol, ...]:
        return self.kin.q

    def expand(self, e: sp.Expr) -> sp.Expr:
        """A program expression as a polynomial in s_i, c_i (closed form)."""
        return sp.expand(sp.sympify(e).xreplace(self.expanded))

    def ddq(self, e: sp.Expr, l: int) -> sp.Expr:
        """d/dq_l of a polynomial in s_i, c_i (and q_l itself for prismatic joints)."""
        ql = self.q[l]
        out = sp.diff(e, ql)
        for sym, (kind, j) in self.sc.items():
            if j == l:
                partner = next(s for s, (k2, j2) in self.sc.items() if j2 == l and k2 != kind)
                out += sp.diff(e, sym) * (partner if kind == "s" else -partner)
        return sp.expand(out)

    def name_anonymous(self, symbols: Iterable[sp.Symbol]) -> None:
        """Name the program's anonymous symbols x_1, x_2, ... in the order they are shown."""
        count = self.cache.setdefault("x", [0])
        for s in symbols:
            if s not in self.names:
                count[0] += 1
                self.names[s] = f"x_{{{count[0]}}}"

    def fourier(self, e: sp.Expr) -> dict:
        return fourier(e, self.sc, self.n, self.cache)

    def tidy_all(self, exprs: Sequence[sp.Expr]) -> list[sp.Expr]:
        """Closed-form, tidy expressions of polynomials in s_i, c_i."""
        fs = [self.fourier(e) for e in exprs]
        if not self.symbolic:
            scale = float_scale(fs)
            fs = [chop(f, scale) for f in fs]
        return [arrange(f, self.q, self.masses) for f in fs]

    def is_zero(self, e: sp.Expr) -> bool:
        f = self.fourier(e)
        if not self.symbolic:
            f = chop(f, max(1.0, float_scale([f])))
        return not f


def _make_context(chain: Chain, symbolic: bool, closed: bool | None = None) -> Context:
    # the chain's own link frames: the document prints their transforms beside the description
    kin = kinematics(chain, symbolic=symbolic, reframe=False)
    dyn = dynamics(kin)
    sc: dict[sp.Symbol, tuple[str, int]] = {}
    for s, e in dyn.program.assignments:
        if isinstance(e, (sp.sin, sp.cos)) and e.args[0] in kin.q:
            sc[s] = ("s" if isinstance(e, sp.sin) else "c", kin.q.index(e.args[0]))
    values = dict(dyn.parameters.values)
    masses = tuple(s for s in values if re.fullmatch(r"m_\d+", s.name))
    if closed is None:
        closed = chain.n <= CLOSED_FORM_MAX_JOINTS
    expanded: dict[sp.Symbol, sp.Expr] = {}
    if closed:
        for s, e in dyn.program.assignments:
            if s not in sc:
                expanded[s] = e.xreplace(expanded)
    return Context(chain, kin, dyn, symbolic, closed, program_names(kin, dyn), sc, masses, values, expanded)


def build_context(chain: Chain, symbolic: bool) -> Context:
    """The context of ``chain``: closed form for small arms whose closed form stays readable,
    program form otherwise."""
    ctx = _make_context(chain, symbolic)
    if ctx.closed and not _closed_small_enough(ctx):
        ctx = _make_context(chain, symbolic, closed=False)
    return ctx


def _closed_small_enough(ctx: Context) -> bool:
    """The closed form stays readable: no entry of M, C or G has too many terms."""
    for m in (ctx.dyn.M, ctx.dyn.C, ctx.dyn.G):
        for e in m:
            f = ctx.fourier(ctx.expand(e))
            if sum(len(sp.Add.make_args(c)) for c in f.values()) > CLOSED_FORM_MAX_TERMS:
                return False
    return True

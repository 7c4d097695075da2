"""Stage 5: the derivation as a readable LaTeX document (and the LaTeX of one quantity).

The document follows the derivation of :mod:`generator.derive`: the description, the link
transforms and the tip pose, the Jacobian, each link's energies, M, the Christoffel symbols of
M, C, G and Jdot. What it prints are the derivation's own expressions; nothing is written by
hand. Two forms exist:

* closed form (arms of up to ``CLOSED_FORM_MAX_JOINTS`` joints): the straight-line program is
  substituted back, every entry is brought into a canonical trigonometric form (a Fourier
  polynomial in the joint angles, exact), collected by masses and factored. Planar arms with
  symbolic parameters are also shown in the textbook variables l_i, lc_i and I_i.
* program form (larger arms): the entries are printed as the program computes them, through
  named intermediate quantities (entries of link rotations R^(k), origins p^(k), joint axes
  z^(i), spatial velocities V^(k), ... and the program's anonymous x_k, renumbered).

Printing is SymPy's LaTeX printer (a subclass that rounds floats and writes s_1, c_{12});
symbol names in the derivation stay plain.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import jinja2
import numpy as np
import sympy as sp
from sympy.printing.latex import LatexPrinter

from .derive import Dynamics, Kinematics, dynamics, kinematics
from .description import Chain
from .errors import BuildError, GeneratorError
from .program import is_trivial
from .transforms import Step, quarter_turns, steps_matrix

TEMPLATES = Path(__file__).resolve().parent / "templates"

CLOSED_FORM_MAX_JOINTS = 3      # more joints: program form
CLOSED_FORM_MAX_TERMS = 40      # a closed-form entry with more terms: program form instead
PRINT_DERIVATIVES_MAX = 400     # derivative program of M printed only up to this many lines
FLOAT_DIGITS = 6                # significant digits of printed numbers
CHOP = 1e-12                    # closed form, numeric parameters: relative size of rounding noise
ZERO_TOL = 1e-9                 # program form: |Gamma| below this (relative to |M|) is zero
LINE_WIDTH = 78                 # rough width budget of one display line [characters]
LINES_PER_ALIGN = 40            # one align* environment holds at most this many lines
PDFLATEX_TIMEOUT = 300          # [s] per pdflatex run

QUANTITIES: dict[str, str] = {
    "transforms": "link transforms {}^0T_k",
    "fk": "tip pose (forward kinematics)",
    "J": "geometric Jacobian",
    "com": "centres of mass of the links",
    "kinetic": "kinetic energy of each link",
    "potential": "potential energy of each link",
    "M": "mass matrix",
    "christoffel": "non-zero Christoffel symbols of M",
    "C": "Coriolis matrix (Christoffel form)",
    "G": "gravity vector",
    "Jdot": "time derivative of the Jacobian",
}


class UnknownQuantityError(GeneratorError, LookupError):
    """A quantity name that :func:`quantity_latex` does not know."""

    def __init__(self, name: str) -> None:
        self.name = name
        valid = ", ".join(f"{k} ({v})" for k, v in QUANTITIES.items())
        super().__init__(f"unknown quantity {name!r}; valid names: {valid}")


# ---------------------------------------------------------------------------------------------
# What the document shows, before printing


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
                    env[eq.symbol] = _num(eq.rhs, env)
                out[name].append({eq.index: _num(eq.rhs, env) for eq in d.entries})
        return out

    def display(self, name: str) -> Display:
        """The single display of a quantity (M, C, G, J, fk, Jdot, christoffel, ...)."""
        shown = self.sections[name]
        if len(shown) != 1:
            raise ValueError(f"{name} has {len(shown)} displays (one per link)")
        return shown[0]


# ---------------------------------------------------------------------------------------------
# The printer


def _index(*ks: int) -> str:
    """Subscript of 1-based indices: 12 when all are single digits, else 1,12."""
    return ("" if all(k < 10 for k in ks) else ",").join(str(k) for k in ks)


class _Printer(LatexPrinter):
    """SymPy's LaTeX printer with short floats and s_i, c_{ij} for sines and cosines of joint
    angles and of their sums."""

    _default_settings = {**LatexPrinter._default_settings, "joint_indices": {}, "digits": FLOAT_DIGITS}

    def _print_Float(self, expr: sp.Float) -> str:
        text = f"{float(expr):.{self._settings['digits']}g}"
        if "e" in text:
            mant, exp = text.split("e")
            return rf"{mant} \cdot 10^{{{int(exp)}}}"
        return text

    def _angle(self, arg: sp.Expr) -> str | None:
        joints = self._settings["joint_indices"]
        terms = sp.Add.make_args(arg)
        if all(t in joints for t in terms) and len(set(terms)) == len(terms):
            return _index(*sorted(joints[t] for t in terms))
        return None

    def _trig(self, letter: str, expr: sp.Expr, exp: str | None) -> str:
        idx = self._angle(expr.args[0])
        if idx is None:
            power = f"^{{{exp}}}" if exp is not None else ""
            return rf"\{type(expr).__name__}{power}\left({self._print(expr.args[0])}\right)"
        out = f"{letter}_{{{idx}}}"
        return f"{out}^{{{exp}}}" if exp is not None else out

    def _print_sin(self, expr: sp.Expr, exp: str | None = None) -> str:
        return self._trig("s", expr, exp)

    def _print_cos(self, expr: sp.Expr, exp: str | None = None) -> str:
        return self._trig("c", expr, exp)


def _visual_length(tex: str) -> int:
    """Rough printed width of a LaTeX math string [characters]."""
    tex = re.sub(r"\\(left|right|bigl|bigr|Bigl|Bigr|quad|,|;|!)", "", tex)
    tex = re.sub(r"\\[A-Za-z]+", "xx", tex)
    return len(re.sub(r"[{}^_ &]", "", tex))


def _pieces(expr: sp.Expr, pr: _Printer, width: int) -> list[str]:
    """The LaTeX of ``expr`` cut at top-level + and - (and inside one long bracketed factor),
    as fragments that concatenate to the whole."""
    whole = pr.doprint(expr)
    if _visual_length(whole) <= width or not (expr.is_Add or expr.is_Mul):
        return [whole]
    if expr.is_Mul:
        coeff, rest = expr.as_coeff_Mul()
        sign = ""
        if coeff < 0:
            sign, expr = "- ", -expr
        factors = sp.Mul.make_args(expr)
        adds = [f for f in factors if f.is_Add]
        if len(adds) != 1:
            return [whole]
        others = sp.Mul(*[f for f in factors if f is not adds[0]])
        head = "" if others == 1 else pr.doprint(others) + " "
        inner = _pieces(adds[0], pr, width)
        inner[0] = f"{sign}{head}\\bigl({inner[0]}"
        inner[-1] = f"{inner[-1]}\\bigr)"
        return inner
    out: list[str] = []
    for k, term in enumerate(pr._as_ordered_terms(expr)):
        neg = term.could_extract_minus_sign()
        sub = _pieces(-term if neg else term, pr, width)
        sub[0] = ("- " if neg else ("" if k == 0 else "+ ")) + sub[0]
        out.extend(sub)
    # Pack fragments into lines of at most ``width``.
    lines: list[str] = []
    for piece in out:
        if lines and _visual_length(lines[-1]) + _visual_length(piece) <= width:
            lines[-1] = f"{lines[-1]} {piece}"
        else:
            lines.append(piece)
    return lines


def _equation_lines(eq: Equation, pr: _Printer, width: int = LINE_WIDTH) -> list[str]:
    """``lhs &= ...`` followed by continuation lines ``&\\quad + ...``."""
    avail = max(30, width - _visual_length(eq.lhs) - 3)
    parts = _pieces(eq.rhs, pr, avail)
    lines = [f"{eq.lhs} &= {parts[0]}"]
    lines += [rf"&\quad {p}" for p in parts[1:]]
    return lines


def _matrix_tex(m: sp.MatrixBase, pr: _Printer) -> str:
    rows = [" & ".join(pr.doprint(m[i, j]) for j in range(m.cols)) for i in range(m.rows)]
    return r"\begin{bmatrix}" + r" \\ ".join(rows) + r"\end{bmatrix}"


def _matrix_fits(m: sp.MatrixBase, pr: _Printer, width: int = LINE_WIDTH) -> bool:
    widths = [max(_visual_length(pr.doprint(m[i, j])) for i in range(m.rows)) for j in range(m.cols)]
    return sum(widths) + 2 * m.cols <= width


def _display_equations(d: Display, pr: _Printer) -> list[list[str]]:
    """The display as equations, each a list of align lines (continuations after the first)."""
    eqs: list[list[str]] = []
    if d.matrix is not None:
        eqs.append([f"{d.matrix[0]} &= {_matrix_tex(d.matrix[1], pr)}"])
    for eq in d.definitions:
        if not _is_abbreviation(eq.rhs, pr):
            eqs.append(_equation_lines(eq, pr))
    if d.matrix is not None:
        return eqs              # the entries are the matrix's
    for eq in d.entries:
        if eq.rhs.is_Symbol and any(e.symbol == eq.rhs for e in d.definitions):
            continue            # the definition line is the entry
        eqs.append(_equation_lines(eq, pr))
    return eqs


def _is_abbreviation(e: sp.Expr, pr: _Printer) -> bool:
    """sin q_i and cos q_i: named s_i, c_i in the notation section, not defined line by line."""
    return isinstance(e, (sp.sin, sp.cos)) and e.args[0] in pr._settings["joint_indices"]


def render_align(eqs: Sequence[list[str]]) -> str:
    """Equations as align* environments of at most LINES_PER_ALIGN lines each."""
    lines = [line for e in eqs for line in e]
    out = []
    for k in range(0, len(lines), LINES_PER_ALIGN):
        out.append("\\begin{align*}\n" + " \\\\\n".join(lines[k:k + LINES_PER_ALIGN]) + "\n\\end{align*}")
    return "\n".join(out)


def render_flow(eqs: Sequence[list[str]]) -> str:
    """The many short assignments of a program as flowing text (one after the other, as a
    listing reads), and the long ones (and matrices) as displayed, aligned equations."""
    out: list[str] = []
    run: list[str] = []
    display: list[list[str]] = []

    def flush_run() -> None:
        if run:
            out.append("\\begin{flowmath}" + ",\\hspace{1.2em plus 1em}\n".join(run) + "\\end{flowmath}")
            run.clear()

    def flush_display() -> None:
        if display:
            out.append(render_align(display))
            display.clear()

    for eq in eqs:
        if len(eq) == 1 and "bmatrix" not in eq[0] and _visual_length(eq[0]) <= 0.9 * LINE_WIDTH:
            flush_display()
            run.append("$" + eq[0].replace("&=", "=", 1) + "$")
        else:
            flush_run()
            display.append(eq)
    flush_run()
    flush_display()
    return "\n".join(out)


def render_aligned(eqs: Sequence[list[str]]) -> str:
    """Equations as one aligned block (math mode, e.g. for IPython.display.Math)."""
    return "\\begin{aligned}\n" + " \\\\\n".join(line for e in eqs for line in e) + "\n\\end{aligned}"


# ---------------------------------------------------------------------------------------------
# Canonical trigonometric form: Fourier polynomials in the joint angles


_CPLX = tuple[Fraction, Fraction]


def _joint_factor(a: int, b: int) -> dict[int, _CPLX]:
    """cos^a sin^b as a polynomial in e^{i theta}: {power: complex coefficient}."""
    poly: dict[int, _CPLX] = {0: (Fraction(1), Fraction(0))}
    half = Fraction(1, 2)
    factors = [{1: (half, Fraction(0)), -1: (half, Fraction(0))}] * a \
        + [{1: (Fraction(0), -half), -1: (Fraction(0), half)}] * b
    for f in factors:
        new: dict[int, _CPLX] = {}
        for k1, (r1, i1) in poly.items():
            for k2, (r2, i2) in f.items():
                r, i = new.get(k1 + k2, (Fraction(0), Fraction(0)))
                new[k1 + k2] = (r + r1 * r2 - i1 * i2, i + r1 * i2 + i1 * r2)
        poly = new
    return poly


def _monomial_fourier(powers: tuple[tuple[int, int], ...]) -> dict[tuple[str, tuple[int, ...]], Fraction]:
    """prod_j c_j^a_j s_j^b_j as {("c" | "s", k): coefficient} of cos(k.q), sin(k.q)."""
    poly: dict[tuple[int, ...], _CPLX] = {(): (Fraction(1), Fraction(0))}
    for a, b in powers:
        f = _joint_factor(a, b)
        new: dict[tuple[int, ...], _CPLX] = {}
        for k1, (r1, i1) in poly.items():
            for k2, (r2, i2) in f.items():
                new[k1 + (k2,)] = (r1 * r2 - i1 * i2, r1 * i2 + i1 * r2)
        poly = new
    out: dict[tuple[str, tuple[int, ...]], Fraction] = {}
    zero = (Fraction(0), Fraction(0))
    for k, (zr, zi) in poly.items():
        first = next((x for x in k if x != 0), 0)
        if first < 0:
            continue
        if first == 0:
            if zr:
                out[("c", k)] = zr
            continue
        wr, wi = poly.get(tuple(-x for x in k), zero)
        if zr + wr:
            out[("c", k)] = zr + wr
        if wi - zi:
            out[("s", k)] = wi - zi
    return out


def _fourier(expr: sp.Expr, sc: dict[sp.Symbol, tuple[str, int]], n: int,
             cache: dict) -> dict[tuple[str, tuple[int, ...]], sp.Expr]:
    """A polynomial in the s_i, c_i symbols as {(kind, k): coefficient} (exact, canonical)."""
    acc: dict[tuple[str, tuple[int, ...]], list[sp.Expr]] = {}
    for term in sp.Add.make_args(sp.expand(expr)):
        if term == 0:
            continue
        powers = [[0, 0] for _ in range(n)]
        rest = []
        for f in sp.Mul.make_args(term):
            base, e = f.as_base_exp()
            if base in sc and e.is_Integer and e > 0:
                kind, j = sc[base]
                powers[j][0 if kind == "c" else 1] += int(e)
            else:
                rest.append(f)
        key = tuple(tuple(p) for p in powers)
        if key not in cache:
            cache[key] = _monomial_fourier(key)
        coeff = sp.Mul(*rest)
        for fk, v in cache[key].items():
            acc.setdefault(fk, []).append(sp.Rational(v.numerator, v.denominator) * coeff)
    out = {}
    for fk, terms in acc.items():
        c = sp.expand(sp.Add(*terms))
        if c != 0:
            out[fk] = c
    return out


def _chop(f: dict, scale: float) -> dict:
    """Drop float terms below CHOP * scale (rounding noise of the numeric expansion)."""
    out = {}
    for key, c in f.items():
        kept = [t for t in sp.Add.make_args(c)
                if not (t.as_coeff_Mul()[0].is_Float and abs(float(t.as_coeff_Mul()[0])) < CHOP * scale)]
        c2 = _clean_floats(sp.Add(*kept))
        if c2 != 0:
            out[key] = c2
    return out


def _float_scale(fs: Iterable[dict]) -> float:
    scale = 0.0
    for f in fs:
        for c in f.values():
            for t in sp.Add.make_args(c):
                k = t.as_coeff_Mul()[0]
                if k.is_Number:
                    scale = max(scale, abs(float(k)))
    return scale or 1.0


def _clean_floats(e: sp.Expr) -> sp.Expr:
    """Floats with integer values (1.0, -2.0) become integers; exact for printing."""
    reps = {f: sp.Integer(int(f)) for f in e.atoms(sp.Float) if float(f) == int(f)}
    return e.xreplace(reps) if reps else e


def _factor(e: sp.Expr) -> sp.Expr:
    """Factor exactly; sums that do not factor (and floats) get their common factors pulled out."""
    if not e.atoms(sp.Float):
        f = sp.factor(e)
        if not f.is_Add:
            return f
    return sp.factor_terms(e)


def _arrange(f: dict, q: Sequence[sp.Symbol], masses: Sequence[sp.Symbol]) -> sp.Expr:
    """A Fourier polynomial as an expression: collected by masses, then by trigonometric
    terms, each coefficient factored."""
    groups: dict[sp.Expr, dict[sp.Expr, list[sp.Expr]]] = {}
    mset = set(masses)
    for (kind, k), c in f.items():
        angle = sp.Add(*[kj * qj for kj, qj in zip(k, q)])
        trig = sp.Integer(1) if not any(k) else (sp.cos(angle) if kind == "c" else sp.sin(angle))
        for t in sp.Add.make_args(c):
            ms = [m for m in sp.Mul.make_args(t) if m in mset]
            m = ms[0] if len(ms) == 1 else sp.Integer(1)
            groups.setdefault(m, {}).setdefault(trig, []).append(t / m)
    out = []
    for m, by_trig in groups.items():
        inner = sp.Add(*[_times(_factor(sp.Add(*ts)), trig) for trig, ts in by_trig.items()])
        out.append(m * inner)
    return sp.Add(*out)


def _times(coeff: sp.Expr, trig: sp.Expr) -> sp.Expr:
    """coeff * trig with a leading minus pulled out of an all-negative sum: -(a + b) c_1."""
    c, rest = coeff.as_coeff_Mul()
    if rest.is_Add and all(t.could_extract_minus_sign() for t in rest.args):
        c, rest = -c, -rest
    return sp.Mul(c, rest, trig)


# ---------------------------------------------------------------------------------------------
# Programs: names, forward-mode differentiation, numeric evaluation


def _names(kin: Kinematics, dyn: Dynamics) -> dict[sp.Symbol, str]:
    """Readable LaTeX names of every program symbol (named quantities first, x_k for the rest)."""
    names: dict[sp.Symbol, str] = {}
    program = set(s for s, _ in dyn.program.assignments)
    for i, (q, qd) in enumerate(zip(kin.q, kin.qd)):
        names[q] = f"q_{{{i + 1}}}"
        names[qd] = rf"\dot{{q}}_{{{i + 1}}}"
    for s in program:
        m = re.fullmatch(r"([sc])(\d+)", s.name)
        if m:
            names[s] = f"{m.group(1)}_{{{m.group(2)}}}"

    def add(entries: Iterable[sp.Expr], fmt: Callable[[int], str]) -> None:
        for k, e in enumerate(entries):
            if e in program and e not in names:
                names[e] = fmt(k)

    xyz = "xyz"
    n = kin.n
    for k in range(n):
        add(kin.R[k], lambda e, k=k: f"R^{{({k + 1})}}_{{{e // 3 + 1}{e % 3 + 1}}}")
        add(kin.p[k], lambda e, k=k: f"p^{{({k + 1})}}_{{{xyz[e]}}}")
    add(kin.fk[:3, :3], lambda e: f"R^{{(t)}}_{{{e // 3 + 1}{e % 3 + 1}}}")
    add(kin.fk[:3, 3], lambda e: f"p^{{(t)}}_{{{xyz[e]}}}")
    for i in range(n):
        add(kin.axes[i], lambda e, i=i: f"z^{{({i + 1})}}_{{{xyz[e]}}}")
        add(kin.points[i], lambda e, i=i: f"o^{{({i + 1})}}_{{{xyz[e]}}}")
        add(kin.S[i], lambda e, i=i: f"S^{{({i + 1})}}_{{{e + 1}}}")
    for k in range(n):
        add(kin.V[k], lambda e, k=k: f"V^{{({k + 1})}}_{{{e + 1}}}")
        add(kin.Sdot[k], lambda e, k=k: rf"\dot{{S}}^{{({k + 1})}}_{{{e + 1}}}")
    add(kin.J, lambda e: f"J_{{{_index(e // n + 1, e % n + 1)}}}")
    add(kin.Jdot, lambda e: rf"\dot{{J}}_{{{_index(e // n + 1, e % n + 1)}}}")
    for k in range(n):
        add(dyn.com[k], lambda e, k=k: f"r^{{({k + 1})}}_{{{xyz[e]}}}")
        add([dyn.kinetic[k]], lambda e, k=k: f"T_{{{k + 1}}}")
        add([dyn.potential[k]], lambda e, k=k: f"U_{{{k + 1}}}")
    add(dyn.M, lambda e: f"M_{{{_index(e // n + 1, e % n + 1)}}}")
    add(dyn.C, lambda e: f"C_{{{_index(e // n + 1, e % n + 1)}}}")
    add(dyn.G, lambda e: f"G_{{{e + 1}}}")
    return names      # the program's other symbols are named x_1, x_2, ... when first shown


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


def _num(expr: sp.Expr, env: dict[sp.Symbol, Any]) -> Any:
    """Evaluate an expression of the derivation's node types (numbers, +, *, powers, sin, cos)."""
    if expr.is_Symbol:
        return env[expr]
    if expr.is_Number:
        return float(expr)
    args = [_num(a, env) for a in expr.args]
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


def _evaluate_program(assignments: Iterable[tuple[sp.Symbol, sp.Expr]], env: dict) -> dict:
    env = dict(env)
    for s, e in assignments:
        env[s] = _num(e, env)
    return env


# ---------------------------------------------------------------------------------------------
# Building the displays


@dataclass(frozen=True)
class _Context:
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
        return _fourier(e, self.sc, self.n, self.cache)

    def tidy_all(self, exprs: Sequence[sp.Expr]) -> list[sp.Expr]:
        """Closed-form, tidy expressions of polynomials in s_i, c_i."""
        fs = [self.fourier(e) for e in exprs]
        if not self.symbolic:
            scale = _float_scale(fs)
            fs = [_chop(f, scale) for f in fs]
        return [_arrange(f, self.q, self.masses) for f in fs]

    def is_zero(self, e: sp.Expr) -> bool:
        f = self.fourier(e)
        if not self.symbolic:
            f = _chop(f, max(1.0, _float_scale([f])))
        return not f


def _make_context(chain: Chain, symbolic: bool, closed: bool | None = None) -> _Context:
    kin = kinematics(chain, symbolic=symbolic)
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
    return _Context(chain, kin, dyn, symbolic, closed, _names(kin, dyn), sc, masses, values, expanded)


_Entry = tuple[str, sp.Expr, tuple[int, ...]]


def _program_display(ctx: _Context, shown: set, name: str, title: str, entries: Sequence[_Entry],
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


def _closed_display(ctx: _Context, name: str, title: str, entries: Sequence[_Entry],
                    matrix: tuple[str, tuple[int, int]] | None = None, note: str = "",
                    skip_zero: bool = True) -> Display:
    """Entries with the program substituted back, in canonical form; with ``matrix`` (lhs,
    shape), shown as one matrix when it fits the line, else entry by entry."""
    tidy = ctx.tidy_all([ctx.expand(e) for _, e, _ in entries])
    ents = [Equation(lhs, t, None, idx) for (lhs, _, idx), t in zip(entries, tidy)]
    if matrix is not None:
        m = sp.ImmutableMatrix(*matrix[1], [e.rhs for e in ents])
        if _matrix_fits(m, _printer(ctx)):
            return Display(name, title, (), tuple(ents), (matrix[0], m), note=note)
    kept = tuple(e for e in ents if not (skip_zero and e.rhs == 0))
    return Display(name, title, (), kept, None, note=note)


def _display(ctx: _Context, shown: set, name: str, title: str, entries: Sequence[_Entry],
             shape: tuple[int, int] | None = None, lhs: str = "", note: str = "",
             skip_zero: bool = True) -> Display:
    """A quantity in the context's form; with ``shape``, shown as the matrix ``lhs`` (program
    form: a matrix of named entries, with the definitions of the names)."""
    if ctx.closed:
        return _closed_display(ctx, name, title, entries, (lhs, shape) if shape else None, note,
                               skip_zero)
    matrix = (lhs, sp.Matrix(*shape, [e for _, e, _ in entries])) if shape else None
    return _program_display(ctx, shown, name, title, entries, matrix, note, skip_zero)


def _matrix_entries(m: sp.MatrixBase, letter: str, upper: bool = False) -> list[_Entry]:
    out = []
    for i in range(m.rows):
        for j in range(m.cols):
            if upper and j < i:
                continue
            sub = _index(i + 1, j + 1) if m.cols > 1 else str(i + 1)
            out.append((f"{letter}_{{{sub}}}", m[i, j], (i, j) if m.cols > 1 else (i,)))
    return out


def _transforms(ctx: _Context, shown: set) -> list[Display]:
    out = []
    for k in range(ctx.n):
        R, p = ctx.kin.R[k], ctx.kin.p[k]
        T = sp.Matrix.vstack(sp.Matrix.hstack(sp.Matrix(R), sp.Matrix(p)), sp.Matrix([[0, 0, 0, 1]]))
        entries = [(f"T^{{({k + 1})}}_{{{i + 1}{j + 1}}}", T[i, j], (i, j)) for i in range(4) for j in range(4)]
        note = (f"${{}}^{{0}}T_{{{k + 1}}} = {{}}^{{0}}T_{{{k}}}\\,{_local_transform_tex(ctx.chain, ctx.symbolic, k)}$"
                if k else f"${{}}^{{0}}T_{{1}} = {_local_transform_tex(ctx.chain, ctx.symbolic, 0)}$")
        out.append(_display(ctx, shown, "transforms", f"Link {k + 1}", entries, (4, 4),
                            f"{{}}^{{0}}T_{{{k + 1}}}", note + ".", skip_zero=False))
    return out


def _fk(ctx: _Context, shown: set) -> list[Display]:
    fk = ctx.kin.fk
    entries = [(f"T^{{(t)}}_{{{i + 1}{j + 1}}}", fk[i, j], (i, j)) for i in range(4) for j in range(4)]
    tool = _steps_tex(ctx.chain.tool, ctx.symbolic) or "I"
    note = f"Tip frame: ${{}}^{{0}}T_{{t}} = {{}}^{{0}}T_{{{ctx.n}}}\\,{tool}$."
    return [_display(ctx, shown, "fk", "Tip pose", entries, (4, 4), "{}^{0}T_{t}", note, skip_zero=False)]


def _jacobian(ctx: _Context, shown: set, which: str) -> list[Display]:
    m = ctx.kin.J if which == "J" else ctx.kin.Jdot
    letter = "J" if which == "J" else r"\dot{J}"
    entries = _matrix_entries(m, letter)
    title = "Geometric Jacobian" if which == "J" else "Time derivative of the Jacobian"
    return [_display(ctx, shown, which, title, entries, (6, ctx.n), letter)]


def _link_quantity(ctx: _Context, shown: set, which: str) -> list[Display]:
    """Per link: centre of mass (com), kinetic or potential energy, or all three (energies)."""
    out = []
    for k in range(ctx.n):
        entries: list[_Entry] = []
        if which in ("com", "energies"):
            entries += [(f"r^{{({k + 1})}}_{{{ax}}}", ctx.dyn.com[k][a], (k, a)) for a, ax in enumerate("xyz")]
        if which in ("kinetic", "energies"):
            entries.append((f"T_{{{k + 1}}}", ctx.dyn.kinetic[k], (k,)))
        if which in ("potential", "energies"):
            entries.append((f"U_{{{k + 1}}}", ctx.dyn.potential[k], (k,)))
        out.append(_display(ctx, shown, which, f"Link {k + 1}", entries, skip_zero=False))
    return out


def _single(ctx: _Context, shown: set, which: str) -> list[Display]:
    dyn = ctx.dyn
    if which == "M":
        return [_display(ctx, shown, "M", "Mass matrix", _matrix_entries(dyn.M, "M", upper=True))]
    if which == "C":
        return [_display(ctx, shown, "C", "Coriolis matrix", _matrix_entries(dyn.C, "C"))]
    return [_display(ctx, shown, "G", "Gravity vector", _matrix_entries(dyn.G, "G"), skip_zero=False)]


def _christoffel_closed(ctx: _Context) -> tuple[Display, dict]:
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
    ents = tuple(Equation(rf"\Gamma_{{{_index(k + 1, j + 1, i + 1)}}}", t, None, (k, j, i))
                 for (k, j, i), t in zip(keys, tidy) if t != 0)
    note = (r"$\Gamma_{kji} = \tfrac12\bigl(\partial M_{kj}/\partial q_i + \partial M_{ki}/\partial q_j"
            r" - \partial M_{ij}/\partial q_k\bigr)$, from the closed form of $M$; "
            r"$\Gamma_{kji} = \Gamma_{kij}$, so each is shown once ($j \le i$); all others are zero.")
    return Display("christoffel", "Christoffel symbols", (), ents, note=note), gamma


def _christoffel_program(ctx: _Context) -> tuple[Display, dict]:
    n, dyn = ctx.n, ctx.dyn
    new, D = _derivatives(ctx, "M")
    names = ctx.names
    sub = dyn.program.used_by(list(dyn.M))
    ctx.name_anonymous(s for s, _ in sub.assignments)
    for (x, l), d in D.items():
        if d.is_Symbol and d not in names:
            names[d] = rf"\partial_{{{l + 1}}} {names[x]}"
    # Derivatives of M that vanish at random configurations are identically zero (with
    # probability one); all dM/dq_1 are, for instance, since M does not depend on q_1.
    env = _random_env(ctx, 4, 1)
    env = _evaluate_program(sub.assignments, env)
    env = _evaluate_program(new, env)
    scale = max(1.0, max(float(np.max(np.abs(_num(sp.sympify(e), env)))) for e in dyn.M))
    zero_dm = 0

    def dm(a: int, b: int, l: int) -> sp.Expr:
        e = dyn.M[a, b]
        d = D.get((e, l), sp.Integer(0)) if e.is_Symbol else sp.Integer(0)
        if d != 0 and float(np.max(np.abs(_num(d, env)))) <= ZERO_TOL * scale:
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
                if e == 0 or float(np.max(np.abs(_num(e, env)))) <= ZERO_TOL * scale:
                    zero += 1
                    continue
                gamma[(k, j, i)] = gamma[(k, i, j)] = e
                ents.append(Equation(rf"\Gamma_{{{_index(k + 1, j + 1, i + 1)}}}", e, None, (k, j, i)))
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
    note += (rf"Of the {n * n * (n + 1) // 2} derivatives $\partial_l M_{{ij}}$ ($i \le j$), {zero_dm} vanish"
             rf" (zero at four random configurations, $|\cdot| < 10^{{{tol}}} \max|M|$; among them all"
             r" $\partial_l M_{ij}$ with $l \le \min(i, j)$) and are set to zero. "
             rf"Of the {total} symbols $\Gamma_{{kji}}$ with $j \le i$, {zero} are then zero; the other"
             rf" {len(ents)} are shown ($\Gamma_{{kji}} = \Gamma_{{kij}}$).")
    return Display("christoffel", "Christoffel symbols", defs if printed else (), tuple(ents),
                   hidden=() if printed else defs, note=note), gamma


def _derivatives(ctx: _Context, which: str) -> tuple[list, dict]:
    """Forward-mode derivatives by q of the program of M (or of the potential energies),
    computed once per context."""
    key = ("derivatives", which)
    if key not in ctx.cache:
        outputs = list(ctx.dyn.M) if which == "M" else list(ctx.dyn.potential)
        sub = ctx.dyn.program.used_by([sp.sympify(e) for e in outputs])
        trig_back = {(sp.sin if kind == "s" else sp.cos)(ctx.q[j]): s for s, (kind, j) in ctx.sc.items()}
        ctx.cache[key] = _differentiate(sub.assignments, ctx.q, trig_back)
    return ctx.cache[key]


def _random_env(ctx: _Context, count: int, seed: int) -> dict[sp.Symbol, Any]:
    rng = np.random.default_rng(seed)
    env: dict[sp.Symbol, Any] = {}
    for q, qd in zip(ctx.kin.q, ctx.kin.qd):
        env[q] = rng.uniform(-np.pi, np.pi, count)
        env[qd] = rng.uniform(-1.0, 1.0, count)
    for s, v in ctx.values.items():
        env[s] = np.full(count, v)
    return env


def _quantity(ctx: _Context, shown: set, name: str) -> list[Display]:
    if name == "transforms":
        return _transforms(ctx, shown)
    if name == "fk":
        return _fk(ctx, shown)
    if name in ("J", "Jdot"):
        return _jacobian(ctx, shown, name)
    if name in ("com", "kinetic", "potential", "energies"):
        return _link_quantity(ctx, shown, name)
    if name == "christoffel":
        if ctx.closed:
            return [_christoffel_closed(ctx)[0]]
        return _single(ctx, shown, "M") + [_christoffel_program(ctx)[0]]
    if name in ("M", "C", "G"):
        return _single(ctx, shown, name)
    raise UnknownQuantityError(name)


# ---------------------------------------------------------------------------------------------
# Checks and the textbook form


def _checks(ctx: _Context, gamma: dict) -> list[Check]:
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
    env = _random_env(ctx, 8, 2)
    outs = list(dyn.M) + list(dyn.C) + list(dyn.G) + list(dyn.kinetic) + list(dyn.potential)
    sub = dyn.program.used_by([sp.sympify(e) for e in outs])
    env = _evaluate_program(sub.assignments, env)
    newM, DM = _derivatives(ctx, "M")
    newU, DU = _derivatives(ctx, "U")
    env = _evaluate_program(newM + newU, env)

    def val(e: sp.Expr) -> np.ndarray:
        return np.broadcast_to(np.asarray(_num(sp.sympify(e), env), dtype=float), (8,))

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
        out.append(Check(s, rf"max.\ relative deviation ${_printer(ctx)._print_Float(sp.Float(max(e, 0.0)))}$"
                            r" at 8 random states", passed))
    return out


def _planar_textbook(ctx: _Context) -> bool:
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


def _textbook(ctx: _Context, sections: dict[str, tuple[Display, ...]]) -> tuple[tuple[Display, ...], dict]:
    """M, C, G of a planar arm in l_i (link lengths), lc_i (joint i to the centre of mass of
    link i) and I_i (inertia about the centre of mass, normal to the plane): the displayed
    closed form with a_i = l_i, c_{ix} = lc_i - l_i, I_{izz} = I_i substituted."""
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
    return tuple(out), {"subs": subs, "names": names}


def _to_sc(ctx: _Context, e: sp.Expr) -> sp.Expr:
    """sin/cos of sums of joint angles back into polynomials of the s_i, c_i symbols."""
    s = {j: sym for sym, (k, j) in ctx.sc.items() if k == "s"}
    c = {j: sym for sym, (k, j) in ctx.sc.items() if k == "c"}
    reps = {}
    for f in e.atoms(sp.sin, sp.cos):
        reps[f] = sp.expand_trig(f).xreplace(
            {**{sp.sin(ctx.q[j]): s[j] for j in s}, **{sp.cos(ctx.q[j]): c[j] for j in c}})
    return sp.expand(e.xreplace(reps))


# ---------------------------------------------------------------------------------------------
# Description tables


def _printer(ctx: _Context) -> _Printer:
    names = dict(ctx.names)
    joints = {q: i + 1 for i, q in enumerate(ctx.kin.q)}
    return _Printer({"symbol_names": names, "joint_indices": joints, "long_frac_ratio": 2})


def _num_tex(x: float, digits: int = FLOAT_DIGITS) -> str:
    return _Printer({"digits": digits})._print_Float(sp.Float(x))


def _angle_tex(x: float) -> str:
    k = quarter_turns(x)
    if k is None:
        return _num_tex(x)
    return {0: "0", 1: r"\pi/2", -1: r"-\pi/2", 2: r"\pi", -2: r"-\pi"}.get(k, rf"{k}\pi/2")


def _step_value(s: Step, symbolic: bool) -> str:
    if s.kind[0] == "r":
        return _angle_tex(s.value)
    if symbolic and s.symbol and s.value != 0.0:
        return sp.latex(sp.Symbol(s.symbol))
    return _num_tex(s.value)


def _steps_tex(steps: Sequence[Step], symbolic: bool) -> str:
    kinds = {"t": "T", "r": "R"}
    return r"\,".join(f"{kinds[s.kind[0]]}_{s.kind[1]}({_step_value(s, symbolic)})" for s in steps)


def _local_transform_tex(chain: Chain, symbolic: bool, k: int) -> str:
    j = chain.joints[k]
    q = f"q_{{{k + 1}}}"
    ax = tuple(j.axis)
    named = {(1.0, 0.0, 0.0): "x", (0.0, 1.0, 0.0): "y", (0.0, 0.0, 1.0): "z"}.get(ax)
    if named:
        motion = f"{'R' if j.kind == 'revolute' else 'T'}_{named}({q})"
    else:
        axis = ", ".join(_num_tex(a) for a in ax)
        motion = f"{'R' if j.kind == 'revolute' else 'T'}_{{[{axis}]}}({q})"
    parts = [p for p in (_steps_tex(j.origin, symbolic), motion, _steps_tex(j.post, symbolic)) if p]
    return r"\,".join(parts)


def _dh_table(ch: Chain, symbolic: bool) -> dict | None:
    """The DH rows of a DH chain, read back from its steps; None if they are not DH-shaped."""
    modified = ch.kind == "dh-modified"
    rows = []
    base: list[Step] = []
    for i, j in enumerate(ch.joints):
        rev = j.kind == "revolute"
        pre = (["rx", "tx"] if modified else []) + (["rz"] if rev else ["rz", "tz"])
        post = ([] if modified else ["tx", "rx"])
        post = (["tz"] + post) if rev else post
        origin = list(j.origin)
        dh: list[Step] = []
        limit = len(pre)
        while origin and limit > 0:
            kinds = pre[:limit]
            if origin[-1].kind not in kinds:
                break
            limit = len(kinds) - 1 - kinds[::-1].index(origin[-1].kind)
            dh.insert(0, origin.pop())
        if origin and i > 0:
            return None
        base = origin if i == 0 else base
        steps = dh + list(j.post)
        it = iter(post)
        if not all(any(s.kind == p for p in it) for s in j.post):
            return None
        val = {"a": "0", "alpha": "0", "d": "0", "theta": "0"}
        for s in steps:
            key = {"tx": "a", "rx": "alpha", "tz": "d", "rz": "theta"}[s.kind]
            val[key] = _step_value(s, symbolic)
        q = f"q_{{{i + 1}}}"
        if rev:
            val["theta"] = q if val["theta"] == "0" else f"{q} + {val['theta']}"
        else:
            val["d"] = q if val["d"] == "0" else f"{q} + {val['d']}"
        order = ("alpha", "a", "theta", "d") if modified else ("theta", "d", "a", "alpha")
        rows.append([str(i + 1), _tex_text(j.name), j.kind] + [f"${val[k]}$" for k in order]
                    + [_limits_tex(j.lower, j.upper)])
    head = ([r"$\alpha_{i-1}$", "$a_{i-1}$", r"$\theta_i$", "$d_i$"] if modified
            else [r"$\theta_i$", "$d_i$", "$a_i$", r"$\alpha_i$"])
    return {"head": ["$i$", "joint", "type"] + head + ["limits"], "rows": rows, "spec": "rlllllll",
            "base": _steps_tex(base, symbolic)}


def _limits_tex(lower: float, upper: float) -> str:
    if math.isinf(lower) and math.isinf(upper):
        return "--"
    return f"$[{_num_tex(lower)}, {_num_tex(upper)}]$"


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:
        return math.atan2(-R[1, 2], R[1, 1]), pitch, 0.0
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _vec_tex(v: Iterable[float], angles: bool = False) -> str:
    f = _angle_tex if angles else _num_tex
    return "$(" + ", ".join(f(float(x)) for x in v) + ")$"


def _joint_table(chain: Chain) -> dict:
    rows = []
    for i, j in enumerate(chain.joints):
        T = steps_matrix(j.origin) @ steps_matrix(j.post)
        link = chain.link_names[i] if i < len(chain.link_names) else ""
        rows.append([str(i + 1), _tex_text(j.name), j.kind, _tex_text(link), _vec_tex(T[:3, 3]),
                     _vec_tex(_rpy(T[:3, :3]), angles=True), _vec_tex(j.axis), _limits_tex(j.lower, j.upper)])
    head = ["$i$", "joint", "type", "child link", "origin xyz [m]", "origin rpy [rad]", "axis", "limits"]
    return {"head": head, "rows": rows, "spec": "rlllllll"}


def _inertial_table(chain: Chain, digits: int = 4) -> dict:
    rows = []
    for k, link in enumerate(chain.links):
        rows.append([str(k + 1)] + [f"${_num_tex(v, digits)}$" for v in (link.mass,) + link.com + link.inertia])
    head = ["link", "$m$ [kg]", "$c_x$ [m]", "$c_y$", "$c_z$", "$I_{xx}$", "$I_{xy}$", "$I_{xz}$", "$I_{yy}$",
            "$I_{yz}$", "$I_{zz}$"]
    return {"head": head, "rows": rows, "spec": "r" + "l" * 10}


def _parameter_table(values: dict[sp.Symbol, float], per_row: int = 4) -> list[str]:
    """Rows of ``symbol & value`` pairs, ``per_row`` pairs a row."""
    cells = [f"${sp.latex(s)}$ & ${_num_tex(v)}$" for s, v in values.items()]
    cells += ["&"] * (-len(cells) % per_row)
    return [" & ".join(cells[k:k + per_row]) for k in range(0, len(cells), per_row)]


def _tex_text(text: str) -> str:
    """Plain text for LaTeX (escapes the special characters)."""
    reps = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
            "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}
    return "".join(reps.get(ch, ch) for ch in text)


# ---------------------------------------------------------------------------------------------
# Public API


DOCUMENT_ORDER = ("transforms", "fk", "J", "energies", "M", "christoffel", "C", "G", "Jdot")


def derivation(chain: Chain, symbolic: bool = False) -> Derivation:
    """Everything :func:`document` shows, as SymPy expressions (tests compare them).

    symbolic: parameters as symbols (a_i, d_i, m_i, c_{ix}, I_{ixx}, g) instead of numbers.
    """
    ctx = _make_context(chain, symbolic)
    if ctx.closed and not _closed_small_enough(ctx):
        ctx = _make_context(chain, symbolic, closed=False)
    shown: set = set()
    sections: dict[str, tuple[Display, ...]] = {}
    gamma: dict = {}
    for name in DOCUMENT_ORDER:
        if name == "christoffel":
            d, gamma = _christoffel_closed(ctx) if ctx.closed else _christoffel_program(ctx)
            shown.update(e.symbol for e in d.definitions + d.hidden)
            sections[name] = (d,)
        else:
            sections[name] = tuple(_quantity(ctx, shown, name))
    textbook: tuple[Display, ...] = ()
    names = dict(ctx.names)
    if _planar_textbook(ctx):
        textbook, extra = _textbook(ctx, sections)
        names.update(extra["names"])
    return Derivation(chain, symbolic, ctx.closed, ctx.dyn, names, sections, textbook,
                      tuple(_checks(ctx, gamma)), dict(ctx.values))


def _closed_small_enough(ctx: _Context) -> bool:
    """The closed form stays readable: no entry of M, C or G has too many terms."""
    for m in (ctx.dyn.M, ctx.dyn.C, ctx.dyn.G):
        for e in m:
            f = ctx.fourier(ctx.expand(e))
            if sum(len(sp.Add.make_args(c)) for c in f.values()) > CLOSED_FORM_MAX_TERMS:
                return False
    return True


def quantity_latex(chain: Chain, quantity: str, symbolic: bool = False) -> str:
    """LaTeX (math mode, an aligned block) of one quantity of ``chain``, with every intermediate
    quantity it needs; for notebooks, e.g. ``IPython.display.Math(quantity_latex(...))``.

    quantity: one of QUANTITIES (M, C, G, J, Jdot, fk, transforms, com, kinetic, potential,
    christoffel). symbolic: parameters as symbols instead of numbers.
    """
    if quantity not in QUANTITIES:
        raise UnknownQuantityError(quantity)
    ctx = _make_context(chain, symbolic)
    if ctx.closed and not _closed_small_enough(ctx):
        ctx = _make_context(chain, symbolic, closed=False)
    displays = _quantity(ctx, set(), quantity)
    pr = _printer(ctx)
    lines: list[list[str]] = []
    for d in displays:
        lines += _display_equations(d, pr)
    return render_aligned(lines)


def document(chain: Chain, symbolic: bool = False) -> str:
    """The whole derivation document (.tex text) of ``chain``."""
    from . import __version__
    der = derivation(chain, symbolic)
    pr = _Printer({"symbol_names": der.names, "long_frac_ratio": 2,
                   "joint_indices": {q: i + 1 for i, q in enumerate(der.dynamics.kinematics.q)}})
    sections = {name: [{"title": d.title, "note": d.note, "body": (render_align if der.closed else render_flow)(_display_equations(d, pr))}
                       for d in displays] for name, displays in der.sections.items()}
    textbook = [{"title": d.title, "body": render_align(_display_equations(d, pr))} for d in der.textbook]
    n = chain.n
    dyn = der.dynamics
    context = {
        "robot": _tex_text(chain.name),
        "version": __version__,
        "kind": chain.kind,
        "n": n,
        "symbolic": symbolic,
        "closed": der.closed,
        "source": _tex_text(chain.source),
        "info": [(_tex_text(k), _tex_text(v)) for k, v in chain.info],
        "joint_names": ", ".join(_tex_text(j) for j in chain.joint_names),
        "base_link": _tex_text(chain.base_link),
        "tip_link": _tex_text(chain.tip_link),
        "dh": _dh_table(chain, symbolic) if chain.kind.startswith("dh") else None,
        "joints": _joint_table(chain),
        "inertials": _inertial_table(chain),
        "parameters": _parameter_table(der.parameter_values),
        "gravity": "(" + ", ".join(pr.doprint(v) for v in dyn.gravity) + ")",
        "tool": _steps_tex(chain.tool, symbolic),
        "sections": sections,
        "textbook": textbook,
        "checks": der.checks,
        "program_size": len(dyn.program),
        "closed_max": CLOSED_FORM_MAX_JOINTS,
        "digits": FLOAT_DIGITS,
    }
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=False, keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined, block_start_string="<%", block_end_string="%>",
        variable_start_string="<<", variable_end_string=">>", comment_start_string="<#",
        comment_end_string="#>", trim_blocks=True, lstrip_blocks=True)
    return env.get_template("derivation.tex.j2").render(**context)


def write_document(robot: str, out: str | Path | None = None, symbolic: bool = False,
                   base: str | None = None, tip: str | None = None,
                   progress: Callable[[str], Any] | None = None) -> tuple[Path, Path | None]:
    """Write derivation.tex (and derivation.pdf where pdflatex is installed) for ``robot``.

    robot: a name in robots/ or a path to a description file. out: the folder that holds
    builds, as for ``generate`` (default generated/ or $ROBOTGEN_GENERATED_DIR); the files go
    to out/<robot name>/. Returns (tex path, pdf path or None when pdflatex is missing).
    Files are written to a temporary name and moved into place; a pdflatex failure raises
    BuildError with the end of its log and leaves no PDF behind.
    """
    from .build import generated_dir
    from .robots import read
    say = progress or (lambda message: None)
    chain = read(robot, base, tip)
    say(f"latex: deriving {chain.name} ({'symbolic' if symbolic else 'numeric'} parameters)")
    text = document(chain, symbolic)
    folder = (Path(out) if out is not None else generated_dir()) / chain.name
    folder.mkdir(parents=True, exist_ok=True)
    tex_path = folder / "derivation.tex"
    pdf_path = folder / "derivation.pdf"
    _atomic_write(tex_path, text)
    say(f"latex: wrote {tex_path} ({len(text) // 1024} KiB)")
    pdflatex = shutil.which("pdflatex")
    if pdflatex is None:
        if pdf_path.exists():
            pdf_path.unlink()       # a PDF of an older derivation would not match the .tex
        say("latex: pdflatex not found; no PDF (install texlive-latex-base)")
        return tex_path, None
    with tempfile.TemporaryDirectory(prefix="robotgen-latex-") as tmp:
        pdf = compile_pdf(text, Path(tmp), pdflatex)
        part = folder / ".derivation.pdf.part"
        shutil.copyfile(pdf, part)
        os.replace(part, pdf_path)
    say(f"latex: wrote {pdf_path}")
    return tex_path, pdf_path


def _atomic_write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def compile_pdf(text: str, workdir: Path, pdflatex: str = "pdflatex") -> Path:
    """Run pdflatex (non-interactive, halting on the first error) on ``text`` in ``workdir``
    until cross references settle; returns the PDF path or raises BuildError with the log."""
    tex = workdir / "derivation.tex"
    tex.write_text(text, encoding="utf-8")
    cmd = [pdflatex, "-interaction=nonstopmode", "-halt-on-error", "-no-shell-escape",
           "-file-line-error", tex.name]
    log_path = workdir / "derivation.log"
    for run in range(3):
        try:
            proc = subprocess.run(cmd, cwd=workdir, stdin=subprocess.DEVNULL, capture_output=True,
                                  timeout=PDFLATEX_TIMEOUT)
        except subprocess.TimeoutExpired:
            raise BuildError(f"pdflatex took longer than {PDFLATEX_TIMEOUT} s on the derivation; "
                             f"no PDF written") from None
        log = log_path.read_text(errors="replace") if log_path.exists() else proc.stdout.decode(errors="replace")
        if proc.returncode != 0 or not (workdir / "derivation.pdf").exists():
            raise BuildError(f"pdflatex failed (exit {proc.returncode}); no PDF written. "
                             f"End of the log:\n{_log_tail(log)}")
        if run >= 1 and "Rerun to get" not in log and "Label(s) may have changed" not in log:
            break
    return workdir / "derivation.pdf"


def _log_tail(log: str, lines: int = 30) -> str:
    rows = log.splitlines()
    first_error = next((k for k, r in enumerate(rows) if r.startswith("!") or ":" in r and " error" in r.lower()), None)
    if first_error is not None:
        return "\n".join(rows[max(0, first_error - 5):first_error + lines])
    return "\n".join(rows[-lines:])

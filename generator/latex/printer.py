"""Printing SymPy expressions as LaTeX: the printer (rounded floats, s_i and c_{12} for sines
and cosines of joint angles and their sums), subscripts, numbers, and the LaTeX names of the
program's symbols. Symbol names in the derivation stay plain; naming them is the printer's job.
"""

from __future__ import annotations

import re
from typing import Callable, Iterable, Sequence

import sympy as sp
from sympy.printing.latex import LatexPrinter

from ..derive import Dynamics, Kinematics


FLOAT_DIGITS = 6                # significant digits of printed numbers


def subscript(*ks: int) -> str:
    """Subscript of 1-based indices: 12 when all are single digits, else 1,12."""
    return ("" if all(k < 10 for k in ks) else ",").join(str(k) for k in ks)


class Printer(LatexPrinter):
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
        if all(t in joints for t in terms):
            return subscript(*sorted(joints[t] for t in terms))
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


def program_names(kin: Kinematics, dyn: Dynamics) -> dict[sp.Symbol, str]:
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
    add(kin.J, lambda e: f"J_{{{subscript(e // n + 1, e % n + 1)}}}")
    add(kin.Jdot, lambda e: rf"\dot{{J}}_{{{subscript(e // n + 1, e % n + 1)}}}")
    for k in range(n):
        add(dyn.com[k], lambda e, k=k: f"r^{{({k + 1})}}_{{{xyz[e]}}}")
        add([dyn.kinetic[k]], lambda e, k=k: f"T_{{{k + 1}}}")
        add([dyn.potential[k]], lambda e, k=k: f"U_{{{k + 1}}}")
    add(dyn.M, lambda e: f"M_{{{subscript(e // n + 1, e % n + 1)}}}")
    add(dyn.C, lambda e: f"C_{{{subscript(e // n + 1, e % n + 1)}}}")
    add(dyn.G, lambda e: f"G_{{{e + 1}}}")
    return names      # the program's other symbols are named x_1, x_2, ... when first shown


def make_printer(names: dict[sp.Symbol, str], q: Sequence[sp.Symbol]) -> Printer:
    """The document's printer: ``names`` for the symbols, s_i and c_{ij} for the joint angles ``q``."""
    joints = {qi: i + 1 for i, qi in enumerate(q)}
    return Printer({"symbol_names": dict(names), "joint_indices": joints, "long_frac_ratio": 2})


def num_tex(x: float, digits: int = FLOAT_DIGITS) -> str:
    """A number as LaTeX, rounded to ``digits`` significant digits."""
    return Printer({"digits": digits})._print_Float(sp.Float(x))

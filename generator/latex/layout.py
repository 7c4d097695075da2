"""Laying printed equations out on the page: line breaking at top-level + and -, matrices,
align* environments, flowing text for the short assignments of a program."""

from __future__ import annotations

import re
from typing import Sequence

import sympy as sp

from .displays import Display, Equation
from .printer import Printer


LINE_WIDTH = 78                 # rough width budget of one display line [characters]
LINES_PER_ALIGN = 40            # one align* environment holds at most this many lines


def _visual_length(tex: str) -> int:
    """Rough printed width of a LaTeX math string [characters]."""
    tex = re.sub(r"\\(left|right|bigl|bigr|Bigl|Bigr|quad|,|;|!)", "", tex)
    tex = re.sub(r"\\[A-Za-z]+", "xx", tex)
    return len(re.sub(r"[{}^_ &]", "", tex))


def _pieces(expr: sp.Expr, pr: Printer, width: int) -> list[str]:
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


def _equation_lines(eq: Equation, pr: Printer, width: int = LINE_WIDTH) -> list[str]:
    """``lhs &= ...`` followed by continuation lines ``&\\quad + ...``."""
    avail = max(30, width - _visual_length(eq.lhs) - 3)
    parts = _pieces(eq.rhs, pr, avail)
    lines = [f"{eq.lhs} &= {parts[0]}"]
    lines += [rf"&\quad {p}" for p in parts[1:]]
    return lines


def _matrix_tex(m: sp.MatrixBase, pr: Printer) -> str:
    rows = [" & ".join(pr.doprint(m[i, j]) for j in range(m.cols)) for i in range(m.rows)]
    return r"\begin{bmatrix}" + r" \\ ".join(rows) + r"\end{bmatrix}"


def matrix_fits(m: sp.MatrixBase, pr: Printer, width: int = LINE_WIDTH) -> bool:
    """The matrix, printed, fits one line of ``width`` [characters]."""
    widths = [max(_visual_length(pr.doprint(m[i, j])) for i in range(m.rows)) for j in range(m.cols)]
    return sum(widths) + 2 * m.cols <= width


def display_equations(d: Display, pr: Printer) -> list[list[str]]:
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


def _is_abbreviation(e: sp.Expr, pr: Printer) -> bool:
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

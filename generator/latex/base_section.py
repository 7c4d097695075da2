"""The base (identifiable) parameters as regrouped expressions, for the document's optional section.

The base parameters are base_parameters.py's (numerical QR at random states, rank tolerance
RANK_TOL); the coefficients of the regrouped parameters are symbolic for a DH chain, polynomials
in its DH lengths (URDF: the translations x_i, y_i, z_i of the joint origins) recovered by
regrouping.py, e.g. ``I_{1yy}^R = I_{1yy} - a_{2}^{2} m_{2} + I_{2yy} + (d_{3}^{2} - a_{2}^{2})
m_{3} - 2 d_{3} h_{3y} + ...`` (PUMA 560); a coefficient that is no such polynomial stays a
number. Standard parameters are those of
parameters.py: mass m_i, first moment h_i = m_i c_i and inertia I_i about the ORIGIN of link
frame i (not the centre of mass), armature and friction of joint i. Costs one derivation with
symbolic lengths and standard parameters, 1 s for planar2, about 15 s for PUMA 560 and 30 s
for a 7-joint arm.
"""

from __future__ import annotations

from typing import Sequence

import sympy as sp

from ..description import Chain
from .printer import FLOAT_DIGITS

TERMS_PER_LINE = 5


def parameter_tex(name: str) -> str:
    """LaTeX of a standard parameter name of parameters.py (``Izz_2`` -> ``I_{2zz}``)."""
    base, _, index = name.partition("_")
    i = index
    if base == "m":
        return f"m_{{{i}}}"
    if base in ("mx", "my", "mz"):
        return f"h_{{{i}{base[1]}}}"
    if base.startswith("I") and len(base) == 3:
        return f"I_{{{i}{base[1:].lower()}}}"
    return {"Ia": f"I_{{a{i}}}", "fv": f"f_{{v{i}}}", "fc": f"f_{{c{i}}}"}[base]


def _number(c: float) -> str:
    text = f"{c:.{FLOAT_DIGITS}g}"
    if "e" in text:
        mant, exp = text.split("e")
        return rf"{mant} \cdot 10^{{{int(exp)}}}"
    return text


def _coefficient_tex(c: sp.Expr) -> tuple[str, str]:
    """(sign, LaTeX of the magnitude) of a regrouping coefficient; "" for a magnitude of 1."""
    c = sp.sympify(c)
    sign = "+"
    terms = sp.Add.make_args(c)
    if all(t.could_extract_minus_sign() for t in terms):      # a sum only when all terms are
        sign, c = "-", -c
    if c == 1:
        return sign, ""
    if c.is_Float:
        return sign, _number(float(c))
    text = sp.latex(c, full_prec=False)
    return sign, (rf"\left({text}\right)" if c.is_Add else text)


def expression_tex(terms: Sequence[tuple[int, sp.Expr]], names: Sequence[str]) -> str:
    r"""The regrouped expression of one base parameter (kept parameter first) from its terms
    (column of the standard parameter, coefficient); parameters with the same coefficient are
    collected as in the literature, e.g. ``h_{2x} + a_{2} \left(m_{2} + m_{3}\right)``; broken
    every TERMS_PER_LINE terms for align*."""
    groups: dict[sp.Expr, list[int]] = {}
    for j, c in terms[1:]:
        groups.setdefault(sp.sympify(c), []).append(j)
    parts = [parameter_tex(names[terms[0][0]])]
    for c, cols in groups.items():
        sign, mag = _coefficient_tex(c)
        params = [parameter_tex(names[j]) for j in cols]
        if not mag:
            parts += [f"{sign} {p}" for p in params]
            continue
        body = params[0] if len(params) == 1 else rf"\left({' + '.join(params)}\right)"
        parts.append(f"{sign} {mag}\\, {body}")
    lines = [" ".join(parts[i:i + TERMS_PER_LINE]) for i in range(0, len(parts), TERMS_PER_LINE)]
    return " \\\\\n  &\\quad ".join(lines)


def length_tex(symbol: sp.Symbol) -> str:
    """LaTeX of a DH length symbol of the derivation (``a_2`` -> ``a_{2}``)."""
    return sp.latex(symbol)


def base_parameter_section(chain: Chain, friction: bool = True) -> dict:
    """Template context of the section: count, tolerance, samples, the method, the DH lengths
    (``lengths``: LaTeX ``a_{2} = 0.4318``) and one equation per base parameter (``lhs``,
    ``rhs`` LaTeX; ``value`` the description's value)."""
    from .regrouping import symbolic_regrouping
    reg = symbolic_regrouping(chain, friction=friction)
    base = reg.base
    rows = []
    tiny = 1e-12 * float(abs(base.values).max(initial=0.0))      # rounding noise of K pi
    for name, terms, value in zip(base.names, reg.terms, base.values):
        value = 0.0 if abs(value) <= tiny else value
        lhs = parameter_tex(name.rstrip("R")) + ("^{R}" if name.endswith("R") else "")
        rows.append({"lhs": lhs, "rhs": expression_tex(terms, base.standard_names),
                     "value": _number(float(value))})
    used = set().union(*(sp.sympify(c).free_symbols for row in reg.terms for _, c in row))
    lengths = [f"{length_tex(sym)} = {_number(v)}" for sym, v in reg.lengths if sym in used]
    return {"count": base.count, "standard": len(base.standard_names), "friction": friction,
            "tolerance": _number(base.tolerance), "samples": base.samples, "rows": rows,
            "method": reg.method, "exact": all(reg.exact), "lengths": lengths,
            "length_kind": ("the DH lengths" if chain.kind.startswith("dh") else
                            "the translations $x_i, y_i, z_i$ of the origin of joint $i$ in its "
                            "parent link frame (the URDF origin xyz)")}

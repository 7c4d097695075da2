"""The base (identifiable) parameters as regrouped expressions, for the document's optional section.

The regrouping is base_parameters.py's (numerical QR at random states, rank tolerance RANK_TOL):
each base parameter is a kept standard parameter plus numeric multiples of the parameters
regrouped into it, e.g. ``I_{1zz}^R = I_{1zz} + I_{2yy} + 0.0436 m_3 + ...``. Standard
parameters are those of parameters.py: mass m_i, first moment h_i = m_i c_i and inertia I_i
about the ORIGIN of link frame i (not the centre of mass), armature and friction of joint i.
Costs one derivation with symbolic standard parameters (regressor.py), about 2 s for 7 joints.
"""

from __future__ import annotations

import numpy as np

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


def expression_tex(row: np.ndarray, names: tuple[str, ...], kept: int) -> str:
    """The regrouped expression of one row of K (kept parameter first), broken every
    TERMS_PER_LINE terms for align*."""
    order = [kept] + [j for j in np.flatnonzero(row) if j != kept]
    parts = []
    for k, j in enumerate(order):
        c = float(row[j])
        mag = abs(c)
        term = parameter_tex(names[j]) if abs(mag - 1.0) < 1e-9 else f"{_number(mag)}\\, {parameter_tex(names[j])}"
        sign = "-" if c < 0 else ("+" if k else "")
        parts.append(f"{sign} {term}".strip())
    lines = [" ".join(parts[i:i + TERMS_PER_LINE]) for i in range(0, len(parts), TERMS_PER_LINE)]
    return " \\\\\n  &\\quad ".join(lines)


def base_parameter_section(chain: Chain, friction: bool = True) -> dict:
    """Template context of the section: count, tolerance, samples and one equation per base
    parameter (``lhs``, ``rhs`` LaTeX; ``value`` the description's value)."""
    from ..base_parameters import base_parameters
    base = base_parameters(chain, friction=friction)
    rows = []
    for name, row, kept, value in zip(base.names, base.K, base.kept, base.values):
        lhs = parameter_tex(name.rstrip("R")) + ("^{R}" if name.endswith("R") else "")
        rows.append({"lhs": lhs, "rhs": expression_tex(row, base.standard_names, kept),
                     "value": _number(float(value))})
    return {"count": base.count, "standard": len(base.standard_names), "friction": friction,
            "tolerance": _number(base.tolerance), "samples": base.samples, "rows": rows}

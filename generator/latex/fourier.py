"""Canonical trigonometric form: polynomials in the s_i, c_i symbols as Fourier polynomials in the
joint angles (exact), then collected by masses and factored for printing."""

from __future__ import annotations

from fractions import Fraction
from typing import Iterable, Sequence

import sympy as sp


CHOP = 1e-12                    # closed form, numeric parameters: relative size of rounding noise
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


def fourier(expr: sp.Expr, sc: dict[sp.Symbol, tuple[str, int]], n: int,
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


def chop(f: dict, scale: float) -> dict:
    """Drop float terms below CHOP * scale (rounding noise of the numeric expansion)."""
    out = {}
    for key, c in f.items():
        kept = [t for t in sp.Add.make_args(c)
                if not (t.as_coeff_Mul()[0].is_Float and abs(float(t.as_coeff_Mul()[0])) < CHOP * scale)]
        c2 = _clean_floats(sp.Add(*kept))
        if c2 != 0:
            out[key] = c2
    return out


def float_scale(fs: Iterable[dict]) -> float:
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


def arrange(f: dict, q: Sequence[sp.Symbol], masses: Sequence[sp.Symbol]) -> sp.Expr:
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

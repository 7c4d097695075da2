"""Base parameters as symbolic regroupings: coefficients as polynomials in the DH lengths.

base_parameters.py finds the base parameters numerically: pi_b = K pi, K = [1 beta] with beta
the coefficients of the dependent standard parameters, numbers at the robot's geometry. In the
identification literature the same regrouping is written with symbols (Khalil & Dombre,
"Modeling, Identification and Control of Robots", 2002, ch. 12; Gautier & Khalil, IEEE T-RA
6(3), 1990), e.g. ``ZZ_1R = ZZ_1 + YY_2 + a_2^2 m_3 + ...``. For a DH chain this module recovers
those symbolic coefficients:

1. The derivation is run with the DH lengths as symbols (derive.kinematics(symbolic=True):
   every non-zero a_i, d_i; angles, offsets and zero lengths stay exact numbers) and the 10 n
   standard parameters as symbols; the regressor Y(q, qd, qdd; l) is compiled with the lengths
   l as an input.
2. beta(l) = W_1(l)^+ W_2(l) is computed, with the kept and dependent columns of the numeric
   base, at ``geometries`` random length vectors (each length scaled by a factor uniform in
   [0.5, 1.5]) on the random states of base_parameters; that the dependent columns stay exactly
   dependent (residual below base_parameters.RANK_TOL) is checked at every one, so the
   regrouping is a property of the structure, not of coincident numbers.
3. Every entry of beta is fitted by a polynomial of total degree <= ``degree`` (default 2: the
   classic rules are at most quadratic in the lengths, m_j a_j^2, 2 d_j h_jz) in the lengths;
   the fit must be exact (relative residual 1e-9), and every polynomial coefficient must be a
   rational number with a small denominator (the trigonometric factors of right-angle and zero
   twists are exact integers); it is then printed as that rational.

An entry for which step 2, 3 or the rational test fails keeps its numeric coefficient
(``exact`` False on that row). URDF chains (origins with rpy and xyz, no DH lengths) get the
numeric coefficients of base_parameters.py, printed as rationals where they are. The result is
checked: evaluated at the robot's lengths, the symbolic map equals the numeric K to 1e-10
relative (tests/test_latex_base_parameters.py).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from fractions import Fraction

import casadi as ca
import numpy as np
import sympy as sp

from ..base_parameters import RANK_TOL, BaseParameters, base_parameters, random_states
from ..description import Chain
from ..parameters import parameter_names
from ..regressor import stacked

FIT_TOL = 1e-9          # relative residual of the polynomial fit and of the rational recognition
MAX_DENOMINATOR = 64


@dataclass(frozen=True)
class Regrouping:
    """The base parameters of a chain with symbolic coefficients.

    base: the numeric base parameters (base_parameters.py); lengths: the DH length symbols
    and their values [m] (empty for a URDF chain); terms: per base parameter, (column of the
    standard parameter, coefficient expression in the lengths), the kept parameter first;
    exact: per base parameter, whether every coefficient was recovered symbolically (or is an
    exact rational); method: ``"symbolic"`` (DH) or ``"numeric"`` (URDF).
    """

    base: BaseParameters
    lengths: tuple[tuple[sp.Symbol, float], ...]
    terms: tuple[tuple[tuple[int, sp.Expr], ...], ...]
    exact: tuple[bool, ...]
    method: str

    def K(self, lengths: dict[str, float] | None = None) -> np.ndarray:
        """The base map (r, p) evaluated at ``lengths`` (name -> value, default the robot's)."""
        values = {s: v for s, v in self.lengths}
        if lengths:
            values.update({s: lengths[s.name] for s, _ in self.lengths if s.name in lengths})
        out = np.zeros_like(self.base.K)
        for i, row in enumerate(self.terms):
            for j, expr in row:
                out[i, j] = float(sp.sympify(expr).subs(values))
        return out


def _rational(x: float) -> sp.Expr | None:
    """x as a rational with a small denominator, or None."""
    f = Fraction(x).limit_denominator(MAX_DENOMINATOR)
    if abs(float(f) - x) <= FIT_TOL * max(1.0, abs(x)):
        return sp.Rational(f.numerator, f.denominator)
    return None


def _number(x: float) -> tuple[sp.Expr, bool]:
    r = _rational(x)
    return (r, True) if r is not None else (sp.Float(x, 15), False)


def _length_regressor(chain: Chain, friction: bool):
    """(Function (q, qd, qdd, l) -> Y (n, p), length symbols and values)."""
    from ..casadi_functions import translate_program
    from ..derive import dynamics, kinematics
    dyn = dynamics(kinematics(chain, symbolic=True), standard_parameters=True)
    n = chain.n
    names = parameter_names(chain)
    by_name = {s.name: s for s, _ in dyn.parameters.values}
    lengths = [(s, v) for s, v in dyn.parameters.values if s.name not in names and s.name != "g"]
    q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    pi, ell = ca.SX.sym("pi", 10 * n), ca.SX.sym("l", len(lengths))
    env = {by_name[nm]: pi[k] for k, nm in enumerate(names)}
    env.update({s: ell[k] for k, (s, _) in enumerate(lengths)})
    env.update({s: ca.SX(v) for s, v in dyn.parameters.values if s.name == "g"})
    kin = dyn.kinematics
    for i in range(n):
        env[kin.q[i]], env[kin.qd[i]], env[dyn.qdd[i]] = q[i], qd[i], qdd[i]
    Y = ca.jacobian(translate_program(dyn, env)(dyn.rigid_tau), pi)
    if friction:
        Yj = ca.SX(n, 3 * n)
        for i in range(n):
            Yj[i, 3 * i], Yj[i, 3 * i + 1], Yj[i, 3 * i + 2] = qdd[i], qd[i], ca.sign(qd[i])
        Y = ca.horzcat(Y, Yj)
    return ca.Function("Y_lengths", [q, qd, qdd, ell], [ca.cse(ca.densify(Y))]), lengths


def _betas(F: ca.Function, base: BaseParameters, states, factors: np.ndarray,
           values: np.ndarray) -> np.ndarray | None:
    """beta at every geometry (G, r, d), or None when a geometry changes the dependencies."""
    kept = list(base.kept)
    dependent = [j for j in range(base.K.shape[1]) if j not in kept and np.any(base.K[:, j])]
    N = states[0].shape[0]
    out = []
    for f in factors:
        W = stacked(F, *states, np.tile(values * f, (N, 1)))
        W1, W2 = W[:, kept], W[:, dependent]
        beta = np.linalg.lstsq(W1, W2, rcond=None)[0]
        scale = np.maximum(np.linalg.norm(W2, axis=0), 1e-300)
        if np.max(np.linalg.norm(W2 - W1 @ beta, axis=0) / scale) > RANK_TOL:
            return None
        out.append(beta)
    return np.array(out)


def _monomials(s: int, degree: int) -> list[tuple[int, ...]]:
    """Exponent tuples of all monomials of total degree <= degree in s variables."""
    return [e for d in range(degree + 1) for e in
            {tuple(c.count(k) for k in range(s)) for c in itertools.combinations_with_replacement(range(s), d)}]


def symbolic_regrouping(chain: Chain, friction: bool = True, degree: int = 2,
                        geometries: int | None = None, seed: int = 0) -> Regrouping:
    """The regrouping of ``chain`` (module docstring)."""
    lengths: list[tuple[sp.Symbol, float]] = []
    if chain.kind.startswith("dh"):
        F, lengths = _length_regressor(chain, friction)
        values = np.array([v for _, v in lengths])
        ins = [ca.SX.sym(nm, chain.n) for nm in ("q", "qd", "qdd")]
        Y0 = ca.Function("regressor", ins, [F(*ins, ca.DM(values))], ["q", "qd", "qdd"], ["Y"])
        base = base_parameters(chain, friction=friction, regressor=Y0)
    else:
        base = base_parameters(chain, friction=friction)
    dependent = [j for j in range(base.K.shape[1]) if j not in base.kept and np.any(base.K[:, j])]
    numeric = [[_number(float(base.K[i, j])) for j in dependent] for i in range(base.count)]
    coeffs = numeric
    method = "numeric"
    if lengths and dependent:
        mons = _monomials(len(lengths), degree)
        G = geometries or len(mons) + 10
        rng = np.random.default_rng(seed)
        factors = np.vstack([np.ones(len(lengths)), rng.uniform(0.5, 1.5, (G - 1, len(lengths)))])
        states = random_states(chain, base.samples, np.random.default_rng(seed))
        betas = _betas(F, base, states, factors, values)
        if betas is not None:
            method = "symbolic"
            coeffs = _fit(betas, factors, mons, lengths, numeric)
    terms, exact = [], []
    for i, j0 in enumerate(base.kept):
        row = [(j0, sp.Integer(1))]
        ok = True
        for k, j in enumerate(dependent):
            expr, good = coeffs[i][k]
            if expr != 0:
                row.append((j, expr))
                ok = ok and good
        terms.append(tuple(row))
        exact.append(ok)
    return Regrouping(base, tuple(lengths), tuple(terms), tuple(exact), method)


def _fit(betas: np.ndarray, factors: np.ndarray, mons: list[tuple[int, ...]],
         lengths: list[tuple[sp.Symbol, float]], numeric) -> list[list[tuple[sp.Expr, bool]]]:
    """Per entry of beta: its polynomial in the lengths (exact) or the numeric fallback."""
    A = np.array([[np.prod(f ** np.array(e)) for e in mons] for f in factors])   # in l / l0
    B = betas.reshape(betas.shape[0], -1)
    C = np.linalg.lstsq(A, B, rcond=None)[0]
    fit_ok = np.max(np.abs(A @ C - B), axis=0) <= FIT_TOL * np.maximum(1.0, np.max(np.abs(B), axis=0))
    r, d = betas.shape[1:]
    out = []
    for i in range(r):
        row = []
        for k in range(d):
            col = i * d + k
            if not np.any(np.abs(B[:, col]) > 0):
                row.append((sp.Integer(0), True))
                continue
            expr = _polynomial(C[:, col], mons, lengths, np.max(np.abs(B[:, col]))) if fit_ok[col] else None
            row.append((expr, True) if expr is not None else numeric[i][k])
        out.append(row)
    return out


def _polynomial(c: np.ndarray, mons, lengths, size: float) -> sp.Expr | None:
    """sum_k c_k prod (l / l0)^e as a polynomial in l with rational coefficients, or None."""
    expr = sp.Integer(0)
    for ck, e in zip(c, mons):
        if abs(ck) <= FIT_TOL * max(size, 1.0):
            continue
        l0 = np.prod([v ** p for (_, v), p in zip(lengths, e)])
        r = _rational(ck / l0)
        if r is None:
            return None
        expr += r * sp.Mul(*[s ** p for (s, _), p in zip(lengths, e)])
    return expr

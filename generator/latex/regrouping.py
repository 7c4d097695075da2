"""Base parameters as symbolic regroupings: coefficients as polynomials in the DH lengths.

base_parameters.py finds the base parameters numerically: pi_b = K pi, K = [1 beta] with beta
the coefficients of the dependent standard parameters, numbers at the robot's geometry. In the
identification literature the same regrouping is written with symbols (Khalil & Dombre,
"Modeling, Identification and Control of Robots", 2002, ch. 12; Gautier & Khalil, IEEE T-RA
6(3), 1990), e.g. ``ZZ_1R = ZZ_1 + YY_2 + a_2^2 m_3 + ...``. For a DH chain (a URDF chain:
below) this module recovers those symbolic coefficients:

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

   A rational is accepted only if the rounded polynomial fits the sampled beta as well as the
   fitted one (so cos(3.1416)^2 = 1 - 1e-10, Sawyer's wrist, is not taken for 1).

An entry for which step 2, 3 or the rational test fails keeps its numeric coefficient of K
(a rational when it is one to 1e-13; ``exact`` False on that row). A URDF chain has no DH
lengths: the non-zero translations of its joint origins (tx, ty, tz before the origin's
rotation, i.e. the URDF origin xyz) are named x_i, y_i, z_i (joint i) and play their role; the
rpy rotations stay numbers (exact at multiples of pi/2), and a coefficient holding the cosine
of another angle stays numeric. Which robots get what (measured): planar2, PUMA 560 and Panda
(modified DH) every coefficient symbolic; Sawyer (URDF) 51 of 62 base parameters fully
symbolic, the other 11 have numeric coefficients with sines and cosines of its 3.1416 rad and
-0.17453 rad wrist rotations or of its 1.57079632679 rad ones (pi/2 to 11 digits, which the
derivation keeps as given: 0.100000000000793 where 2 y_2 = 0.1). The result is
checked: evaluated at the robot's lengths, the symbolic map equals the numeric K of
base_parameters.py to 1e-10 relative, and at other lengths the K of the robot with those
lengths (tests/test_latex_base_parameters.py).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from fractions import Fraction

import casadi as ca
import numpy as np
import sympy as sp

from ..base_parameters import RANK_TOL, BaseParameters, base_parameters, random_states
from ..description import Chain
from ..parameters import parameter_names
from ..regressor import stacked

FIT_TOL = 1e-9          # relative residual of the polynomial fit
RATIONAL_TOL = 1e-9     # candidate rationals: this close (relative) to a small denominator one
MAX_DENOMINATOR = 64
DROP_TOL = 1e-11        # a fitted polynomial coefficient this small (relative) is rounding noise


@dataclass(frozen=True)
class Regrouping:
    """The base parameters of a chain with symbolic coefficients.

    base: the numeric base parameters (base_parameters.py); lengths: the length symbols and
    their values [m] (DH lengths, or URDF joint-origin translations x_i, y_i, z_i); terms: per base parameter, (column of the
    standard parameter, coefficient expression in the lengths), the kept parameter first;
    exact: per base parameter, whether every coefficient was recovered symbolically (or is an
    exact rational); method: ``"symbolic"``, or ``"numeric"`` when the chain has no lengths or
    its dependencies change with them (step 2).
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


def _rational(x: float, tol: float = RATIONAL_TOL) -> sp.Expr | None:
    """x as a rational with a small denominator (relative tolerance ``tol``), or None."""
    f = Fraction(x).limit_denominator(MAX_DENOMINATOR)
    if abs(float(f) - x) <= tol * max(1.0, abs(x)):
        return sp.Rational(f.numerator, f.denominator)
    return None


def _number(x: float) -> tuple[sp.Expr, bool]:
    """A numeric coefficient of K: a rational when it is one to rounding (1e-13), else a Float."""
    r = _rational(x, 1e-13)
    return (r, True) if r is not None else (sp.Float(x, 15), False)


def symbolized(chain: Chain) -> Chain:
    """A URDF chain whose joint-origin translations (non-zero tx, ty, tz steps) are named
    ``x_i``, ``y_i``, ``z_i`` (joint i, 1-based) for the symbolic derivation; a name that would
    repeat within one origin stays numeric. DH chains are returned as they are (their lengths
    are named by the DH reader)."""
    if chain.kind.startswith("dh"):
        return chain
    joints = []
    for i, joint in enumerate(chain.joints, start=1):
        seen: set[str] = set()
        steps = []
        for st in joint.origin:
            name = f"{st.kind[1]}_{i}"
            if st.kind[0] == "t" and st.value != 0.0 and name not in seen:
                seen.add(name)
                st = replace(st, symbol=name)
            steps.append(st)
        joints.append(replace(joint, origin=tuple(steps)))
    return replace(chain, joints=tuple(joints))


def _length_regressor(chain: Chain, friction: bool):
    """(Function (q, qd, qdd, l) -> Y (n, p), length symbols and values)."""
    from ..casadi_functions import translate_program
    from ..derive import dynamics, kinematics
    dyn = dynamics(kinematics(symbolized(chain), symbolic=True), standard_parameters=True)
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
        n1 = np.linalg.norm(W1, axis=0)                  # unit columns: a better conditioned solve
        beta = np.linalg.lstsq(W1 / n1, W2, rcond=None)[0] / n1[:, None]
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
    F, lengths = _length_regressor(chain, friction)
    if lengths:
        values = np.array([v for _, v in lengths])
        ins = [ca.SX.sym(nm, chain.n) for nm in ("q", "qd", "qdd")]
        Y0 = ca.Function("regressor", ins, [F(*ins, ca.DM(values))], ["q", "qd", "qdd"], ["Y"])
        base = base_parameters(chain, friction=friction, regressor=Y0)
    else:
        base = base_parameters(chain, friction=friction)        # no lengths to name
    dependent = [j for j in range(base.K.shape[1]) if j not in base.kept and np.any(base.K[:, j])]
    numeric = [[_number(float(base.K[i, j])) for j in dependent] for i in range(base.count)]
    coeffs = numeric
    method = "numeric"
    if lengths and dependent:
        mons = _monomials(len(lengths), degree)
        G = geometries or 2 * len(mons) + 10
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
            size = np.max(np.abs(B[:, col]))
            found = _polynomial(C[:, col], mons, lengths, size) if fit_ok[col] else None
            if found is not None:
                # the rounded polynomial must fit the data as well as the fitted one did (a
                # coefficient cos(3.1416)^2 = 1 - 1e-10 is not 1)
                expr, rounded = found
                residual = np.max(np.abs(A @ C[:, col] - B[:, col]))
                if np.max(np.abs(A @ rounded - B[:, col])) > max(10 * residual, 1e-12 * max(size, 1.0)):
                    found = None
            row.append((found[0], True) if found is not None else numeric[i][k])
        out.append(row)
    return out


def _polynomial(c: np.ndarray, mons, lengths, size: float) -> tuple[sp.Expr, np.ndarray] | None:
    """sum_k c_k prod (l / l0)^e as a polynomial in l with rational coefficients, and its
    coefficients in the fit's variables l / l0; None when a coefficient is not rational."""
    expr, rounded = sp.Integer(0), np.zeros_like(c)
    for k, (ck, e) in enumerate(zip(c, mons)):
        if abs(ck) <= DROP_TOL * max(size, 1.0):
            continue
        l0 = np.prod([v ** p for (_, v), p in zip(lengths, e)])
        r = _rational(ck / l0)
        if r is None:
            return None
        rounded[k] = float(r) * l0
        expr += r * sp.Mul(*[s ** p for (s, _), p in zip(lengths, e)])
    return expr, rounded

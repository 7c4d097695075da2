"""Dynamics linear in the inertial parameters: regressors and parameter-dependent Functions.

The derivation is run with the 10 standard parameters of every link as symbols
(``derive.dynamics(kin, standard_parameters=True)``, parameters.py for the order). In those
coordinates M, C, G and the Newton-Euler tau are linear in the parameter vector pi, so the
regressor is the exact Jacobian

    Y(q, qd, qdd) = d tau / d pi,      tau_rigid = Y pi                  (n x 10 n)

taken by CasADi on the translated program (no pi left in Y, checked). With ``friction`` the
joint law of joint_law.py adds, per joint i, the columns of Ia_i, fv_i, fc_i: qdd_i, qd_i and
sign(qd_i) in row i, so that the full inverse dynamics is Y_f pi_f (n x 13 n). The Slotine-Li
regressor is the Jacobian of M(q) a + C(q, qd) v + G(q) (C the Christoffel form of the
derivation). Every Function is CSE-simplified (casadi.cse) before it is built.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import sympy as sp

from . import joint_law
from .casadi_functions import _cholesky_solve, bias_of, count_operations, translate_program
from .derive import Dynamics, dynamics, kinematics
from .description import Chain
from .errors import BuildError
from .parameters import parameter_names


def derive_standard(chain: Chain) -> Dynamics:
    """The derivation of ``chain`` with the 10 n standard parameters as symbols."""
    return dynamics(kinematics(chain, reframe=False), standard_parameters=True)


@dataclass(frozen=True)
class _Symbols:
    """CasADi inputs and the translated outputs of a standard-parameter derivation."""

    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    pi: ca.SX          # 10 n link parameters
    pj: ca.SX          # 3 n joint parameters (Ia_i, fv_i, fc_i per joint)
    M: ca.SX
    C: ca.SX
    G: ca.SX
    tau: ca.SX         # rigid-body Newton-Euler inverse dynamics
    bias: ca.SX        # C qd + G by Newton-Euler


def _translate_standard(dyn: Dynamics) -> _Symbols:
    kin = dyn.kinematics
    n = kin.n
    names = parameter_names(kin.chain)
    by_name = {s.name: s for s, _ in dyn.parameters.values}
    missing = [nm for nm in names if nm not in by_name]
    if missing:
        raise BuildError(f"{kin.chain.name}: the derivation was not made with standard parameters "
                         f"(no symbol {missing[0]}); use regressor.derive_standard")
    q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    pi, pj = ca.SX.sym("pi", 10 * n), ca.SX.sym("pj", 3 * n)
    env: dict[sp.Symbol, ca.SX] = {by_name[nm]: pi[k] for k, nm in enumerate(names)}
    for i in range(n):
        env[kin.q[i]], env[kin.qd[i]], env[dyn.qdd[i]] = q[i], qd[i], qdd[i]
    mat = translate_program(dyn, env)
    tau = mat(dyn.rigid_tau)
    return _Symbols(q, qd, qdd, pi, pj, mat(dyn.M), mat(dyn.C), mat(dyn.G), tau, bias_of(tau, qdd))


def _linear_jacobian(expr: ca.SX, pi: ca.SX, what: str) -> ca.SX:
    """d expr / d pi for an expression linear in pi; the result must not depend on pi."""
    Y = ca.cse(ca.densify(ca.jacobian(expr, pi)))
    if ca.depends_on(Y, pi):
        raise BuildError(f"{what} is not linear in the inertial parameters (derivation bug)")
    return Y


def _joint_columns(s: _Symbols) -> ca.SX:
    """n x 3 n: the columns of (Ia_i, fv_i, fc_i) of the joint law, per joint."""
    n = s.q.shape[0]
    Yj = ca.SX(n, 3 * n)
    for i in range(n):
        Yj[i, 3 * i] = s.qdd[i]
        Yj[i, 3 * i + 1] = s.qd[i]
        Yj[i, 3 * i + 2] = ca.sign(s.qd[i])
    return Yj


def parameter_functions(dyn: Dynamics, prefix: str = "") -> dict[str, ca.Function]:
    """CasADi SX Functions of a standard-parameter derivation (see :func:`derive_standard`).

    Returns name -> Function (CasADi name ``prefix + name``), inputs and outputs named:

    * ``regressor(q, qd, qdd) -> Y`` (n, 10 n): tau_rigid = Y pi.
    * ``regressor_friction(q, qd, qdd) -> Y`` (n, 13 n): full inverse dynamics = Y pi_f with
      pi_f the 13 n vector (link parameters, then Ia_i, fv_i, fc_i per joint).
    * ``regressor_slotine_li(q, qd, v, a) -> Y`` (n, 10 n): M(q) a + C(q, qd) v + G(q) = Y pi.
    * ``M(q, pi) -> M``, ``C(q, qd, pi) -> C``, ``G(q, pi) -> G``: rigid body only, pi the
      13 n vector (its joint part is not used).
    * ``inverse_dynamics(q, qd, qdd, pi) -> tau`` and ``forward_dynamics(q, qd, tau, pi) ->
      qdd``: with armature and friction from pi (13 n), as joint_law.py defines them.

    Units: q [rad | m], tau [N m | N]; pi as parameters.parameter_units.
    """
    s = _translate_standard(dyn)
    n = s.q.shape[0]
    v, a, tau_in = ca.SX.sym("v", n), ca.SX.sym("a", n), ca.SX.sym("tau", n)
    pf = ca.vertcat(s.pi, s.pj)
    Ia, fv, fc = s.pj[0::3], s.pj[1::3], s.pj[2::3]
    Y = _linear_jacobian(s.tau, s.pi, "tau")
    Ysl = _linear_jacobian(ca.mtimes(s.M, a) + ca.mtimes(s.C, v) + s.G, s.pi, "M a + C v + G")
    tau_full = joint_law.inverse_dynamics(s.tau, s.qdd, s.qd, Ia, fv, fc, ca.sign)
    qdd_fd = _cholesky_solve(s.M + ca.diag(Ia),
                             joint_law.forward_dynamics_rhs(tau_in, s.bias, s.qd, fv, fc, ca.sign))
    table = [
        ("regressor", [("q", s.q), ("qd", s.qd), ("qdd", s.qdd)], ("Y", Y)),
        ("regressor_friction", [("q", s.q), ("qd", s.qd), ("qdd", s.qdd)],
         ("Y", ca.horzcat(Y, _joint_columns(s)))),
        ("regressor_slotine_li", [("q", s.q), ("qd", s.qd), ("v", v), ("a", a)], ("Y", Ysl)),
        ("M", [("q", s.q), ("pi", pf)], ("M", s.M)),
        ("C", [("q", s.q), ("qd", s.qd), ("pi", pf)], ("C", s.C)),
        ("G", [("q", s.q), ("pi", pf)], ("G", s.G)),
        ("inverse_dynamics", [("q", s.q), ("qd", s.qd), ("qdd", s.qdd), ("pi", pf)],
         ("tau", tau_full)),
        ("forward_dynamics", [("q", s.q), ("qd", s.qd), ("tau", tau_in), ("pi", pf)],
         ("qdd", qdd_fd)),
    ]
    out = {}
    for name, ins, (oname, expr) in table:
        out[name] = ca.Function(prefix + name, [x for _, x in ins], [ca.cse(ca.densify(expr))],
                                [nm for nm, _ in ins], [oname])
    return out


def regressor_functions(chain: Chain, prefix: str = "") -> dict[str, ca.Function]:
    """:func:`parameter_functions` of ``chain`` (derives it first)."""
    return parameter_functions(derive_standard(chain), prefix)


def operation_counts(functions: dict[str, ca.Function]) -> dict[str, int]:
    """Arithmetic operations of each Function (casadi_functions.count_operations)."""
    return {name: count_operations(f) for name, f in functions.items()}


def evaluate(f: ca.Function, *args: np.ndarray) -> np.ndarray:
    """Call a Function at one point with numpy vectors; returns a dense numpy array."""
    return np.array(f(*[np.asarray(x, dtype=float) for x in args])).astype(float)


def stacked(f: ca.Function, *columns: np.ndarray) -> np.ndarray:
    """A regressor evaluated at N states and stacked: (N n, p).

    columns: one array of shape (N, n) per input of ``f`` (e.g. q, qd, qdd).
    """
    arrays = [np.asarray(c, dtype=float) for c in columns]
    N = arrays[0].shape[0]
    n, p = f.size1_out(0), f.size2_out(0)
    out = np.array(f.map(N)(*[c.T for c in arrays]))          # (n, N p), blocks side by side
    return out.reshape(n, N, p).transpose(1, 0, 2).reshape(N * n, p)

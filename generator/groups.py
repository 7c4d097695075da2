"""The functions of the on-demand groups (functions.GROUPS): their CasADi expressions and the
numbers a group's manifest carries.

* "parameters": regressors and parameter-dependent dynamics, from the derivation with the 10
  standard parameters of every link as symbols (regressor.py), plus the base parameters
  (base_parameters.py).
* "derivatives": analytic derivatives of the inverse and forward dynamics and discrete-time
  steps with their Jacobians, from the core expressions by CasADi's algorithmic
  differentiation on the straight-line program and the chain rule:

      d qdd/d x = -(M + diag(armature))^-1 d tau/d x  at qdd = forward_dynamics(q, qd, tau),
      d qdd/d tau = (M + diag(armature))^-1,

  the identity Pinocchio's computeABADerivatives uses. The step Jacobians propagate these
  through the stages of the integrator (no differentiation of the integrator itself), and every
  output is common-subexpression eliminated (casadi.cse).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from .casadi_functions import FunctionSpec, cholesky_apply, cholesky_factor, core_expressions, make_spec
from .description import Chain
from .functions import dimensions, group
from .transforms import steps_matrix


def group_specs(chain: Chain, name: str, prefix: str) -> tuple[dict[str, FunctionSpec], dict[str, Any]]:
    """(FunctionSpecs of group ``name``, JSON-able data for its manifest)."""
    if name == "parameters":
        return _parameter_specs(chain, prefix)
    if name == "derivatives":
        return _derivative_specs(chain, prefix), {}
    raise ValueError(f"no builder for function group {name!r}")


def _parameter_specs(chain: Chain, prefix: str) -> tuple[dict[str, FunctionSpec], dict[str, Any]]:
    from .base_parameters import base_parameters, base_regressor_function
    from .regressor import regressor_functions
    fns = regressor_functions(chain)
    base = base_parameters(chain, regressor=fns["regressor"])
    fns["base_regressor"] = base_regressor_function(fns["regressor"], base)
    n = chain.n
    dims = dimensions(n, base.count)
    sym = {"q": ca.SX.sym("q", n), "qd": ca.SX.sym("qd", n), "qdd": ca.SX.sym("qdd", n),
           "v": ca.SX.sym("v", n), "a": ca.SX.sym("a", n), "tau": ca.SX.sym("tau", n),
           "pi": ca.SX.sym("pi", 13 * n)}
    specs = {}
    for d in group("parameters"):
        source = fns[d.name.removesuffix("_pi")]
        # the same inputs by name; the group's functions take pi first (functools.partial)
        args = [sym[source.name_in(k)] for k in range(source.n_in())]
        out = source(*args)
        specs[d.name] = make_spec(prefix, dims, d, [sym[a.name] for a in d.inputs],
                                  (ca.cse(ca.densify(out)),))
    data = {"base_names": list(base.names), "base_values": base.values.tolist(),
            "base_K": base.K.tolist(), "base_expressions": list(base.expressions),
            "standard_names": list(base.standard_names), "base_kept": list(base.kept),
            "rank_tolerance": base.tolerance, "rank_samples": base.samples}
    return specs, data


def _derivative_specs(chain: Chain, prefix: str) -> dict[str, FunctionSpec]:
    from .derive import dynamics, kinematics
    core = core_expressions(dynamics(kinematics(chain)))
    n = chain.n
    q, qd, qdd, tau = (core.symbols[k] for k in ("q", "qd", "qdd", "tau"))
    dt = ca.SX.sym("dt", 1)
    (tau_id,) = core.outputs["inverse_dynamics"]
    (qdd_fd,) = core.outputs["forward_dynamics"]
    (M,) = core.outputs["M"]
    did = ca.Function("did", [q, qd, qdd], [ca.jacobian(tau_id, q), ca.jacobian(tau_id, qd)])
    Minv = cholesky_apply(cholesky_factor(M + ca.diag(core.armature)), ca.SX.eye(n))
    dq_fd, dqd_fd = did(q, qd, qdd_fd)
    fdd = ca.Function("fdd", [q, qd, tau], [-ca.mtimes(Minv, dq_fd), -ca.mtimes(Minv, dqd_fd), Minv])
    fd = ca.Function("fd", [q, qd, tau], [qdd_fd])
    outputs = {
        "inverse_dynamics_derivatives": did(q, qd, qdd),
        "forward_dynamics_derivatives": fdd(q, qd, tau),
        **_steps(fd, fdd, q, qd, tau, dt),
    }
    symbols = {"q": q, "qd": qd, "qdd": qdd, "tau": tau, "dt": dt}
    return {d.name: make_spec(prefix, dimensions(n), d, [symbols[a.name] for a in d.inputs],
                              tuple(ca.cse(ca.densify(y)) for y in outputs[d.name]))
            for d in group("derivatives")}


def _steps(fd: ca.Function, fdd: ca.Function, q: ca.SX, qd: ca.SX, tau: ca.SX,
           dt: ca.SX) -> dict[str, tuple[ca.SX, ...]]:
    """step_<method> and step_<method>_jacobians for RK4 and semi-implicit Euler."""
    n = q.shape[0]
    eye, zero = ca.SX.eye(n), ca.SX(n, n)
    h = dt[0]

    def f(x: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        """x' = (qd, qdd) and its Jacobians d x'/d x (2n x 2n), d x'/d tau (2n x n)."""
        xq, xqd = x[:n], x[n:]
        Dq, Dqd, Dtau = fdd(xq, xqd, tau)
        return (ca.vertcat(xqd, fd(xq, xqd, tau)), ca.vertcat(ca.horzcat(zero, eye), ca.horzcat(Dq, Dqd)),
                ca.vertcat(zero, Dtau))

    x = ca.vertcat(q, qd)
    # RK4: stage i at x + c_i dt k_{i-1}; its Jacobians by the chain rule.
    k, A, B = [], [], []
    for c in (0.0, 0.5, 0.5, 1.0):
        if not k:
            value, Fx, Fu = f(x)
            dk_dx, dk_du = Fx, Fu
        else:
            value, Fx, Fu = f(x + c * h * k[-1])
            dk_dx = ca.mtimes(Fx, ca.SX.eye(2 * n) + c * h * A[-1])
            dk_du = ca.mtimes(Fx, c * h * B[-1]) + Fu
        k.append(value)
        A.append(dk_dx)
        B.append(dk_du)
    weights = (1.0, 2.0, 2.0, 1.0)
    x_rk4 = x + h / 6 * sum((w * ki for w, ki in zip(weights, k)), ca.SX(2 * n, 1))
    A_rk4 = ca.SX.eye(2 * n) + h / 6 * sum((w * a for w, a in zip(weights, A)), ca.SX(2 * n, 2 * n))
    B_rk4 = h / 6 * sum((w * b for w, b in zip(weights, B)), ca.SX(2 * n, n))
    # Semi-implicit (symplectic) Euler: velocity first, then position with the new velocity.
    Dq, Dqd, Dtau = fdd(q, qd, tau)
    qd_next = qd + h * fd(q, qd, tau)
    q_next = q + h * qd_next
    dv_dx = ca.horzcat(h * Dq, eye + h * Dqd)
    dq_dx = ca.horzcat(eye, zero) + h * dv_dx
    A_sie = ca.vertcat(dq_dx, dv_dx)
    B_sie = ca.vertcat(h * h * Dtau, h * Dtau)
    return {"step_rk4": (x_rk4[:n], x_rk4[n:]), "step_rk4_jacobians": (A_rk4, B_rk4),
            "step_semi_implicit_euler": (q_next, qd_next),
            "step_semi_implicit_euler_jacobians": (A_sie, B_sie)}


def tool_matrix(chain: Chain) -> list[list[float]]:
    """The 4x4 transform of the tip frame in the last link frame (for payloads at the tip)."""
    return np.asarray(steps_matrix(chain.tool), dtype=float).tolist()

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
* "task": the task-space control laws (resolved acceleration, workspace velocity) in one call
  each (task_space.py).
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
    if name == "task":
        from .task_space import task_specs
        return task_specs(chain, prefix), {}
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
    (tau_id,) = core.outputs["inverse_dynamics"]
    (qdd_fd,) = core.outputs["forward_dynamics"]
    (M,) = core.outputs["M"]
    cse = lambda xs: [ca.cse(ca.densify(x)) for x in xs]  # noqa: E731
    did = ca.Function(f"{prefix}_did", [q, qd, qdd],
                      cse([ca.jacobian(tau_id, q), ca.jacobian(tau_id, qd)]))
    Minv = cholesky_apply(cholesky_factor(M + ca.diag(core.armature)), ca.SX.eye(n))
    dq_fd, dqd_fd = did(q, qd, qdd_fd)
    fdd = ca.Function(f"{prefix}_fdd", [q, qd, tau],
                      cse([-ca.mtimes(Minv, dq_fd), -ca.mtimes(Minv, dqd_fd), Minv]))
    fd = ca.Function(f"{prefix}_fd", [q, qd, tau], cse([qdd_fd]))
    # The steps call fd and fdd (MX graphs of calls): the generated C holds each callee once
    # instead of four inlined copies, which keeps the code small and quick to compile.
    mq, mqd, mtau, mdt = (ca.MX.sym(nm, size) for nm, size in (("q", n), ("qd", n), ("tau", n),
                                                                 ("dt", 1)))
    outputs = {
        "inverse_dynamics_derivatives": tuple(did(q, qd, qdd)),
        "forward_dynamics_derivatives": tuple(fdd(q, qd, tau)),
        **_steps(fd, fdd, mq, mqd, mtau, mdt),
    }
    sx = {"q": q, "qd": qd, "qdd": qdd, "tau": tau}
    mx = {"q": mq, "qd": mqd, "tau": mtau, "dt": mdt}
    specs = {}
    for d in group("derivatives"):
        symbols = mx if d.name.startswith("step_") else sx
        specs[d.name] = make_spec(prefix, dimensions(n), d, [symbols[a.name] for a in d.inputs],
                                  outputs[d.name])
    return specs


def _steps(fd: ca.Function, fdd: ca.Function, q: ca.MX, qd: ca.MX, tau: ca.MX,
           dt: ca.MX) -> dict[str, tuple[ca.MX, ...]]:
    """step_<method> and step_<method>_jacobians for RK4 and semi-implicit Euler."""
    n = q.shape[0]
    eye, zero = ca.MX.eye(n), ca.MX(n, n)
    h = dt[0]

    def f(x: ca.MX) -> tuple[ca.MX, ca.MX, ca.MX]:
        """x' = (qd, qdd) and its Jacobians d x'/d x (2n x 2n), d x'/d tau (2n x n)."""
        xq, xqd = x[:n], x[n:]
        Dq, Dqd, Dtau = fdd(xq, xqd, tau)
        return (ca.vertcat(xqd, fd(xq, xqd, tau)),
                ca.vertcat(ca.horzcat(zero, eye), ca.horzcat(Dq, Dqd)), ca.vertcat(zero, Dtau))

    x = ca.vertcat(q, qd)
    # RK4: stage i at x + c_i dt k_{i-1}; its Jacobians by the chain rule.
    k, A, B = [], [], []
    for c in (0.0, 0.5, 0.5, 1.0):
        if not k:
            value, Fx, Fu = f(x)
            dk_dx, dk_du = Fx, Fu
        else:
            value, Fx, Fu = f(x + c * h * k[-1])
            dk_dx = ca.mtimes(Fx, ca.MX.eye(2 * n) + c * h * A[-1])
            dk_du = ca.mtimes(Fx, c * h * B[-1]) + Fu
        k.append(value)
        A.append(dk_dx)
        B.append(dk_du)
    A_rk4 = ca.MX.eye(2 * n) + h / 6 * (A[0] + 2 * A[1] + 2 * A[2] + A[3])
    B_rk4 = h / 6 * (B[0] + 2 * B[1] + 2 * B[2] + B[3])
    # Semi-implicit (symplectic) Euler: velocity first, then position with the new velocity.
    Dq, Dqd, Dtau = fdd(q, qd, tau)
    qd_next = qd + h * fd(q, qd, tau)
    q_next = q + h * qd_next
    dv_dx = ca.horzcat(h * Dq, eye + h * Dqd)
    dq_dx = ca.horzcat(eye, zero) + h * dv_dx
    A_sie = ca.vertcat(dq_dx, dv_dx)
    B_sie = ca.vertcat(h * h * Dtau, h * Dtau)
    # a step only needs fd: the Jacobian calls drop out of the graph of step_rk4
    x_only = x + h / 6 * sum_stages(fd, q, qd, tau, h)
    return {"step_rk4": (x_only[:n], x_only[n:]), "step_rk4_jacobians": (A_rk4, B_rk4),
            "step_semi_implicit_euler": (q_next, qd_next),
            "step_semi_implicit_euler_jacobians": (A_sie, B_sie)}


def sum_stages(fd: ca.Function, q: ca.MX, qd: ca.MX, tau: ca.MX, h: ca.MX) -> ca.MX:
    """k1 + 2 k2 + 2 k3 + k4 of RK4 for x' = (qd, fd(q, qd, tau))."""
    n = q.shape[0]
    x = ca.vertcat(q, qd)
    k = []
    for c in (0.0, 0.5, 0.5, 1.0):
        xi = x if not k else x + c * h * k[-1]
        k.append(ca.vertcat(xi[n:], fd(xi[:n], xi[n:], tau)))
    return k[0] + 2 * k[1] + 2 * k[2] + k[3]


def tool_matrix(chain: Chain) -> list[list[float]]:
    """The 4x4 transform of the tip frame in the last link frame (for payloads at the tip)."""
    return np.asarray(steps_matrix(chain.tool), dtype=float).tolist()

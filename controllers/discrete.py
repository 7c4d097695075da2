"""Discrete-time dynamics for optimal control: who provides x+ = F(x, u, dt) and its derivatives.

The state is x = [q; qd] (2n) and the control u = tau (n) [N m or N], held constant over
one step of dt [s]. An optimal-control problem only calls ``provider.step`` (a CasADi
Function ``(x[2n], u[n], dt[1]) -> x_next[2n]``) and asks ``provider.exact_hessian`` whether
IPOPT may differentiate it twice; so a provider built from compiled step functions drops
in without touching the problem.

Providers (``PROVIDERS``, chosen by name with :func:`provider`):
- ``graph``: classical RK4 built as a CasADi graph over ``robot.casadi("forward_dynamics")``;
  its derivatives come from CasADi's symbolic AD on that serialized graph.
- ``compiled``: ``robot.casadi("step_rk4")`` with its Jacobians from
  ``robot.casadi("step_rk4_jacobians")`` (the derivatives function group), given to CasADi as
  a custom Jacobian (second derivatives, for IPOPT's exact Hessian, by CasADi's AD of
  those Jacobians; ``hessian="limited-memory"`` for black-box ones). The NLP is then not
  expanded into one SX graph, which would inline step_rk4 and bypass its Jacobians.
  Fails with :class:`ProviderUnavailable` on builds without those functions.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .base import ControllerError, RobotModel

__all__ = ["solve_opti", "OptimalControlError", "ProviderUnavailable", "DynamicsProvider", "RK4Graph",
           "CompiledStep", "PROVIDERS", "provider", "Limits", "rk4_substeps"]


class OptimalControlError(ControllerError, RuntimeError):
    """An optimal-control problem was set up inconsistently or its solver failed."""


class ProviderUnavailable(OptimalControlError, LookupError):
    """The requested dynamics provider needs functions this build does not have."""


class DynamicsProvider(ABC):
    """Supplies the discrete step x+ = F(x, u, dt) of a robot as a CasADi Function."""

    name: str
    exact_hessian: bool = True  # True: IPOPT may use the exact Hessian (F twice differentiable)
    expandable: bool = True     # True: the NLP may be expanded into one SX graph

    def __init__(self, n: int) -> None:
        self.n = n

    @property
    @abstractmethod
    def step(self) -> Any:
        """CasADi Function (x[2n], u[n], dt[1]) -> x_next[2n]; x = [q; qd], u = tau, dt [s]."""


def rk4_substeps(accel: Callable[[Any, Any, Any], Any], q: Any, qd: Any, tau: Any, dt: Any,
                 substeps: int) -> tuple[Any, Any]:
    """``substeps`` classical RK4 steps of dt/substeps with tau held; works on numpy or CasADi."""
    h = dt / substeps
    for _ in range(substeps):
        a1 = accel(q, qd, tau)
        q2, v2 = q + 0.5 * h * qd, qd + 0.5 * h * a1
        a2 = accel(q2, v2, tau)
        q3, v3 = q + 0.5 * h * v2, qd + 0.5 * h * a2
        a3 = accel(q3, v3, tau)
        q4, v4 = q + h * v3, qd + h * a3
        a4 = accel(q4, v4, tau)
        q, qd = (q + (h / 6.0) * (qd + 2.0 * v2 + 2.0 * v3 + v4),
                 qd + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4))
    return q, qd


class RK4Graph(DynamicsProvider):
    """RK4 (``substeps`` per step) as a CasADi SX graph over the serialized forward dynamics."""

    name = "graph"

    def __init__(self, robot: RobotModel, substeps: int = 1) -> None:
        import casadi as ca

        super().__init__(int(robot.n))
        if int(substeps) != substeps or substeps < 1:
            raise OptimalControlError(f"substeps: expected an integer >= 1, got {substeps}")
        fd = robot.casadi("forward_dynamics")
        n = self.n
        x, u, dt = ca.SX.sym("x", 2 * n), ca.SX.sym("u", n), ca.SX.sym("dt")
        q, qd = rk4_substeps(fd, x[:n], x[n:], u, dt, int(substeps))
        self._step = ca.Function(f"{robot.name}_rk4_graph", [x, u, dt], [ca.vertcat(q, qd)],
                                 ["x", "u", "dt"], ["x_next"])

    @property
    def step(self) -> Any:
        return self._step


class CompiledStep(DynamicsProvider):
    """The build's own ``step_rk4`` with its compiled Jacobians ``step_rk4_jacobians``.

    step_rk4(q, qd, tau, dt) -> (q_next, qd_next); step_rk4_jacobians(q, qd, tau, dt) ->
    (A = d x+/d x (2n x 2n), B = d x+/d tau (2n x n)). CasADi's AD never looks inside
    step_rk4: the first derivatives it needs are the compiled ones. hessian: "exact" lets
    CasADi differentiate step_rk4_jacobians for the second derivatives (they must be
    differentiable CasADi Functions); "limited-memory" needs none (IPOPT's L-BFGS, which
    converges far more slowly on the tracking problem: hundreds of iterations on planar2).
    """

    name = "compiled"
    expandable = False
    needs = ("step_rk4", "step_rk4_jacobians")

    def __init__(self, robot: RobotModel, substeps: int = 1, hessian: str = "exact") -> None:
        import casadi as ca

        super().__init__(int(robot.n))
        try:     # the derivatives group: generated on first use, then kept with the build
            step, jac = robot.casadi("step_rk4"), robot.casadi("step_rk4_jacobians")
        except (KeyError, AttributeError) as exc:
            raise ProviderUnavailable(
                f"dynamics provider 'compiled' is not available for {getattr(robot, 'name', 'this robot')}: "
                f"the build has no {' or '.join(self.needs)} ({exc}); use provider 'graph' "
                "(CasADi AD on the serialized forward dynamics)") from None
        if substeps != 1:
            raise OptimalControlError("provider 'compiled': substeps must be 1 (the build's step_rk4 "
                                      "is one RK4 step; shorten dt instead)")
        if hessian not in ("exact", "limited-memory"):
            raise OptimalControlError(f"hessian: expected 'exact' or 'limited-memory', got {hessian!r}")
        self.exact_hessian = hessian == "exact"
        n = self.n
        x, u, dt = ca.MX.sym("x", 2 * n), ca.MX.sym("u", n), ca.MX.sym("dt")
        out = ca.MX.sym("x_next", 2 * n)
        A, B = jac(x[:n], x[n:], u, dt)
        # CasADi's custom-Jacobian form: inputs (x, u, dt, nominal x_next), outputs the blocks
        # d x+/d x = A, d x+/d u = B and d x+/d dt. The build has no dt column; it matters only
        # when dt is a decision variable (min-time), and is a central difference of step_rk4.
        eps = 1e-6
        qa, va = step(x[:n], x[n:], u, dt + eps)
        qb, vb = step(x[:n], x[n:], u, dt - eps)
        ddt = (ca.vertcat(qa, va) - ca.vertcat(qb, vb)) / (2.0 * eps)
        custom = ca.Function(f"jac_{robot.name}_rk4_compiled", [x, u, dt, out], [A, B, ddt])
        q, qd = step(x[:n], x[n:], u, dt)
        self._step = ca.Function(f"{robot.name}_rk4_compiled", [x, u, dt], [ca.vertcat(q, qd)],
                                 ["x", "u", "dt"], ["x_next"],
                                 {"custom_jacobian": custom, "jac_penalty": 0, "never_inline": True})

    @property
    def step(self) -> Any:
        return self._step


def solve_opti(opti: Any) -> tuple[Any, dict[str, Any], float]:
    """Solve a CasADi Opti problem without letting CasADi raise.

    Returns (solution or None when IPOPT did not succeed, IPOPT's stats, wall time [s]);
    callers turn a failure into their own error naming stats["return_status"].
    """
    import time

    start = time.perf_counter()
    try:
        sol = opti.solve()
    except RuntimeError:
        sol = None
    elapsed = time.perf_counter() - start
    stats = dict(opti.stats())
    if not stats.get("success", False):
        sol = None
    return sol, stats, elapsed


PROVIDERS: dict[str, type[DynamicsProvider]] = {"graph": RK4Graph, "compiled": CompiledStep}


def provider(robot: RobotModel, name: str = "graph", substeps: int = 1) -> DynamicsProvider:
    """The dynamics provider ``name`` for ``robot``; an unknown name lists the known ones."""
    try:
        cls = PROVIDERS[name]
    except KeyError:
        raise OptimalControlError(f"unknown dynamics provider {name!r}; known: {', '.join(PROVIDERS)}") from None
    return cls(robot, substeps)  # type: ignore[call-arg]


@dataclass(frozen=True)
class Limits:
    """Box limits of an optimal-control problem, per joint (n,).

    lower, upper: joint positions [rad or m] (infinite: unbounded); velocity: |qd| bound
    [rad/s or m/s]; effort: |tau| bound [N m or N]. ``defaulted`` names the fields where the
    model had an infinite limit and a default was put in.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    defaulted: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.lower)
        for name in ("lower", "upper", "velocity", "effort"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (n,):
                raise OptimalControlError(f"limits.{name}: expected shape ({n},), got {v.shape}")
            if np.any(np.isnan(v)):
                raise OptimalControlError(f"limits.{name}: must not contain NaN, got {v}")
            object.__setattr__(self, name, v)
        bad = np.flatnonzero(~(self.lower < self.upper))
        if bad.size:
            raise OptimalControlError(f"limits: lower must be < upper; joint(s) {', '.join(str(j + 1) for j in bad)} "
                                      f"have lower {self.lower[bad]} and upper {self.upper[bad]}")
        for name in ("velocity", "effort"):
            v = getattr(self, name)
            if np.any(~(v > 0)):
                raise OptimalControlError(f"limits.{name}: must be > 0 (use inf for none), got {v}")

    @classmethod
    def from_robot(cls, robot: RobotModel, default_velocity: float = 3.0,
                   default_effort: float = 50.0) -> "Limits":
        """The model's limits; infinite velocity [rad/s] and effort [N m] limits get the defaults."""
        n = int(robot.n)

        def get(attr: str, fill: float) -> np.ndarray:
            v = getattr(robot, attr, None)
            return np.full(n, fill) if v is None else np.array(v, dtype=float)

        vel, eff = get("velocity_limit", np.inf), get("effort_limit", np.inf)
        defaulted = []
        for name, v, d in (("velocity", vel, default_velocity), ("effort", eff, default_effort)):
            if not (d > 0 and math.isfinite(d)):
                raise OptimalControlError(f"default {name} limit: expected a positive finite number, got {d}")
            if np.any(np.isinf(v)):
                v[np.isinf(v)] = d
                defaulted.append(name)
        return cls(get("lower", -np.inf), get("upper", np.inf), vel, eff, tuple(defaulted))

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (infinite entries as None)."""
        def lst(v: np.ndarray) -> list[float | None]:
            return [None if not math.isfinite(x) else float(x) for x in v]
        return {"lower": lst(self.lower), "upper": lst(self.upper), "velocity": lst(self.velocity),
                "effort": lst(self.effort), "defaulted": list(self.defaulted)}

"""Point-to-point trajectory optimisation: rest to rest, minimum torque or minimum time.

Direct multiple shooting on the same discrete dynamics as the MPC
(controllers/discrete.py): N intervals of dt = T/N [s], torques U (n x N) held over each
interval, states X = [q; qd] (2n x N+1) with X[:, k+1] = F(X[:, k], U[:, k], dt),
X[:, 0] = (q_start, 0), X[:, N] = (q_goal, 0), and the box limits of the model.

- min-torque: T fixed; minimise sum_k dt |u_k|^2.
- min-time: T free in (0, T_max]; minimise T (+ a 1e-6 torque regulariser that makes the
  torques unique along the bang-bang arcs); needs finite effort limits (Limits supplies
  defaults).

The answer is checked by simulating the optimised torques open loop on the plant
(TorquePlant, RK4 with ``check_substeps`` per interval): ``final_error`` is what a user
would see, not the optimiser's own residual.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import RobotModel
from .discrete import Limits, OptimalControlError, provider, solve_opti
from .mpc import MPCSolveError, default_start, ipopt_options

__all__ = ["TrajoptOptions", "TrajoptResult", "optimise", "default_goal", "MODES"]

MODES = ("min-torque", "min-time")


@dataclass(frozen=True)
class TrajoptOptions:
    """mode: "min-torque" or "min-time"; intervals: N; duration: T [s] (min-torque) or the
    initial guess of T (min-time); max_duration [s]: upper bound of T in min-time;
    substeps: RK4 steps per interval in the model; check_substeps: in the plant check.
    provider, expand, jit, max_iter, tol: as for MPCOptions.
    """

    mode: str = "min-torque"
    intervals: int = 40
    duration: float = 1.0
    max_duration: float = 10.0
    substeps: int = 4
    check_substeps: int = 20
    provider: str = "graph"
    expand: bool = True
    jit: bool = False
    max_iter: int = 500
    tol: float = 1e-8

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise OptimalControlError(f"mode: expected one of {', '.join(MODES)}, got {self.mode!r}")
        for name in ("intervals", "substeps", "check_substeps", "max_iter"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise OptimalControlError(f"{name}: expected an integer >= 1, got {v}")
        for name in ("duration", "max_duration", "tol"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise OptimalControlError(f"{name}: expected a positive finite number, got {v}")
        if self.mode == "min-time" and self.duration > self.max_duration:
            raise OptimalControlError(f"duration (the guess, {self.duration} s) must be <= max_duration "
                                      f"({self.max_duration} s)")


@dataclass(frozen=True)
class TrajoptResult:
    """The optimised trajectory and its check on the plant.

    t (N+1,) [s]; X (2n x N+1) optimised states; U (n x N) torques [N m]; duration T [s];
    simulated (2n x N+1): the plant's states under U; final_error: |x_sim(T) - x_goal|
    (2-norm over [q; qd]); final_position_error: max |q_sim(T) - q_goal| [rad or m];
    cost: the objective; status, iterations, solve_time [s]: IPOPT's.
    """

    robot: str
    options: TrajoptOptions
    limits: Limits
    q_start: np.ndarray
    q_goal: np.ndarray
    t: np.ndarray
    X: np.ndarray
    U: np.ndarray
    duration: float
    simulated: np.ndarray
    cost: float
    status: str
    iterations: int
    solve_time: float

    @property
    def final_error(self) -> float:
        n = len(self.q_goal)
        goal = np.concatenate((self.q_goal, np.zeros(n)))
        return float(np.linalg.norm(self.simulated[:, -1] - goal))

    @property
    def final_position_error(self) -> float:
        n = len(self.q_goal)
        return float(np.max(np.abs(self.simulated[:n, -1] - self.q_goal)))

    def metrics(self) -> dict[str, object]:
        """JSON-ready summary."""
        n = len(self.q_goal)
        return {"robot": self.robot, "mode": self.options.mode, "intervals": self.options.intervals,
                "duration_s": self.duration, "cost": self.cost, "status": self.status,
                "iterations": self.iterations, "solve_time_s": self.solve_time,
                "q_start": self.q_start.tolist(), "q_goal": self.q_goal.tolist(),
                "final_state_error": self.final_error, "final_position_error": self.final_position_error,
                "final_velocity_error": float(np.max(np.abs(self.simulated[n:, -1]))),
                "max_torque_over_limit": float(np.max(np.abs(self.U) / self.limits.effort[:, None])),
                "limits": self.limits.as_dict(), "provider": self.options.provider,
                "check": f"torques simulated open loop on TorquePlant, {self.options.check_substeps} "
                         f"RK4 substeps per interval"}


def default_goal(robot: RobotModel, q_start: np.ndarray, move: float = 0.6) -> np.ndarray:
    """q_start moved by +-``move`` [rad or m] per joint (alternating), kept 5 % inside finite limits."""
    n = int(robot.n)
    lo = np.asarray(getattr(robot, "lower", np.full(n, -np.inf)), dtype=float)
    hi = np.asarray(getattr(robot, "upper", np.full(n, np.inf)), dtype=float)
    margin = np.where(np.isfinite(hi - lo), 0.05 * (hi - lo), 0.0)
    sign = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    return np.clip(np.asarray(q_start, dtype=float) + sign * move, lo + margin, hi - margin)


def _check_inside(q: np.ndarray, limits: Limits, what: str) -> None:
    bad = np.flatnonzero((q < limits.lower) | (q > limits.upper))
    if bad.size:
        j = int(bad[0])
        raise OptimalControlError(f"{what}: joint {j + 1} at {q[j]:.4f} is outside its limits "
                                  f"[{limits.lower[j]}, {limits.upper[j]}]")


def optimise(robot: RobotModel, q_start: np.ndarray | None = None, q_goal: np.ndarray | None = None,
             options: TrajoptOptions = TrajoptOptions(), limits: Limits | None = None) -> TrajoptResult:
    """Optimise a rest-to-rest move from q_start to q_goal and check it on the plant.

    Defaults: q_start = default_start(robot), q_goal = default_goal(robot, q_start).
    Raises MPCSolveError (an OptimalControlError) naming IPOPT's status when it fails.
    """
    import casadi as ca

    n, N, o = int(robot.n), options.intervals, options
    L = Limits.from_robot(robot) if limits is None else limits
    qa = default_start(robot) if q_start is None else np.array(q_start, dtype=float)
    qb = default_goal(robot, qa) if q_goal is None else np.array(q_goal, dtype=float)
    for q, what in ((qa, "q_start"), (qb, "q_goal")):
        if q.shape != (n,) or not np.all(np.isfinite(q)):
            raise OptimalControlError(f"{what}: expected {n} finite numbers, got {q}")
        _check_inside(q, L, what)
    dyn = provider(robot, o.provider, o.substeps)
    opti = ca.Opti()
    X, U = opti.variable(2 * n, N + 1), opti.variable(n, N)
    T = opti.variable() if o.mode == "min-time" else o.duration
    dt = T / N
    for k in range(N):
        opti.subject_to(X[:, k + 1] == dyn.step(X[:, k], U[:, k], dt))
    opti.subject_to(X[:, 0] == np.concatenate((qa, np.zeros(n))))
    opti.subject_to(X[:, N] == np.concatenate((qb, np.zeros(n))))
    for j in range(n):
        opti.subject_to(opti.bounded(-L.effort[j], U[j, :], L.effort[j]))
        opti.subject_to(opti.bounded(-L.velocity[j], X[n + j, :], L.velocity[j]))
        if math.isfinite(L.lower[j]) or math.isfinite(L.upper[j]):
            opti.subject_to(opti.bounded(L.lower[j], X[j, :], L.upper[j]))
    effort = dt * ca.sumsqr(U)
    if o.mode == "min-time":
        opti.subject_to(opti.bounded(1e-3, T, o.max_duration))
        opti.set_initial(T, o.duration)
        opti.minimize(T + 1e-6 * effort)
    else:
        opti.minimize(effort)
    s = np.linspace(0.0, 1.0, N + 1)
    opti.set_initial(X[:n, :], qa[:, None] + (qb - qa)[:, None] * s[None, :])
    opti.set_initial(U, np.tile(np.asarray(robot.G(0.5 * (qa + qb)), dtype=float)[:, None], (1, N)))
    plugin, solver = ipopt_options(o.max_iter, o.tol, dyn.exact_hessian, o.expand and dyn.expandable, o.jit)
    opti.solver("ipopt", plugin, solver)
    sol, stats, elapsed = solve_opti(opti)
    status = str(stats.get("return_status", "unknown"))
    if sol is None:
        raise MPCSolveError(f"trajopt ({o.mode}) on {getattr(robot, 'name', 'robot')}: IPOPT failed with "
                            f"status {status} (start {qa.round(4).tolist()}, goal {qb.round(4).tolist()}, "
                            f"|tau| <= {L.effort.tolist()} N m, |qd| <= {L.velocity.tolist()} rad/s)", status)
    Xv = np.array(sol.value(X)).reshape(2 * n, N + 1)
    Uv = np.array(sol.value(U)).reshape(n, N)
    Tv = float(sol.value(T)) if o.mode == "min-time" else float(o.duration)
    sim = simulate_torques(robot, qa, Uv, Tv / N, o.check_substeps)
    return TrajoptResult(str(robot.name), o, L, qa, qb, np.linspace(0.0, Tv, N + 1), Xv, Uv, Tv, sim,
                         float(sol.value(opti.f)), status, int(stats.get("iter_count", -1)), elapsed)


def simulate_torques(robot: RobotModel, q0: np.ndarray, U: np.ndarray, dt: float, substeps: int) -> np.ndarray:
    """States (2n x N+1) of the plant from rest at q0 under piecewise-constant torques U (n x N)."""
    from .simulation import TorquePlant

    plant = TorquePlant(robot)
    q, qd = np.array(q0, dtype=float), np.zeros(len(q0))
    out = [np.concatenate((q, qd))]
    for k in range(U.shape[1]):
        for _ in range(substeps):
            q, qd = plant.step(q, qd, U[:, k], dt / substeps)
        out.append(np.concatenate((q, qd)))
    return np.array(out).T

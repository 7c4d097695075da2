"""Receding-horizon tracking of a tip path: CasADi Opti + IPOPT, multiple shooting on RK4.

Decision variables over a horizon of N steps of dt [s]: states X = [q; qd] (2n x N+1) and
torques U (n x N), with X[:, 0] = x0 and X[:, k+1] = F(X[:, k], U[:, k], dt) from a
:class:`~controllers.discrete.DynamicsProvider`. Cost, with p(q) the tip position from
``robot.casadi("fk")`` and v = J_v(q) qd its velocity from ``robot.casadi("J")``:

    sum_k  w_position |p_k - p_ref,k|^2 + w_velocity |v_k - v_ref,k|^2
           + w_effort |u_k - G(q_k)|^2                      (effort beyond gravity, k < N)
    + w_terminal (w_position |p_N - p_ref,N|^2 + w_velocity |v_N - v_ref,N|^2)

subject to |u| <= effort, |qd| <= velocity and lower <= q <= upper at k = 1..N
(:class:`~controllers.discrete.Limits`). ``solve`` is a pure function of (x0, reference,
guess); :meth:`MPCSolution.shifted` gives the warm start of the next tick.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .base import RobotModel
from .discrete import DynamicsProvider, Limits, OptimalControlError, provider, solve_opti

__all__ = ["MPCOptions", "MPCSolution", "MPCSolveError", "TrackingMPC", "ipopt_options"]


class MPCSolveError(OptimalControlError):
    """IPOPT did not solve the problem (infeasible limits, iteration limit, ...)."""

    def __init__(self, message: str, status: str):
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class MPCOptions:
    """Horizon, weights and solver settings of :class:`TrackingMPC`.

    horizon: N steps; dt: step [s] (also the control period); substeps: RK4 steps per dt
    in the prediction model. Weights: w_position [1/m^2], w_velocity [s^2/m^2], w_effort
    [1/(N m)^2], w_terminal (factor on the last stage). provider: "graph" or "compiled"
    (see controllers/discrete.py). expand: let CasADi expand the NLP into one SX graph;
    jit: compile the NLP's functions (and their derivatives) to C with CasADi's code
    generator and gcc before solving. max_iter, tol: IPOPT's. warm_start_duals: also reuse
    the multipliers of the previous solution (IPOPT warm_start_init_point).
    """

    horizon: int = 20
    dt: float = 0.02
    substeps: int = 1
    w_position: float = 1e4
    w_velocity: float = 1e1
    w_effort: float = 1e-3
    w_terminal: float = 10.0
    provider: str = "graph"
    expand: bool = True
    jit: bool = False
    max_iter: int = 100
    tol: float = 1e-6
    warm_start_duals: bool = False

    def __post_init__(self) -> None:
        if int(self.horizon) != self.horizon or self.horizon < 1:
            raise OptimalControlError(f"horizon: expected an integer >= 1, got {self.horizon}")
        if int(self.max_iter) != self.max_iter or self.max_iter < 1:
            raise OptimalControlError(f"max_iter: expected an integer >= 1, got {self.max_iter}")
        for name in ("dt", "tol"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise OptimalControlError(f"{name}: expected a positive finite number, got {v}")
        for name in ("w_position", "w_velocity", "w_effort", "w_terminal"):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise OptimalControlError(f"{name}: expected a finite number >= 0, got {v}")


def ipopt_options(max_iter: int, tol: float, exact_hessian: bool = True, expand: bool = True,
                  jit: bool = False, warm_start: bool = False) -> tuple[dict[str, Any], dict[str, Any]]:
    """(CasADi plugin options, IPOPT options): silent, deterministic, bounded in iterations."""
    plugin: dict[str, Any] = {"expand": expand, "print_time": False, "error_on_fail": False}
    if jit:
        plugin.update({"jit": True, "compiler": "shell",
                       "jit_options": {"flags": ["-O2"], "verbose": False}})
    solver: dict[str, Any] = {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": float(tol),
                              "linear_solver": "mumps"}
    if not exact_hessian:
        solver["hessian_approximation"] = "limited-memory"
    if warm_start:
        solver.update({"warm_start_init_point": "yes", "mu_init": 1e-4})
    return plugin, solver


@dataclass(frozen=True)
class MPCSolution:
    """One solve: X (2n x N+1) states, U (n x N) torques [N m], u0 = U[:, 0].

    solve_time [s]: wall time of the whole call (including CasADi's own overhead);
    eval_time [s]: CPU time CasADi spent evaluating the NLP's functions and derivatives
    (IPOPT's t_proc_nlp_* summed: what compiled derivatives speed up); iterations: IPOPT's; status: IPOPT's return status; lam_g: constraint multipliers.
    """

    X: np.ndarray
    U: np.ndarray
    solve_time: float
    eval_time: float
    iterations: int
    status: str
    lam_g: np.ndarray = field(repr=False)

    @property
    def u0(self) -> np.ndarray:
        return self.U[:, 0].copy()

    def shifted(self) -> "MPCSolution":
        """The warm start of the next tick: everything one step earlier, the last step repeated."""
        X = np.hstack((self.X[:, 1:], self.X[:, -1:]))
        U = np.hstack((self.U[:, 1:], self.U[:, -1:]))
        return MPCSolution(X, U, 0.0, 0.0, 0, "guess", self.lam_g)


class TrackingMPC:
    """The tip-path tracking problem of one robot, built once and solved at every tick."""

    def __init__(self, robot: RobotModel, options: MPCOptions = MPCOptions(), limits: Limits | None = None,
                 dynamics: DynamicsProvider | None = None) -> None:
        import casadi as ca

        self.robot, self.options = robot, options
        self.n = n = int(robot.n)
        self.limits = Limits.from_robot(robot) if limits is None else limits
        if len(self.limits.lower) != n:
            raise OptimalControlError(f"limits: expected {n} joints, got {len(self.limits.lower)}")
        self.dynamics = dynamics or provider(robot, options.provider, options.substeps)
        N, o = options.horizon, options
        opti = ca.Opti()
        X, U = opti.variable(2 * n, N + 1), opti.variable(n, N)
        x0, P, V = opti.parameter(2 * n), opti.parameter(3, N + 1), opti.parameter(3, N + 1)
        fk, J, G = robot.casadi("fk"), robot.casadi("J"), robot.casadi("G")
        F = self.dynamics.step
        opti.subject_to(X[:, 0] == x0)
        cost = 0
        for k in range(N + 1):
            q, qd = X[:n, k], X[n:, k]
            p = fk(q)[:3, 3]
            v = ca.mtimes(J(q)[:3, :], qd)
            stage = o.w_position * ca.sumsqr(p - P[:, k]) + o.w_velocity * ca.sumsqr(v - V[:, k])
            if k == N:
                cost += o.w_terminal * stage
                break
            cost += stage + o.w_effort * ca.sumsqr(U[:, k] - G(q))
            opti.subject_to(X[:, k + 1] == F(X[:, k], U[:, k], o.dt))
        self._bounds(opti, X, U)
        opti.minimize(cost)
        plugin, solver = ipopt_options(o.max_iter, o.tol, self.dynamics.exact_hessian,
                                       o.expand and self.dynamics.expandable, o.jit,
                                       o.warm_start_duals)
        opti.solver("ipopt", plugin, solver)
        self._opti, self._X, self._U, self._x0, self._P, self._V = opti, X, U, x0, P, V

    def _bounds(self, opti: Any, X: Any, U: Any) -> None:
        n, L = self.n, self.limits
        for j in range(n):
            opti.subject_to(opti.bounded(-L.effort[j], U[j, :], L.effort[j]))
            opti.subject_to(opti.bounded(-L.velocity[j], X[n + j, 1:], L.velocity[j]))
            if math.isfinite(L.lower[j]) or math.isfinite(L.upper[j]):
                opti.subject_to(opti.bounded(L.lower[j], X[j, 1:], L.upper[j]))

    def initial_guess(self, x0: np.ndarray) -> MPCSolution:
        """A cold start: the state held at x0 with gravity-compensating torques."""
        n, N = self.n, self.options.horizon
        x0 = np.asarray(x0, dtype=float)
        g = np.clip(np.asarray(self.robot.G(x0[:n]), dtype=float), -self.limits.effort, self.limits.effort)
        return MPCSolution(np.tile(x0[:, None], (1, N + 1)), np.tile(g[:, None], (1, N)), 0.0, 0.0, 0, "guess",
                           np.zeros(0))

    def solve(self, x0: np.ndarray, p_ref: np.ndarray, v_ref: np.ndarray,
              guess: MPCSolution | None = None) -> MPCSolution:
        """Solve from state x0 (2n,) for tip positions p_ref [m] and velocities v_ref [m/s] (3 x N+1).

        Raises MPCSolveError naming IPOPT's status when the solve fails.
        """
        n, N = self.n, self.options.horizon
        x0 = np.asarray(x0, dtype=float)
        p_ref, v_ref = np.asarray(p_ref, dtype=float), np.asarray(v_ref, dtype=float)
        if x0.shape != (2 * n,) or p_ref.shape != (3, N + 1) or v_ref.shape != (3, N + 1):
            raise OptimalControlError(f"solve: expected x0 ({2 * n},) and references (3, {N + 1}); got "
                                      f"{x0.shape}, {p_ref.shape}, {v_ref.shape}")
        guess = self.initial_guess(x0) if guess is None else guess
        opti = self._opti
        opti.set_value(self._x0, x0)
        opti.set_value(self._P, p_ref)
        opti.set_value(self._V, v_ref)
        opti.set_initial(self._X, guess.X)
        opti.set_initial(self._U, guess.U)
        if self.options.warm_start_duals and guess.lam_g.size:
            opti.set_initial(opti.lam_g, guess.lam_g)
        sol, stats, elapsed = solve_opti(opti)
        status = str(stats.get("return_status", "unknown"))
        if sol is None:
            raise MPCSolveError(self._failure(status, x0), status)
        return MPCSolution(np.array(sol.value(self._X)).reshape(2 * n, N + 1),
                           np.array(sol.value(self._U)).reshape(n, N), elapsed,
                           float(sum(v for k, v in stats.items() if k.startswith("t_proc_nlp"))),
                           int(stats.get("iter_count", -1)), status, np.array(sol.value(opti.lam_g)).ravel())

    def _failure(self, status: str, x0: np.ndarray) -> str:
        n, L = self.n, self.limits
        hint = ""
        if "Infeasible" in status or "Restoration" in status:
            hint = (f"; the limits cannot all hold from this state (|tau| <= {L.effort.tolist()} N m, "
                    f"|qd| <= {L.velocity.tolist()} rad/s, q in [{L.lower.tolist()}, {L.upper.tolist()}]; "
                    f"state q = {x0[:n].round(4).tolist()}, qd = {x0[n:].round(4).tolist()})")
        elif "Maximum_Iterations" in status:
            hint = f"; raise max_iter (now {self.options.max_iter}) or shorten the horizon"
        return f"MPC on {getattr(self.robot, 'name', 'robot')}: IPOPT failed with status {status}{hint}"


@dataclass(frozen=True)
class MPCRun:
    """A closed-loop run: K ticks of dt on the simulated arm.

    t (K+1,) [s]; q, qd (K+1, n) true states; tau (K, n) applied torques [N m]; tip,
    tip_ref (K+1, 3) true and desired tip positions [m]; solve_time, eval_time (K,) [s]
    (see MPCSolution); iterations (K,); setup_time [s]: the untimed first solve before the
    loop, which builds the solver (and compiles it with jit).
    """

    robot: str
    options: MPCOptions
    limits: Limits
    provider: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    tip: np.ndarray
    tip_ref: np.ndarray
    solve_time: np.ndarray
    eval_time: np.ndarray
    iterations: np.ndarray
    setup_time: float

    @property
    def tip_error(self) -> np.ndarray:
        """|tip - tip_ref| per tick [m] (K+1,)."""
        return np.linalg.norm(self.tip - self.tip_ref, axis=1)

    def metrics(self) -> dict[str, object]:
        """Tracking error [mm], solve time [ms], deadline fraction, limits use: JSON-ready."""
        e, st, o = 1000.0 * self.tip_error, 1000.0 * self.solve_time, self.options
        L = self.limits
        return {
            "robot": self.robot, "provider": self.provider, "horizon": o.horizon, "dt_s": o.dt,
            "steps": int(len(self.solve_time)), "expand": o.expand, "jit": o.jit,
            "rms_tip_error_mm": float(np.sqrt(np.mean(e ** 2))), "max_tip_error_mm": float(e.max()),
            "solve_time_median_ms": float(np.median(st)), "solve_time_max_ms": float(st.max()),
            "solve_time_mean_ms": float(st.mean()),
            "function_eval_cpu_median_ms": float(np.median(1000.0 * self.eval_time)),
            "fraction_met_period": float(np.mean(self.solve_time <= o.dt)),
            "ipopt_iterations_median": float(np.median(self.iterations)),
            "ipopt_iterations_max": int(self.iterations.max()),
            "max_torque_over_limit": float(np.max(np.abs(self.tau) / L.effort)),
            "max_velocity_over_limit": float(np.max(np.abs(self.qd) / L.velocity)),
            "setup_s": float(self.setup_time),
            "limits": L.as_dict(),
            "ipopt": {"max_iter": o.max_iter, "tol": o.tol, "print_level": 0},
            "solve_time_note": "wall time of each Opti.solve call (CasADi overhead included)",
        }


def default_start(robot: RobotModel) -> np.ndarray:
    """Mid-range of each joint with finite limits, 0.5 [rad or m] where a joint has none."""
    lo = np.asarray(getattr(robot, "lower", np.full(robot.n, -np.inf)), dtype=float)
    hi = np.asarray(getattr(robot, "upper", np.full(robot.n, np.inf)), dtype=float)
    finite = np.isfinite(lo) & np.isfinite(hi)
    return np.where(finite, 0.5 * (np.where(finite, lo, 0) + np.where(finite, hi, 0)), 0.5)


def circle_reference(robot: RobotModel, q0: np.ndarray, radius: float, duration: float) -> Any:
    """A circle of ``radius`` [m] through the tip at q0, one lap in ``duration`` [s].

    controllers/trajectories' Circle with its defaults: in the base x-y plane (horizontal for
    the spatial arms, the plane of motion of planar2), centre toward -x, triangular profile.
    """
    from .trajectories import Circle

    return Circle(np.asarray(robot.fk(q0), dtype=float), radius=radius, duration=duration)


def run_mpc(robot: RobotModel, steps: int = 100, options: MPCOptions = MPCOptions(), radius: float = 0.1,
            q0: np.ndarray | None = None, limits: Limits | None = None, plant_substeps: int = 4,
            lap: float | None = None, progress: Any = None) -> MPCRun:
    """Track a circle of ``radius`` [m] (one lap in ``lap`` [s], default steps * dt) on the simulated arm.

    The plant is controllers/simulation.py's TorquePlant (the compiled forward dynamics,
    RK4 with ``plant_substeps`` per tick); each tick solves the MPC from the true state,
    warm-started from the previous solution shifted, and applies its first torque.
    """
    from .simulation import TorquePlant

    if int(steps) != steps or steps < 1:
        raise OptimalControlError(f"steps: expected an integer >= 1, got {steps}")
    n, N, dt = int(robot.n), options.horizon, options.dt
    q = default_start(robot) if q0 is None else np.array(q0, dtype=float)
    if q.shape != (n,):
        raise OptimalControlError(f"q0: expected shape ({n},), got {q.shape}")
    mpc = TrackingMPC(robot, options, limits)
    ref = circle_reference(robot, q, radius, steps * dt if lap is None else lap)
    plant = TorquePlant(robot)
    qd = np.zeros(n)
    t = np.arange(steps + 1) * dt
    horizon_t = np.arange(N + 1) * dt

    def window(t0: float) -> tuple[np.ndarray, np.ndarray]:
        s = [ref.sample(t0 + h) for h in horizon_t]
        return np.array([x.position for x in s]).T, np.array([x.twist[:3] for x in s]).T

    qs, qds, taus, times, evals, iters = [q.copy()], [qd.copy()], [], [], [], []
    P, V = window(0.0)
    setup = time.perf_counter()
    mpc.solve(np.concatenate((q, qd)), P, V)      # builds the solver (and compiles it with jit)
    setup = time.perf_counter() - setup
    guess = None
    for k in range(steps):
        P, V = window(t[k])
        sol = mpc.solve(np.concatenate((q, qd)), P, V, guess)
        u = np.clip(sol.u0, -mpc.limits.effort, mpc.limits.effort)
        for _ in range(plant_substeps):
            q, qd = plant.step(q, qd, u, dt / plant_substeps)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            raise OptimalControlError(f"MPC on {robot.name}: the plant state became non-finite at t = {t[k + 1]:.3f} s")
        qs.append(q.copy()), qds.append(qd.copy()), taus.append(u), times.append(sol.solve_time)
        iters.append(sol.iterations), evals.append(sol.eval_time)
        guess = sol.shifted()
        if progress is not None and (k + 1) % max(1, steps // 10) == 0:
            print(f"  mpc: step {k + 1}/{steps}, solve {1000 * sol.solve_time:.1f} ms", file=progress)
    Q = np.array(qs)
    tip = np.array([np.asarray(robot.fk(x))[:3, 3] for x in Q])
    tip_ref = np.array([ref.sample(tk).position for tk in t])
    return MPCRun(str(robot.name), options, mpc.limits, mpc.dynamics.name, t, Q, np.array(qds), np.array(taus),
                  tip, tip_ref, np.array(times), np.array(evals), np.array(iters), setup)

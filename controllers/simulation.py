"""A simulated arm: the generated forward dynamics integrated in closed loop with a controller.

Torque controllers drive the rigid-body plant qdd = FD(q, qd, tau) (RK4 with sub-steps,
torque held constant over each control period). Velocity controllers drive a
velocity-controlled arm whose joint velocities follow the command, ideally or through a
first-order lag. Options add what makes a comparison realistic: torque and velocity
limits, seeded sensor noise, and an unmodelled payload the controller does not know about.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TextIO

import numpy as np

from .base import Controller, ControllerError, RobotModel
from .references import ReferenceSource

__all__ = ["SimulationError", "PlantOptions", "SimulationResult", "simulate", "TorquePlant"]


class SimulationError(ControllerError, RuntimeError):
    """The closed loop diverged (non-finite state) or was set up inconsistently."""


@dataclass(frozen=True)
class PlantOptions:
    """How the simulated arm behaves.

    rate: control rate [Hz]; substeps: RK4 steps per control period (torque plant).
    torque_limits / velocity_limits: clip commands to ``robot.effort_limit`` [N m] /
    ``robot.velocity_limit`` [rad/s] (infinite entries are no limit).
    payload: a point mass [kg] rigidly held at the tip frame's origin; the torque plant
    includes it, the controller's model does not (a velocity-controlled arm has an ideal
    inner loop, so there it has no effect; metrics.json says so in payload_applied). q_noise [rad], qd_noise [rad/s]: standard
    deviations of Gaussian noise on the measured state, drawn from ``seed``.
    velocity_lag: time constant [s] of the velocity loop of a velocity-controlled arm
    (0: the joint velocity equals the command at once).
    """

    rate: float = 1000.0
    substeps: int = 1
    torque_limits: bool = True
    velocity_limits: bool = True
    payload: float = 0.0
    q_noise: float = 0.0
    qd_noise: float = 0.0
    seed: int = 0
    velocity_lag: float = 0.0

    def __post_init__(self) -> None:
        for name in ("rate",):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise SimulationError(f"{name}: expected a positive finite number, got {getattr(self, name)}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise SimulationError(f"substeps: expected an integer >= 1, got {self.substeps}")
        for name in ("payload", "q_noise", "qd_noise", "velocity_lag"):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise SimulationError(f"{name}: expected a finite number >= 0, got {v}")


@dataclass(frozen=True)
class SimulationResult:
    """Everything logged at the control ticks (N of them, one per 1/rate).

    t (N,) [s]; q, qd (N, n): true joint state; command (N, n): what the controller sent
    after limits ([N m] for output "torque", [rad/s] for "velocity"); pose (N, 4, 4) and
    twist (N, 6): the true tip pose and [pdot; w]; pose_desired, twist_desired: the task
    reference; q_desired, qd_desired: the joint reference (None if the reference had none);
    saturated: ticks at which a limit clipped the command.
    """

    controller: str
    output: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    command: np.ndarray
    pose: np.ndarray
    twist: np.ndarray
    pose_desired: np.ndarray
    twist_desired: np.ndarray
    q_desired: np.ndarray | None
    qd_desired: np.ndarray | None
    saturated: int
    options: PlantOptions = field(default_factory=PlantOptions)


class TorquePlant:
    """The rigid-body arm: qdd from the generated forward dynamics, plus an optional payload.

    A payload of mass m at the tip origin adds, with Jv the position rows of J,
    M_p = m Jv^T Jv, gravity -m Jv^T g and velocity terms m Jv^T Jdot_v qd. They are solved
    together with the arm via the Woodbury identity on ``robot.forward_dynamics`` (so any
    armature and friction the model declares stay in): with A = M^-1 Jv^T (from FD
    differences, FD being affine in tau) and qdd0 = FD(q, qd, tau - m Jv^T (Jdot_v qd - g)),
    qdd = qdd0 - A (I/m + Jv A)^-1 Jv qdd0.
    """

    def __init__(self, robot: RobotModel, payload: float = 0.0):
        self.robot = robot
        self.payload = float(payload)
        self._g = np.asarray(getattr(robot, "gravity", (0.0, 0.0, -9.81)), dtype=float)
        self._fd = robot.forward_dynamics

    def accel(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations [rad/s^2] under torques tau [N m]."""
        if self.payload == 0.0:
            return self._fd(q, qd, tau)
        m = self.payload
        Jv = self.robot.J(q)[:3]
        Jdv = self.robot.Jdot(q, qd)[:3]
        qdd0 = self._fd(q, qd, tau - m * (Jv.T @ (Jdv @ qd - self._g)))
        base = self._fd(q, qd, np.zeros_like(tau))
        A = np.column_stack([self._fd(q, qd, Jv[k]) - base for k in range(3)])
        S = np.eye(3) / m + Jv @ A
        return qdd0 - A @ np.linalg.solve(S, Jv @ qdd0)

    def step(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One classical RK4 step of length h [s] with tau held constant."""
        f = self.accel
        a1 = f(q, qd, tau)
        q2, v2 = q + 0.5 * h * qd, qd + 0.5 * h * a1
        a2 = f(q2, v2, tau)
        q3, v3 = q + 0.5 * h * v2, qd + 0.5 * h * a2
        a3 = f(q3, v3, tau)
        q4, v4 = q + h * v3, qd + h * a3
        a4 = f(q4, v4, tau)
        return (q + (h / 6.0) * (qd + 2.0 * v2 + 2.0 * v3 + v4),
                qd + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4))


def _limit(robot: RobotModel, attr: str, n: int) -> np.ndarray:
    v = getattr(robot, attr, None)
    return np.full(n, np.inf) if v is None else np.asarray(v, dtype=float)


def simulate(robot: RobotModel, controller: Controller, reference: ReferenceSource, q0: np.ndarray,
             duration: float | None = None, qd0: np.ndarray | None = None,
             options: PlantOptions = PlantOptions(), progress: TextIO | None = None) -> SimulationResult:
    """Run ``controller`` on the simulated ``robot`` from (q0, qd0) for ``duration`` [s].

    duration defaults to the reference's. The plant is the rigid-body arm for torque
    controllers and the velocity-controlled arm for velocity controllers. The reference is
    read once per tick, in time order. ``progress`` (e.g. sys.stderr) receives a line
    every 10 % of the run. Raises SimulationError if the state stops being finite.
    """
    n = int(robot.n)
    q = np.array(q0, dtype=float)
    qd = np.zeros(n) if qd0 is None else np.array(qd0, dtype=float)
    if q.shape != (n,) or qd.shape != (n,):
        raise SimulationError(f"q0 and qd0: expected shape ({n},), got {q.shape} and {qd.shape}")
    T = reference.duration if duration is None else float(duration)
    dt = 1.0 / options.rate
    steps = int(round(T / dt))
    N = steps + 1
    torque = controller.output == "torque"
    if controller.output not in ("torque", "velocity"):
        raise SimulationError(f"controller output must be 'torque' or 'velocity', got {controller.output!r}")
    limit = _limit(robot, "effort_limit" if torque else "velocity_limit", n)
    use_limit = (options.torque_limits if torque else options.velocity_limits) and bool(np.any(np.isfinite(limit)))
    plant = TorquePlant(robot, options.payload) if torque else None
    h = dt / options.substeps
    lag = options.velocity_lag
    decay = math.exp(-dt / lag) if lag > 0 else 0.0
    rng = np.random.default_rng(options.seed)
    noisy = options.q_noise > 0 or options.qd_noise > 0

    t_log = np.arange(N) * dt
    q_log, qd_log, u_log = np.empty((N, n)), np.empty((N, n)), np.empty((N, n))
    pose_d, twist_d = np.full((N, 4, 4), np.nan), np.full((N, 6), np.nan)
    qdes, qddes = np.full((N, n), np.nan), np.full((N, n), np.nan)
    has_joint = False
    saturated = 0
    report_every = max(1, N // 10)

    for k in range(N):
        t = k * dt
        ref = reference.at(t)
        if noisy:
            qm = q + options.q_noise * rng.standard_normal(n)
            qdm = qd + options.qd_noise * rng.standard_normal(n)
        else:
            qm, qdm = q, qd
        u = np.asarray(controller.command(qm, qdm, ref), dtype=float)
        if use_limit:
            clipped = np.clip(u, -limit, limit)
            if not np.array_equal(clipped, u):
                saturated += 1
            u = clipped
        q_log[k], qd_log[k], u_log[k] = q, qd, u
        if ref.task is not None:
            pose_d[k], twist_d[k] = ref.task.pose, ref.task.twist
        if ref.joint is not None:
            has_joint = True
            qdes[k], qddes[k] = ref.joint.q, ref.joint.qd
        if progress is not None and k % report_every == 0:
            print(f"  {type(controller).__name__}: t = {t:6.2f} / {T:.2f} s", file=progress)
        if k == steps:
            break
        if torque:
            for _ in range(options.substeps):
                q, qd = plant.step(q, qd, u, h)
        elif lag > 0:
            # Exact solution of qd' = (u - qd)/lag over dt, u held.
            q = q + u * dt + (qd - u) * lag * (1.0 - decay)
            qd = u + (qd - u) * decay
        else:
            q = q + u * dt
            qd = u.copy()
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            raise SimulationError(f"{type(controller).__name__} on {getattr(robot, 'name', 'robot')}: "
                                  f"the state became non-finite at t = {t + dt:.4f} s")

    pose = np.array([robot.fk(x) for x in q_log])
    twist = np.array([robot.J(x) @ v for x, v in zip(q_log, qd_log)])
    return SimulationResult(
        controller=type(controller).__name__, output=controller.output, t=t_log, q=q_log, qd=qd_log,
        command=u_log, pose=pose, twist=twist, pose_desired=pose_d, twist_desired=twist_d,
        q_desired=qdes if has_joint else None, qd_desired=qddes if has_joint else None,
        saturated=saturated, options=options)


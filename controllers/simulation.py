"""A simulated arm: the generated dynamics integrated in closed loop with a controller.

Torque controllers drive the rigid-body plant qdd = FD(q, qd, tau) (RK4 with sub-steps,
torque held constant over each sub-step). Velocity controllers drive a velocity-controlled
arm: by default the same rigid-body plant behind an inner joint-velocity loop (a PI torque
loop with gravity compensation from the controller's model, see :class:`VelocityLoop`), so
payload, friction, model errors and torque limits act on them as on a real arm in velocity
mode; the kinematic loop (``velocity_loop="ideal"``, the joint velocity follows the command at
once or through a first-order lag) remains for studying the controllers' kinematics alone.

``plant="mujoco"`` (``--plant mujoco``, optional extra) replaces the rigid-body arm by MuJoCo's
simulation of the robot's URDF (:mod:`controllers.mujoco_plant`): physics the generator did
not write, with the same options.

What the plant does and the controller's model does not know (every one off by default):
a tip payload, a scaling of the rigid-body dynamics (``model_error``), extra joint friction,
a torque-command delay and a measurement delay in ticks, sensor noise, and limits.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass, field
from typing import TextIO

import numpy as np
from generator import joint_law

from .base import Controller, ControllerError, RobotModel, require_model
from .discrete import rk4_substeps
from .references import ReferenceSource

__all__ = ["SimulationError", "PlantOptions", "SimulationResult", "simulate", "TorquePlant", "VelocityLoop",
           "VELOCITY_LOOPS", "PLANTS"]

VELOCITY_LOOPS = ("arm", "ideal")
PLANTS = ("builtin", "mujoco")
INNER_RATE = 1000.0  # [Hz] the inner velocity loop runs at least this fast, whatever the control rate


class SimulationError(ControllerError, RuntimeError):
    """The closed loop diverged (non-finite state) or was set up inconsistently."""


@dataclass(frozen=True)
class PlantOptions:
    """How the simulated arm behaves (all of it goes to metrics.json, see :meth:`as_dict`).

    rate: control rate [Hz]; substeps: integration (and inner velocity loop) steps per
    control period. torque_limits / velocity_limits: clip torques to ``robot.effort_limit``
    [N m] / velocity commands to ``robot.velocity_limit`` [rad/s] (infinite entries: no limit).
    payload: a point mass [kg] rigidly held at the tip frame's origin, unknown to the controller.
    model_error: the plant's rigid-body dynamics are the model's times (1 + delta), delta drawn
    uniformly in [-model_error, model_error] from ``seed`` (every link mass and inertia scaled
    alike, centres of mass unchanged; the exact draw is in :meth:`model_scale`).
    viscous_error [N m s/rad], coulomb_error [N m]: joint friction the plant has on every
    joint in addition to the model's.
    command_delay, measurement_delay: ticks by which the command reaches the arm late and by
    which the controller sees an old state.
    q_noise [rad], qd_noise [rad/s]: standard deviations of Gaussian noise on the measured
    state, drawn from ``seed``.
    plant_model: a robot name or description file whose generated model is the plant (same
    joints as the controller's model, other parameters); None: the controller's model.
    velocity_loop: "arm" (an inner PI joint-velocity loop on the rigid-body plant, closed-loop
    bandwidth ``velocity_bandwidth`` [Hz]) or "ideal" (joint velocity = command, or a first
    order lag of time constant ``velocity_lag`` [s]); only velocity controllers use it.
    plant: "builtin" (the generated dynamics integrated with RK4, :class:`TorquePlant`) or
    "mujoco" (MuJoCo on the robot's URDF with its RK4, :class:`controllers.mujoco_plant.MujocoPlant`;
    needs the optional mujoco package). The kinematic velocity loop has no plant and ignores it.
    """

    rate: float = 1000.0
    substeps: int = 1
    torque_limits: bool = True
    velocity_limits: bool = True
    payload: float = 0.0
    model_error: float = 0.0
    viscous_error: float = 0.0
    coulomb_error: float = 0.0
    command_delay: int = 0
    measurement_delay: int = 0
    q_noise: float = 0.0
    qd_noise: float = 0.0
    seed: int = 0
    velocity_loop: str = "arm"
    velocity_bandwidth: float = 10.0
    velocity_lag: float = 0.0
    plant_model: str | None = None
    plant: str = "builtin"

    def __post_init__(self) -> None:
        for name in ("rate", "velocity_bandwidth"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise SimulationError(f"{name}: expected a positive finite number, got {v}")
        for name in ("substeps",):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise SimulationError(f"{name}: expected an integer >= 1, got {v}")
        for name in ("command_delay", "measurement_delay"):
            v = getattr(self, name)
            if int(v) != v or v < 0:
                raise SimulationError(f"{name}: expected an integer number of ticks >= 0, got {v}")
        for name in ("payload", "model_error", "viscous_error", "coulomb_error", "q_noise", "qd_noise", "velocity_lag"):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise SimulationError(f"{name}: expected a finite number >= 0, got {v}")
        if self.model_error >= 1.0:
            raise SimulationError(f"model_error: expected a fraction < 1, got {self.model_error}")
        if self.plant not in PLANTS:
            raise SimulationError(f"plant: expected one of {', '.join(PLANTS)}, got {self.plant!r}")
        if self.velocity_loop not in VELOCITY_LOOPS:
            raise SimulationError(f"velocity_loop: expected one of {', '.join(VELOCITY_LOOPS)}, got {self.velocity_loop!r}")
        if self.velocity_lag > 0 and self.velocity_loop != "ideal":
            raise SimulationError("velocity_lag: a first-order lag is the 'ideal' velocity loop's; "
                                  "pass velocity_loop='ideal' with it (the 'arm' loop has velocity_bandwidth)")

    def model_scale(self) -> float:
        """1 + delta: the factor on the plant's rigid-body dynamics (1.0 without model_error)."""
        if self.model_error == 0.0:
            return 1.0
        return 1.0 + float(np.random.default_rng([self.seed, 13]).uniform(-self.model_error, self.model_error))

    def as_dict(self) -> dict[str, object]:
        """Every option, plus the drawn model_scale, for metrics.json."""
        return {**asdict(self), "model_scale": self.model_scale()}

    def describe(self, output: str | None = None) -> str:
        """A short line for figure and table titles: the options that differ from an exact,
        ideal plant. ``output`` ("torque"/"velocity") adds the velocity loop when it applies."""
        parts = [f"{self.rate:g} Hz"] + (["MuJoCo plant"] if self.plant == "mujoco" else [])
        if output != "torque":
            parts.append(f"velocity loop {self.velocity_bandwidth:g} Hz" if self.velocity_loop == "arm"
                         else ("ideal velocity loop" + (f", lag {self.velocity_lag:g} s" if self.velocity_lag else "")))
        parts.append(f"payload {self.payload:g} kg" if self.payload else "no payload")
        if self.plant_model is not None:
            parts.append(f"plant model {self.plant_model}")
        parts.append(f"model error {self.model_error:g} (x{self.model_scale():.3f})" if self.model_error
                     else ("exact model" if self.plant_model is None else ""))
        if self.viscous_error or self.coulomb_error:
            parts.append(f"extra friction {self.viscous_error:g} N m s/rad, {self.coulomb_error:g} N m")
        if self.command_delay or self.measurement_delay:
            parts.append(f"delays {self.command_delay}/{self.measurement_delay} ticks (command/measurement)")
        if self.q_noise or self.qd_noise:
            parts.append(f"noise {self.q_noise:g} rad, {self.qd_noise:g} rad/s")
        if not self.torque_limits:
            parts.append("no torque limits")
        return ", ".join(p for p in parts if p)


@dataclass(frozen=True)
class SimulationResult:
    """Everything logged at the control ticks (N of them, one per 1/rate).

    t (N,) [s]; q, qd (N, n): true joint state; command (N, n): what the controller sent
    after limits ([N m] for output "torque", [rad/s] for "velocity"); torque (N, n): the joint
    torque applied at the tick [N m] (the delayed command of a torque controller, the inner
    loop's torque for a velocity controller; NaN for the ideal velocity loop); pose (N, 4, 4)
    and twist (N, 6): the true tip pose and [pdot; w]; pose_desired, twist_desired: the task
    reference; q_desired, qd_desired: the joint reference (None if the reference had none);
    saturated: ticks at which a limit clipped the command or the inner loop's torque;
    diverged_at: the time [s] the run was stopped because the joint error exceeded the
    divergence limit (None if it was not).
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
    torque: np.ndarray | None = None
    diverged_at: float | None = None

    def series(self) -> dict[str, np.ndarray]:
        """The time series as named arrays (for an NPZ file): t, q, qd, command, torque,
        pose, pose_desired, twist, twist_desired and, when present, q_desired, qd_desired."""
        out = {"t": self.t, "q": self.q, "qd": self.qd, "command": self.command, "pose": self.pose,
               "pose_desired": self.pose_desired, "twist": self.twist, "twist_desired": self.twist_desired}
        if self.torque is not None:
            out["torque"] = self.torque
        if self.q_desired is not None and self.qd_desired is not None:
            out["q_desired"], out["qd_desired"] = self.q_desired, self.qd_desired
        return out


class TorquePlant:
    """The rigid-body arm the controller drives: the model's dynamics plus what it does not know.

    Without payload, scale or extra friction, qdd = robot.forward_dynamics(q, qd, tau) (the
    generated function). Otherwise the equation of motion is assembled from the generated
    terms and the joint law (:mod:`generator.joint_law`):
    (s M + diag(armature) + m Jv^T Jv) qdd = tau - s (C qd + G) - friction(qd) - m Jv^T (Jdot_v qd - g),
    with s = ``scale`` (model error), a point payload of mass m at the tip origin (Jv the
    position rows of J), and the model's viscous/Coulomb friction plus ``extra_viscous`` and
    ``extra_coulomb`` on every joint.
    """

    def __init__(self, robot: RobotModel, payload: float = 0.0, scale: float = 1.0,
                 extra_viscous: float = 0.0, extra_coulomb: float = 0.0):
        self.robot = require_model(robot)
        self.payload, self.scale = float(payload), float(scale)
        n = int(robot.n)
        self._g = np.asarray(robot.gravity, dtype=float)
        self._armature = np.asarray(robot.armature, dtype=float)
        self._viscous = np.asarray(robot.viscous, dtype=float) + extra_viscous * np.ones(n)
        self._coulomb = np.asarray(robot.coulomb, dtype=float) + extra_coulomb * np.ones(n)
        self.exact = self.payload == 0.0 and self.scale == 1.0 and extra_viscous == 0.0 and extra_coulomb == 0.0
        self._fd = robot.forward_dynamics

    def accel(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations [rad/s^2] (n,) under torques tau [N m] (n,)."""
        if self.exact:
            return self._fd(q, qd, tau)
        r = self.robot
        A = self.scale * np.asarray(r.M(q)) + np.diag(self._armature)
        rhs = joint_law.forward_dynamics_rhs(tau, self.scale * (r.C(q, qd) @ qd + r.G(q)), qd,
                                             self._viscous, self._coulomb, np.sign)
        if self.payload > 0.0:
            m = self.payload
            Jv = r.J(q)[:3]
            A = A + m * (Jv.T @ Jv)
            rhs = rhs - m * (Jv.T @ (r.Jdot(q, qd)[:3] @ qd - self._g))
        return np.linalg.solve(A, rhs)

    def step(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One classical RK4 step of length h [s] with tau held constant."""
        return rk4_substeps(self.accel, q, qd, tau, h, 1)


class VelocityLoop:
    """The inner joint-velocity loop of a velocity-controlled arm, a digital PI torque loop:

        tau = G_model(q) + Kd (u - qd) + Ki z,   z = integral of (u - qd) dt,

    updated at every integration step, at least :data:`INNER_RATE` (1 kHz) whatever the outer
    control rate (a joint controller's loop is faster than the arm's command interface), and
    clipped to the effort limits when ``limit`` is given. Per joint, Kd = 2 w m_i and Ki = w^2 m_i with m_i the diagonal of M(q0) +
    diag(armature) of the controller's model and w = 2 pi ``bandwidth``: on a decoupled joint
    of inertia m_i the velocity closed loop is (2 w s + w^2) / (s + w)^2, a critically damped
    loop with bandwidth about w [rad/s]. What the loop does not compensate (payload, friction,
    model error, coupling) it rejects through the integral term, after a transient whose
    integrated velocity error an open-loop velocity controller never recovers.
    """

    def __init__(self, robot: RobotModel, q0: np.ndarray, bandwidth: float, limit: np.ndarray | None):
        w = 2.0 * math.pi * float(bandwidth)
        m = np.diag(np.asarray(robot.M(q0), dtype=float)) + np.asarray(robot.armature, dtype=float)
        self.kd, self.ki = 2.0 * w * m, w * w * m
        self._gravity = robot.G
        self.limit = limit
        self.z = np.zeros(int(robot.n))

    def torque(self, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, bool]:
        """The torque [N m] for velocity command u [rad/s] and whether the limit clipped it."""
        tau = self._gravity(q) + self.kd * (u - qd) + self.ki * self.z
        if self.limit is None:
            return tau, False
        clipped = np.clip(tau, -self.limit, self.limit)
        return clipped, not np.array_equal(clipped, tau)

    def integrate(self, qd: np.ndarray, u: np.ndarray, h: float) -> None:
        """z += h (u - qd) [rad]; the caller skips it while the torque is clipped (anti-windup)."""
        self.z += h * (u - qd)


def _limit(values: np.ndarray, n: int) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.shape != (n,):
        raise SimulationError(f"a joint limit vector has shape {v.shape}, expected ({n},)")
    return v


class _Log:
    """The arrays simulate fills tick by tick."""

    def __init__(self, N: int, n: int):
        self.q, self.qd, self.u, self.tau = np.empty((N, n)), np.empty((N, n)), np.empty((N, n)), np.full((N, n), np.nan)
        self.pose_d, self.twist_d = np.full((N, 4, 4), np.nan), np.full((N, 6), np.nan)
        self.qdes, self.qddes = np.full((N, n), np.nan), np.full((N, n), np.nan)
        self.has_joint = False


def plant_robot(robot: RobotModel, options: PlantOptions) -> RobotModel:
    """The model the plant integrates: ``robot`` or, with ``options.plant_model``, that one
    loaded with generator.load (it must have the same joints, in the same order)."""
    if options.plant_model is None:
        return robot
    import generator

    other = require_model(generator.load(options.plant_model, verbose=False))
    if list(other.joint_names) != list(robot.joint_names):
        raise SimulationError(f"plant_model {options.plant_model}: its joints {list(other.joint_names)} differ from "
                              f"the controller's model {robot.name}'s {list(robot.joint_names)}; the plant must "
                              "have the same joints")
    return other


class _Arm:
    """The plant simulate drives over one control period: the torque arm, the kinematic
    velocity arm, or the velocity arm behind its inner loop (see the module docstring)."""

    def __init__(self, robot: RobotModel, output: str, options: PlantOptions, q0: np.ndarray):
        n = int(robot.n)
        self.robot = plant_robot(robot, options)
        self.torque = output == "torque"
        self.kinematic = not self.torque and options.velocity_loop == "ideal"
        self.dt = 1.0 / options.rate
        effort = _limit(self.robot.effort_limit, n)
        clip = options.torque_limits and bool(np.any(np.isfinite(effort)))
        self.loop = None if self.torque or self.kinematic else VelocityLoop(robot, q0, options.velocity_bandwidth,
                                                                           effort if clip else None)
        # Integration steps per tick: the substeps, and for the inner loop at least INNER_RATE.
        self.steps = options.substeps if self.loop is None else max(options.substeps,
                                                                    math.ceil(INNER_RATE / options.rate - 1e-9))
        if options.plant == "mujoco" and not self.kinematic:
            from .mujoco_plant import MujocoPlant

            self.plant = MujocoPlant(self.robot, self.dt / self.steps, options.payload, options.model_scale(),
                                     options.viscous_error, options.coulomb_error)
        else:
            self.plant = TorquePlant(self.robot, options.payload, options.model_scale(), options.viscous_error,
                                     options.coulomb_error)
        self.lag = options.velocity_lag
        self.decay = math.exp(-self.dt / self.lag) if self.lag > 0 else 0.0

    def torque_at(self, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The joint torque [N m] the arm applies at this state for command u (NaN: kinematic arm)."""
        if self.torque:
            return u
        if self.loop is None:
            return np.full_like(u, np.nan)
        return self.loop.torque(q, qd, u)[0]

    def advance(self, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """The state after one control period with command u held, and whether the inner loop
        clipped its torque."""
        h = self.dt / self.steps
        if self.torque:
            for _ in range(self.steps):
                q, qd = self.plant.step(q, qd, u, h)
            return q, qd, False
        if self.kinematic:
            if self.lag > 0:
                # Exact solution of qd' = (u - qd)/lag over dt, u held.
                return (q + u * self.dt + (qd - u) * self.lag * (1.0 - self.decay), u + (qd - u) * self.decay, False)
            return q + u * self.dt, u.copy(), False
        clipped = False
        for _ in range(self.steps):
            tau, clip = self.loop.torque(q, qd, u)
            clipped |= clip
            if not clip:
                self.loop.integrate(qd, u, h)   # anti-windup: hold the integral while clipped
            q, qd = self.plant.step(q, qd, tau, h)
        return q, qd, clipped


def simulate(robot: RobotModel, controller: Controller, reference: ReferenceSource, q0: np.ndarray,
             duration: float | None = None, qd0: np.ndarray | None = None,
             options: PlantOptions = PlantOptions(), progress: TextIO | None = None,
             divergence_limit: float | None = None) -> SimulationResult:
    """Run ``controller`` on the simulated ``robot`` from (q0, qd0) for ``duration`` [s].

    duration defaults to the reference's. The plant is the rigid-body arm (:class:`TorquePlant`)
    for torque controllers and, for velocity controllers, the velocity-controlled arm that
    ``options.velocity_loop`` chooses. The reference is read once per tick, in time order.
    ``progress`` (e.g. sys.stderr) receives a line every 10 % of the run. divergence_limit
    [rad]: stop (and set ``diverged_at``) when a joint error |q_d - q| exceeds it. Raises
    SimulationError if the state stops being finite.
    """
    require_model(robot)
    n = int(robot.n)
    q = np.array(q0, dtype=float)
    qd = np.zeros(n) if qd0 is None else np.array(qd0, dtype=float)
    if q.shape != (n,) or qd.shape != (n,):
        raise SimulationError(f"q0 and qd0: expected shape ({n},), got {q.shape} and {qd.shape}")
    if controller.output not in ("torque", "velocity"):
        raise SimulationError(f"controller output must be 'torque' or 'velocity', got {controller.output!r}")
    T = reference.duration if duration is None else float(duration)
    arm = _Arm(robot, controller.output, options, q)
    steps = int(round(T / arm.dt))
    limit = _limit(robot.effort_limit if arm.torque else robot.velocity_limit, n)
    use_limit = (options.torque_limits if arm.torque else options.velocity_limits) and bool(np.any(np.isfinite(limit)))
    rng = np.random.default_rng(options.seed)
    noisy = options.q_noise > 0 or options.qd_noise > 0
    measured: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=options.measurement_delay + 1)
    pending: deque[np.ndarray] = deque()
    log = _Log(steps + 1, n)
    saturated, diverged_at, k = 0, None, 0
    report_every = max(1, (steps + 1) // 10)
    for k in range(steps + 1):
        t = k * arm.dt
        ref = reference.at(t)
        measured.append((q, qd))
        qm, qdm = measured[0]          # the state measurement_delay ticks ago (the oldest kept)
        if noisy:
            qm = qm + options.q_noise * rng.standard_normal(n)
            qdm = qdm + options.qd_noise * rng.standard_normal(n)
        u = np.asarray(controller.command(qm, qdm, ref), dtype=float)
        clipped = False
        if use_limit:
            limited = np.clip(u, -limit, limit)
            clipped, u = not np.array_equal(limited, u), limited
        pending.append(u)
        # A command reaches the arm command_delay ticks late; until the first one arrives the
        # arm receives the first command (a torque arm would otherwise fall).
        applied = pending.popleft() if len(pending) > options.command_delay else pending[0]
        log.q[k], log.qd[k], log.u[k], log.tau[k] = q, qd, u, arm.torque_at(q, qd, applied)
        if ref.task is not None:
            log.pose_d[k], log.twist_d[k] = ref.task.pose, ref.task.twist
        if ref.joint is not None:
            log.has_joint = True
            log.qdes[k], log.qddes[k] = ref.joint.q, ref.joint.qd
            if divergence_limit is not None and float(np.max(np.abs(ref.joint.q - q))) > divergence_limit:
                diverged_at = t
        if progress is not None and k % report_every == 0:
            print(f"  {type(controller).__name__}: t = {t:6.2f} / {T:.2f} s", file=progress)
        if k == steps or diverged_at is not None:
            saturated += clipped
            break
        q, qd, inner_clipped = arm.advance(q, qd, applied)
        saturated += clipped or inner_clipped
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            raise SimulationError(f"{type(controller).__name__} on {robot.name}: "
                                  f"the state became non-finite at t = {t + arm.dt:.4f} s")
    return _result(arm.robot, controller, options, log, k + 1, saturated, diverged_at)


def _result(robot: RobotModel, controller: Controller, options: PlantOptions, log: _Log, last: int,
            saturated: int, diverged_at: float | None) -> SimulationResult:
    """The SimulationResult of the first ``last`` ticks, with the true tip pose and twist (of
    ``robot``, the plant's model)."""
    q_log, qd_log = log.q[:last], log.qd[:last]
    pose = np.array([robot.fk(x) for x in q_log])
    twist = np.array([robot.J(x) @ v for x, v in zip(q_log, qd_log)])
    return SimulationResult(
        controller=type(controller).__name__, output=controller.output, t=np.arange(last) / options.rate, q=q_log,
        qd=qd_log, command=log.u[:last], pose=pose, twist=twist, pose_desired=log.pose_d[:last],
        twist_desired=log.twist_d[:last], q_desired=log.qdes[:last] if log.has_joint else None,
        qd_desired=log.qddes[:last] if log.has_joint else None, saturated=saturated, options=options,
        torque=log.tau[:last], diverged_at=diverged_at)

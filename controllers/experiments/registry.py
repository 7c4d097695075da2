"""The named controllers (with default gains) and trajectories of the experiments."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..adaptive import AdaptiveComputedTorque
from ..base import Controller, ControllerError, RobotModel, require_model
from ..computed_torque import ComputedTorque
from ..ik import joint_trajectory_from_task
from ..joint_velocity_feedforward import FeedforwardJointVelocity
from ..joint_velocity_pd import JointVelocityPD
from ..pd_gravity import PDGravity
from ..references import JointReference, ReferenceSource, TabulatedReference, TaskReference
from ..resolved_acceleration import ResolvedAcceleration
from ..se3 import so3_exp
from ..trajectories import Circle, JointTrajectory, Line, Quintic, TaskTrajectory, Trapezoidal, Waypoints, regular_polygon
from ..workspace_velocity import WorkspaceVelocity
from .poses import home_configuration

__all__ = ["Gains", "CONTROLLERS", "VARIANTS", "PERIODIC", "ADAPTATION_DEFAULT", "CONTROLLER_CLASSES", "make_controller", "TRAJECTORIES",
           "make_trajectory", "make_reference"]

Gain = float | Sequence[float] | np.ndarray | None


@dataclass(frozen=True)
class Gains:
    """Gains that override a controller's defaults: a scalar, a vector (per joint for joint-space
    controllers, per task row for task-space ones) or a matrix; None keeps the default.
    frame: the workspace velocity controller's error frame ("tip", "spatial", "body").
    adaptation: adaptive_computed_torque's Gamma^-1 (see AdaptiveComputedTorque)."""

    Kp: Gain = None
    Kv: Gain = None
    frame: str | None = None
    adaptation: Gain = None


def _pick(value: Gain, default: Gain) -> Gain:
    return default if value is None else value


def _pd_gravity(r: RobotModel, q0: np.ndarray, g: Gains) -> Controller:
    # Matrix gains shaped by the inertia at the start pose, Kp = w^2 M(q0), Kv = 2 w M(q0):
    # near q0 the loop then behaves like computed torque with natural frequency w. (Diagonal
    # gains sized for the heavy joints make the light wrist joints' discrete loop unstable.)
    M0 = np.asarray(r.M(q0), dtype=float) + np.diag(np.asarray(r.armature, dtype=float))
    M0 = 0.5 * (M0 + M0.T)
    w = 20.0
    return PDGravity(r, Kp=_pick(g.Kp, w * w * M0), Kv=_pick(g.Kv, 2.0 * w * M0))


def _reject_kv(name: str, g: Gains) -> None:
    if g.Kv is not None:
        raise ControllerError(f"{name} has no Kv (it feeds back the pose error only); drop --kv")


def _workspace(r: RobotModel, q0: np.ndarray, g: Gains) -> Controller:
    _reject_kv("workspace_velocity", g)
    return WorkspaceVelocity(r, Kp=_pick(g.Kp, 10.0), posture_gain=1.0, q_rest=q0, frame=g.frame or "tip")


def _feedforward(r: RobotModel, q0: np.ndarray, g: Gains) -> Controller:
    if g.Kp is not None or g.Kv is not None:
        raise ControllerError("joint_velocity_ff is open loop and has no gains; drop --kp/--kv")
    return FeedforwardJointVelocity(r)


Factory = Callable[[RobotModel, np.ndarray, Gains], Controller]

# Gamma^-1 of adaptive_computed_torque per parameter kind (m, mx, my, mz, then the six inertia
# terms): on Sawyer's circle with a 1 kg payload at 1 kHz, 2x this still converges and 6x
# diverges (the explicit-Euler update is then unstable); see README "Adaptive computed torque".
ADAPTATION_DEFAULT = (5.0, 5.0, 5.0, 5.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5)


def _inertia_shaped(r: RobotModel, q0: np.ndarray, k: Gain) -> np.ndarray:
    """S M(q0) S with S = diag(sqrt(k)) [N m s/rad] for a rate k [1/s] (scalar or per joint):
    k M(q0) for a scalar, so every joint's velocity error decays at about k whatever its inertia."""
    M0 = np.asarray(r.M(q0), dtype=float) + np.diag(np.asarray(r.armature, dtype=float))
    kk = np.asarray(k, dtype=float)
    kk = np.full(r.n, float(kk)) if kk.ndim == 0 else kk
    if kk.shape != (r.n,) or np.any(~np.isfinite(kk)) or np.any(kk <= 0):
        raise ControllerError(f"adaptive_computed_torque: --kv is a rate [1/s] per joint (K_D = k M(q0)), "
                              f"a positive number or {r.n} of them, got {k!r}")
    S = np.diag(np.sqrt(kk))
    return S @ (0.5 * (M0 + M0.T)) @ S


def _adaptive(r: RobotModel, q0: np.ndarray, g: Gains, rate: float) -> Controller:
    # Lambda = 20 /s and K_D = 20 M(q0): with exact parameters the same error dynamics as
    # computed_torque's Kp = 400, Kv = 40 near q0 (Kp = k Lambda, Kv = k + Lambda).
    return AdaptiveComputedTorque(r, Lambda=_pick(g.Kp, 20.0), K_D=_inertia_shaped(r, q0, _pick(g.Kv, 20.0)),
                                  adaptation=_pick(g.adaptation, ADAPTATION_DEFAULT), period=1.0 / rate)

# Natural frequency 20 rad/s for the torque controllers (Kp = 400 /s^2, Kv = 40 /s, critically
# damped), 10 /s for the velocity controllers' pose feedback.
CONTROLLERS: dict[str, Factory] = {
    # tau = M (qdd_d + Kv edot + Kp e) + C qd + G
    "computed_torque": lambda r, q0, g: ComputedTorque(r, Kp=_pick(g.Kp, 400.0), Kv=_pick(g.Kv, 40.0)),
    # Murray, Li & Sastry's form: M qdd_d + C qd_d + N + M(Kv edot + Kp e)
    "computed_torque_mls": lambda r, q0, g: ComputedTorque(r, Kp=_pick(g.Kp, 400.0), Kv=_pick(g.Kv, 40.0),
                                                           coriolis="desired"),
    # M (qdd_d + Kv edot + Kp e) + G: no Coriolis/centrifugal compensation
    "computed_torque_no_coriolis": lambda r, q0, g: ComputedTorque(r, Kp=_pick(g.Kp, 400.0), Kv=_pick(g.Kv, 40.0),
                                                                   coriolis="none"),
    "pd_gravity": _pd_gravity,
    # M J^+ (xdd_d + Kv edot + Kp e - Jdot qd) + C qd + G; self-motion damped (10 /s) and
    # pulled to the start posture (25 /s^2)
    "resolved_acceleration": lambda r, q0, g: ResolvedAcceleration(r, Kp=_pick(g.Kp, 400.0), Kv=_pick(g.Kv, 40.0),
                                                                   null_damping=10.0, posture_gain=25.0, q_rest=q0),
    # qd_d + Kp e + Kv edot
    "joint_velocity_pd": lambda r, q0, g: JointVelocityPD(r, Kp=_pick(g.Kp, 10.0), Kv=_pick(g.Kv, 0.05)),
    # qd_d, open loop
    "joint_velocity_ff": _feedforward,
    # J^+ (V_d + Kp xi); self-motion pulled to the start posture (1 /s)
    "workspace_velocity": _workspace,
}

# Controllers whose factory also needs the control rate [Hz] (they integrate a state per tick).
PERIODIC: dict[str, Callable[[RobotModel, np.ndarray, Gains, float], Controller]] = {
    # tau = Y(q, qd, v, a) pi_hat + K_D r, d pi_hat/dt = Gamma^-1 Y^T r (Slotine-Li)
    "adaptive_computed_torque": _adaptive,
}

# Controllers that run only when named (``--controllers``): not part of the default comparison.
VARIANTS: dict[str, Factory] = {
    # The MLS form with e = q_d - q kept and -Kv edot - Kp e applied literally: positive feedback.
    "computed_torque_as_printed": lambda r, q0, g: ComputedTorque(r, Kp=_pick(g.Kp, 400.0), Kv=_pick(g.Kv, 40.0),
                                                                  coriolis="desired", sign="as_printed"),
    **{name: (lambda r, q0, g, _f=f: _f(r, q0, g, 1000.0)) for name, f in PERIODIC.items()},
}

# The class and arguments behind each name, for the documentation.
CONTROLLER_CLASSES: dict[str, str] = {
    "computed_torque": "ComputedTorque(robot, Kp, Kv)",
    "computed_torque_mls": 'ComputedTorque(robot, Kp, Kv, coriolis="desired")',
    "computed_torque_no_coriolis": 'ComputedTorque(robot, Kp, Kv, coriolis="none")',
    "pd_gravity": "PDGravity(robot, Kp, Kv)",
    "resolved_acceleration": "ResolvedAcceleration(robot, Kp, Kv, null_damping, posture_gain, q_rest)",
    "joint_velocity_pd": "JointVelocityPD(robot, Kp, Kv)",
    "joint_velocity_ff": "FeedforwardJointVelocity(robot)",
    "workspace_velocity": "WorkspaceVelocity(robot, Kp, posture_gain, q_rest, frame)",
    "computed_torque_as_printed": 'ComputedTorque(robot, Kp, Kv, coriolis="desired", sign="as_printed")',
    "adaptive_computed_torque": "AdaptiveComputedTorque(robot, Lambda, K_D, adaptation, period)",
}


def make_controller(name: str, robot: RobotModel, q0: np.ndarray | None = None, gains: Gains = Gains(),
                    rate: float = 1000.0) -> Controller:
    """The controller called ``name`` (of :data:`CONTROLLERS` or :data:`VARIANTS`) for ``robot``.

    q0: the start configuration (default :func:`home_configuration`): the posture the
    redundant task-space controllers pull their self-motion to, and the pose whose inertia
    shapes the PD gains. gains: overrides of the default gains. rate: the control rate [Hz]
    the controller will be called at (used by the stateful ones of :data:`PERIODIC`).
    """
    factory = CONTROLLERS.get(name) or VARIANTS.get(name)
    if factory is None:
        raise ControllerError(f"unknown controller {name!r}; known: {', '.join([*CONTROLLERS, *VARIANTS])}")
    if gains.frame is not None and name != "workspace_velocity":
        raise ControllerError(f"the error frame applies to workspace_velocity only, not to {name}")
    if gains.adaptation is not None and name not in PERIODIC:
        raise ControllerError(f"an adaptation gain applies to {', '.join(PERIODIC)} only, not to {name}")
    if not (rate > 0 and np.isfinite(rate)):
        raise ControllerError(f"rate: expected a positive control rate [Hz], got {rate}")
    start = home_configuration(robot) if q0 is None else np.asarray(q0, dtype=float)
    if name in PERIODIC:
        return PERIODIC[name](robot, start, gains, float(rate))
    return factory(robot, start, gains)


TRAJECTORIES: tuple[str, ...] = ("line", "circle", "triangle", "square", "arbitrary", "quintic", "trapezoidal")


def _joint_goal(robot: RobotModel, q0: np.ndarray) -> np.ndarray:
    """A goal 0.3 rad from q0 on every joint (alternating signs), kept inside the limits."""
    step = 0.3 * np.where(np.arange(robot.n) % 2 == 0, 1.0, -1.0)
    q1 = q0 + step
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    return np.where((q1 < lo + 0.05) | (q1 > hi - 0.05), q0 - step, q1)


def _arbitrary(robot: RobotModel, g0: np.ndarray, duration: float) -> Waypoints:
    """A smooth path through five waypoints that changes x, y, z and the orientation."""
    p0, R0 = g0[:3, 3], g0[:3, :3]
    offsets = [(0, 0, 0), (0.08, 0.10, 0.05), (0.15, -0.02, 0.10), (0.05, -0.12, 0.04), (0, 0, 0)]
    turns = [(0, 0, 0), (0.3, 0.0, 0.1), (0.0, -0.3, 0.2), (-0.2, 0.2, -0.3), (0, 0, 0)]
    planar = robot.n < 6
    poses = []
    for off, rv in zip(offsets, turns):
        g = np.eye(4)
        g[:3, :3] = R0 if planar else R0 @ so3_exp(np.array(rv, dtype=float))
        g[:3, 3] = p0 + (np.array([off[0], off[1], 0.0]) if planar else np.array(off, dtype=float))
        poses.append(g)
    return Waypoints(poses, duration=duration)


def make_trajectory(name: str, robot: RobotModel, q0: np.ndarray, time_scale: float = 1.0) -> TaskTrajectory | JointTrajectory:
    """The trajectory ``name`` starting at the tip pose fk(q0) (or at q0 for joint ones).

    line: 0.25 m along base x in 5 s (triangular velocity profile); circle: r = 0.1 m,
    horizontal, in 10 s; triangle, square: side 0.2 m, 10 s; arbitrary: a smooth path through
    five waypoints that changes x, y, z and the orientation (up to 0.3 rad), 10 s; quintic,
    trapezoidal: joint space, 0.3 rad per joint in 5 s. ``time_scale`` [-] multiplies every
    duration (below 1: faster).
    """
    require_model(robot)
    if not (time_scale > 0 and np.isfinite(time_scale)):
        raise ControllerError(f"time_scale: expected a positive number, got {time_scale}")
    g0 = np.asarray(robot.fk(q0), dtype=float)
    p0 = g0[:3, 3]
    s = float(time_scale)
    if name == "line":
        return Line(g0, p0 + np.array([0.25, 0.0, 0.0]), duration=5.0 * s)
    if name == "circle":
        return Circle(g0, radius=0.1, duration=10.0 * s)
    if name == "triangle":
        return regular_polygon(g0, 3, 0.2, duration=10.0 * s)
    if name == "square":
        return regular_polygon(g0, 4, 0.2, duration=10.0 * s)
    if name == "arbitrary":
        return _arbitrary(robot, g0, 10.0 * s)
    if name == "quintic":
        return Quintic(q0, _joint_goal(robot, q0), duration=5.0 * s)
    if name == "trapezoidal":
        return Trapezoidal(q0, _joint_goal(robot, q0), duration=5.0 * s, accel_fraction=0.25)
    raise ControllerError(f"unknown trajectory {name!r}; known: {', '.join(TRAJECTORIES)}")


def make_reference(robot: RobotModel, trajectory: TaskTrajectory | JointTrajectory, q0: np.ndarray,
                   rate: float, rows: Sequence[int] | None = None) -> ReferenceSource:
    """A reference both joint-space and task-space controllers can follow, tabulated at the
    control ``rate`` [Hz] (see :class:`controllers.references.TabulatedReference`).

    Task trajectories get the joint trajectory that realises them (inverse kinematics,
    sampled at the control rate); joint trajectories get the tip motion they imply.
    """
    dt = 1.0 / rate
    if isinstance(trajectory, JointTrajectory):
        return TabulatedReference(JointReference(robot, trajectory), dt)
    joint = joint_trajectory_from_task(robot, trajectory, q0, dt, rows=rows)
    return TabulatedReference(TaskReference(trajectory, joint), dt)

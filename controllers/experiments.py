"""The seeds' experiments as functions: default poses, gains and trajectories, runs and metrics.

Everything here is headless and returns data; :mod:`controllers.plotting` draws it and
:mod:`controllers.commands` wires it to the command line.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TextIO

import numpy as np

from .base import Controller, ControllerError, Reference, RobotModel, default_task_rows
from .computed_torque import ComputedTorque
from .ik import joint_trajectory_from_task
from .joint_velocity_feedforward import FeedforwardJointVelocity
from .joint_velocity_pd import JointVelocityPD
from .pd_gravity import PDGravity
from .references import ConstantReference, JointReference, ReferenceSource, TabulatedReference, TaskReference
from .resolved_acceleration import ResolvedAcceleration
from .se3 import so3_exp, so3_log
from .servo import SEGMENTS, CameraReference, marker_course
from .simulation import PlantOptions, SimulationResult, simulate
from .trajectories import (Circle, JointSample, JointTrajectory, Line, Quintic, TaskSample, TaskTrajectory, Trapezoidal,
                           Waypoints, regular_polygon)
from .workspace_velocity import WorkspaceVelocity

__all__ = [
    "HOME_POSES", "CONTROLLERS", "TRAJECTORIES",
    "home_configuration", "make_controller", "make_trajectory", "make_reference",
    "tracking_metrics", "TrackingRun", "run_tracking", "run_comparison", "format_table",
    "DemoRun", "run_demo", "ServoRun", "run_servo",
]

# Named start configurations [rad], each from its robot's vendor software.
HOME_POSES: dict[str, tuple[float, ...]] = {
    # sawyer_description/params/named_poses.yaml "neutral" (see reference/parameters/rethink_dh.yaml)
    "sawyer": (0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161),
    # baxter_tools tuck_arms.py "untucked" (s0, s1, e0, e1, w0, w1, w2). Not baxter_interface's
    # neutral pose: there the tip is near the edge of the workspace (smallest singular value
    # of J 0.08, 0.01 after the 0.25 m line), here 0.19.
    "baxter_left": (-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.50),
    "baxter_right": (0.08, -1.0, 1.19, 1.94, -0.67, 1.03, 0.50),
    # franka_ros "ready" pose
    "panda": (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4),
    "panda_urdf": (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4),
    # ur_description's upright "home" with the wrist bent (UR's DH angles are the joint readings)
    "ur5": (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0),
    # Our choice for the seed-000 arm: elbow bent, tip well inside the 2 m reach.
    "planar2": (-0.4, 1.6),
}


def home_configuration(robot: RobotModel) -> np.ndarray:
    """The start configuration [rad] of the experiments on ``robot``.

    A named pose from :data:`HOME_POSES` when the robot has one; otherwise the best
    conditioned of 256 seeded random configurations in the middle half of the joint
    ranges (largest smallest singular value of J on the task rows).
    """
    name = getattr(robot, "name", "")
    if name in HOME_POSES and len(HOME_POSES[name]) == robot.n:
        return np.array(HOME_POSES[name], dtype=float)
    n = int(robot.n)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -math.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, math.pi)
    mid, half = 0.5 * (lo + hi), 0.25 * (hi - lo)
    rows = np.array(default_task_rows(robot))
    rng = np.random.default_rng(0)
    best, best_sigma = mid, -1.0
    for _ in range(256):
        q = mid + half * rng.uniform(-1.0, 1.0, n)
        sigma = float(np.linalg.svd(robot.J(q)[rows], compute_uv=False)[-1])
        if sigma > best_sigma:
            best, best_sigma = q, sigma
    return best


# ---------------------------------------------------------------------------------------------
# Controllers with default gains

def _pd_gravity(robot: RobotModel, q0: np.ndarray) -> Controller:
    # Matrix gains shaped by the inertia at the start pose, Kp = w^2 M(q0), Kv = 2 w M(q0):
    # near q0 the loop then behaves like computed torque with natural frequency w. (Diagonal
    # gains sized for the heavy joints make the light wrist joints' discrete loop unstable.)
    M0 = np.asarray(robot.M(q0), dtype=float) + np.diag(np.asarray(getattr(robot, "armature", np.zeros(robot.n))))
    M0 = 0.5 * (M0 + M0.T)
    w = 20.0
    return PDGravity(robot, Kp=w * w * M0, Kv=2.0 * w * M0)


CONTROLLERS: dict[str, Callable[[RobotModel, np.ndarray], Controller]] = {
    # seed 000: tau = M (qdd_d + Kv edot + Kp e) + C qd + G; natural frequency 20 rad/s.
    "computed_torque": lambda r, q0: ComputedTorque(r, Kp=400.0, Kv=40.0),
    # seed 001 eq. 5: M qdd_d + C qd_d + N + M(-Kv edot - Kp e) (MLS error sign).
    "computed_torque_mls": lambda r, q0: ComputedTorque(r, Kp=400.0, Kv=40.0, coriolis="desired"),
    # seed 002 eq. 6: M (qdd_d - Kv edot - Kp e) + N, no Coriolis.
    "computed_torque_no_coriolis": lambda r, q0: ComputedTorque(r, Kp=400.0, Kv=40.0, coriolis="none"),
    "pd_gravity": _pd_gravity,
    # seed 000: M J^+ (xdd_d + Kv edot + Kp e - Jdot qd) + C qd + G.
    # Self-motion: damped (10 /s) and pulled to the start posture (25 /s^2).
    "resolved_acceleration": lambda r, q0: ResolvedAcceleration(r, Kp=400.0, Kv=40.0, null_damping=10.0,
                                                                posture_gain=25.0, q_rest=q0),
    # seeds 001/002 eq. 3: qd_d + Kp e + Kv edot.
    "joint_velocity_pd": lambda r, q0: JointVelocityPD(r, Kp=10.0, Kv=0.05),
    # seeds 001/002: open loop.
    "joint_velocity_ff": lambda r, q0: FeedforwardJointVelocity(r),
    # seed 001 section C: J^+ (V_d + Kp xi); self-motion pulled to the start posture (1 /s).
    "workspace_velocity": lambda r, q0: WorkspaceVelocity(r, Kp=10.0, posture_gain=1.0, q_rest=q0),
}


def make_controller(name: str, robot: RobotModel, q0: np.ndarray | None = None) -> Controller:
    """The controller called ``name`` with this package's default gains for ``robot``.

    q0: the start configuration (default :func:`home_configuration`): the posture the
    redundant task-space controllers pull their self-motion to, and the pose whose inertia
    shapes the PD gains.
    """
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        raise ControllerError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}") from None
    return factory(robot, home_configuration(robot) if q0 is None else np.asarray(q0, dtype=float))


# ---------------------------------------------------------------------------------------------
# Trajectories relative to the start pose

TRAJECTORIES: tuple[str, ...] = ("line", "circle", "triangle", "square", "arbitrary", "quintic", "trapezoidal")


def _joint_goal(robot: RobotModel, q0: np.ndarray) -> np.ndarray:
    """A goal 0.3 rad from q0 on every joint (alternating signs), kept inside the limits."""
    step = 0.3 * np.where(np.arange(robot.n) % 2 == 0, 1.0, -1.0)
    q1 = q0 + step
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    return np.where((q1 < lo + 0.05) | (q1 > hi - 0.05), q0 - step, q1)


def make_trajectory(name: str, robot: RobotModel, q0: np.ndarray, time_scale: float = 1.0) -> TaskTrajectory | JointTrajectory:
    """The trajectory ``name`` starting at the tip pose fk(q0) (or at q0 for joint ones).

    line: 0.25 m along base x in 5 s (triangular velocity profile, seeds 001/002);
    circle: r = 0.1 m, horizontal, in 10 s; triangle, square: side 0.2 m, 10 s; arbitrary: a
    smooth path through five waypoints that changes x, y, z and the orientation (up to
    0.3 rad), 10 s (seed 002's "arbitrary"); quintic, trapezoidal: joint space, 0.3 rad per
    joint in 5 s. ``time_scale`` multiplies every duration.
    """
    g0 = np.asarray(robot.fk(q0), dtype=float)
    p0, R0 = g0[:3, 3], g0[:3, :3]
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
        offsets = [(0, 0, 0), (0.08, 0.10, 0.05), (0.15, -0.02, 0.10), (0.05, -0.12, 0.04), (0, 0, 0)]
        turns = [(0, 0, 0), (0.3, 0.0, 0.1), (0.0, -0.3, 0.2), (-0.2, 0.2, -0.3), (0, 0, 0)]
        planar = robot.n < 6
        poses = []
        for off, rv in zip(offsets, turns):
            g = np.eye(4)
            g[:3, :3] = R0 if planar else R0 @ so3_exp(np.array(rv, dtype=float))
            g[:3, 3] = p0 + (np.array([off[0], off[1], 0.0]) if planar else np.array(off, dtype=float))
            poses.append(g)
        return Waypoints(poses, duration=10.0 * s)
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


# ---------------------------------------------------------------------------------------------
# Metrics and runs

def tracking_metrics(result: SimulationResult) -> dict[str, float | int]:
    """Tip and joint errors of a run: position [m], orientation [rad], joints [rad].

    rms/max/final position error: |p - p_d| over all ticks (final: the last tick);
    max orientation error: the largest angle of R_d R^T (on an arm with fewer than 6
    joints, e.g. planar2, the orientation is not controlled and this is reported as is);
    joint errors when the reference had a joint part; saturated: ticks at which a limit
    clipped the command.
    """
    p, pd = result.pose[:, :3, 3], result.pose_desired[:, :3, 3]
    dist = np.linalg.norm(p - pd, axis=1)
    ang = np.array([np.linalg.norm(so3_log(Rd @ R.T)) for R, Rd in zip(result.pose[:, :3, :3], result.pose_desired[:, :3, :3])])
    out: dict[str, float | int] = {
        "rms_position_error": float(np.sqrt(np.mean(dist ** 2))),
        "max_position_error": float(dist.max()),
        "final_position_error": float(dist[-1]),
        "max_orientation_error": float(ang.max()),
        "rms_orientation_error": float(np.sqrt(np.mean(ang ** 2))),
    }
    if result.q_desired is not None:
        e = result.q_desired - result.q
        out["max_joint_error"] = float(np.abs(e).max())
        out["rms_joint_error"] = float(np.sqrt(np.mean(e ** 2)))
    out["saturated_ticks"] = int(result.saturated)
    return out


@dataclass(frozen=True)
class TrackingRun:
    """One controller on one trajectory: the logged run and its metrics."""

    robot: str
    controller: str
    trajectory: str
    space: str
    result: SimulationResult
    metrics: dict[str, float | int]

    def summary(self) -> dict[str, object]:
        """metrics.json content: the metrics with the names of robot, controller and trajectory."""
        return {"robot": self.robot, "controller": self.controller, "trajectory": self.trajectory,
                "controller_space": self.space, "rate": self.result.options.rate,
                "duration": float(self.result.t[-1]), "payload": self.result.options.payload,
                # A velocity-controlled arm has an ideal inner loop: a payload does not disturb it.
                "payload_applied": bool(self.result.options.payload) and self.result.output == "torque",
                **self.metrics}


def run_tracking(robot: RobotModel, controller: str, trajectory: str, options: PlantOptions = PlantOptions(),
                 time_scale: float = 1.0, q0: np.ndarray | None = None, progress: TextIO | None = None,
                 reference: ReferenceSource | None = None) -> TrackingRun:
    """Simulate ``controller`` (a name of :data:`CONTROLLERS`) on ``trajectory`` (of :data:`TRAJECTORIES`).

    The run starts at rest at q0 (default: :func:`home_configuration`), where the
    trajectory starts, and lasts the trajectory's duration plus 1 s of holding the end.
    ``reference`` reuses one built by :func:`make_reference` (e.g. for a comparison).
    """
    q0 = home_configuration(robot) if q0 is None else np.asarray(q0, dtype=float)
    ctrl = make_controller(controller, robot, q0)
    if reference is None:
        traj = make_trajectory(trajectory, robot, q0, time_scale)
        reference = make_reference(robot, traj, q0, options.rate)
    if progress is not None:
        print(f"{getattr(robot, 'name', 'robot')}: {controller} on {trajectory} "
              f"({reference.duration + 1.0:.1f} s at {options.rate:g} Hz)", file=progress)
    res = simulate(robot, ctrl, reference, q0, duration=reference.duration + 1.0, options=options, progress=progress)
    return TrackingRun(getattr(robot, "name", "robot"), controller, trajectory, ctrl.space, res, tracking_metrics(res))


def run_comparison(robot: RobotModel, trajectory: str, controllers: Sequence[str] | None = None,
                   options: PlantOptions = PlantOptions(), time_scale: float = 1.0,
                   progress: TextIO | None = None) -> list[TrackingRun]:
    """Every controller (default: all of :data:`CONTROLLERS`) on the same trajectory and plant."""
    q0 = home_configuration(robot)
    traj = make_trajectory(trajectory, robot, q0, time_scale)
    reference = make_reference(robot, traj, q0, options.rate)
    return [run_tracking(robot, name, trajectory, options, time_scale, q0, progress, reference)
            for name in (controllers or list(CONTROLLERS))]


_TABLE_COLUMNS = (("controller", "controller", "{}"), ("rms_position_error", "rms pos [mm]", "{:.3f}"),
                  ("max_position_error", "max pos [mm]", "{:.3f}"), ("final_position_error", "final pos [mm]", "{:.3f}"),
                  ("max_orientation_error", "max ori [mrad]", "{:.3f}"), ("saturated_ticks", "saturated", "{}"))


def format_table(rows: Sequence[dict[str, object]]) -> str:
    """A Markdown table of summaries (see TrackingRun.summary): errors in mm and mrad."""
    head = "| " + " | ".join(t for _, t, _ in _TABLE_COLUMNS) + " |"
    rule = "|" + "|".join("---" for _ in _TABLE_COLUMNS) + "|"
    lines = [head, rule]
    for r in rows:
        cells = []
        for key, _, fmt in _TABLE_COLUMNS:
            v = r.get(key)
            if v is None:
                cells.append("-")
                continue
            if key.endswith("_error"):
                v = 1000.0 * float(v)  # type: ignore[arg-type]
            cells.append(fmt.format(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# Seed 000: the planar arm, joint space against task space

@dataclass(frozen=True)
class DemoRun:
    """Seed 000's experiment: a set-point move of the tip, by one controller."""

    control: str               # "joint" (computed torque) or "task" (resolved acceleration)
    result: SimulationResult
    start: np.ndarray          # tip position at the start [m]
    goal: np.ndarray           # tip position to reach [m]
    max_line_deviation: float  # largest distance of the tip from the start-goal segment [m]
    final_error: float         # |p - goal| at the end [m]


def _line_deviation(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = b - a
    s = np.clip((p - a) @ d / (d @ d), 0.0, 1.0)
    return np.linalg.norm(p - (a + s[:, None] * d), axis=1)


def run_demo(robot: RobotModel, control: str, duration: float = 3.0, rate: float = 1000.0,
             omega: float = 5.0) -> DemoRun:
    """Seed 000: move the tip from fk(q0) to a goal and hold it, with constant targets.

    control "joint": computed torque towards the joint angles q_goal of the goal: every
    joint error decays alike, so the tip moves on a curve.
    control "task": resolved acceleration towards the goal position: the task error decays
    alike in every direction, so the tip moves on a straight line. Both use critically
    damped gains Kp = omega^2, Kv = 2 omega [rad/s].
    """
    q0 = home_configuration(robot)
    n = int(robot.n)
    rows = default_task_rows(robot)
    start = np.asarray(robot.fk(q0))[:3, 3].copy()
    q_goal = q0 + np.linspace(1.2, -0.9, n)  # seed 000's targets are not given; ours bend every joint
    goal_pose = np.asarray(robot.fk(q_goal))
    goal = goal_pose[:3, 3].copy()
    zero = np.zeros(n)
    if control == "joint":
        target = Reference(joint=JointSample(q_goal, zero, zero), task=TaskSample(goal_pose, np.zeros(6), np.zeros(6)))
        ctrl: Controller = ComputedTorque(robot, Kp=omega * omega, Kv=2.0 * omega)
    elif control == "task":
        target = Reference(task=TaskSample(goal_pose, np.zeros(6), np.zeros(6)))
        ctrl = ResolvedAcceleration(robot, Kp=omega * omega, Kv=2.0 * omega, rows=rows)
    else:
        raise ControllerError(f"control: expected 'joint' or 'task', got {control!r}")
    res = simulate(robot, ctrl, ConstantReference(target, duration), q0, duration=duration, options=PlantOptions(rate=rate, torque_limits=False))
    p = res.pose[:, :3, 3]
    return DemoRun(control, res, start, goal, float(_line_deviation(p, start, goal).max()),
                   float(np.linalg.norm(p[-1] - goal)))


# ---------------------------------------------------------------------------------------------
# Seed 001, experiment 3: visual servoing on a seven-segment course

@dataclass(frozen=True)
class ServoRun:
    """One controller following the camera-tracked marker.

    desired: the true desired tip positions (N, 3) [m] (marker raised, no camera effects);
    segment: the course segment (0..6, 7 = holding at the end) of each tick; metrics:
    errors of the tip against ``desired`` overall and per segment.
    """

    robot: str
    controller: str
    result: SimulationResult
    desired: np.ndarray
    segment: np.ndarray
    metrics: dict[str, object]


def run_servo(robot: RobotModel, controllers: Sequence[str] | None = None, options: PlantOptions = PlantOptions(),
              segment_time: float = 3.0, camera_rate: float = 30.0, noise: float = 0.0005, seed: int = 0,
              progress: TextIO | None = None) -> list[ServoRun]:
    """Seed 001's visual servoing: each controller (default: all) follows the marker course.

    The camera (``camera_rate`` [Hz], one frame of latency, ``noise`` [m]) and its noise
    sequence (``seed``) are the same for every controller. Workspace velocity control is
    the seed's servo; the others run for comparison (joint-space ones on per-frame IK).
    """
    q0 = home_configuration(robot)
    course = marker_course(np.asarray(robot.fk(q0)), segment_time=segment_time)
    runs = []
    for name in controllers or list(CONTROLLERS):
        ctrl = make_controller(name, robot, q0)
        ref = CameraReference(robot, course, q0, camera_rate=camera_rate, noise=noise, seed=seed)
        if progress is not None:
            print(f"{getattr(robot, 'name', 'robot')}: servo with {name} ({course.duration + 1.0:.1f} s)", file=progress)
        res = simulate(robot, ctrl, ref, q0, duration=course.duration + 1.0, options=options, progress=progress)
        desired = np.array([ref.desired_pose(t)[:3, 3] for t in res.t])
        segment = np.clip(np.searchsorted(course.times, res.t, side="right") - 1, 0, SEGMENTS)
        dist = np.linalg.norm(res.pose[:, :3, 3] - desired, axis=1)
        R_d = course.rotation
        ang = np.array([np.linalg.norm(so3_log(R_d @ R.T)) for R in res.pose[:, :3, :3]])
        metrics: dict[str, object] = {
            "robot": getattr(robot, "name", "robot"), "controller": name,
            "rms_position_error": float(np.sqrt(np.mean(dist ** 2))),
            "max_position_error": float(dist.max()),
            "final_position_error": float(dist[-1]),
            "max_orientation_error": float(ang.max()),
            "segment_rms_position_error": [float(np.sqrt(np.mean(dist[segment == k] ** 2))) for k in range(SEGMENTS)],
            "camera_rate": camera_rate, "camera_noise": noise, "saturated_ticks": int(res.saturated),
        }
        runs.append(ServoRun(metrics["robot"], name, res, desired, segment, metrics))  # type: ignore[arg-type]
    return runs

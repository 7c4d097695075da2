"""The set-point demo on a planar arm: joint-space against task-space control of one move."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..base import Controller, ControllerError, Reference, RobotModel, default_task_rows, require_model
from ..computed_torque import ComputedTorque
from ..references import ConstantReference
from ..resolved_acceleration import ResolvedAcceleration
from ..simulation import PlantOptions, SimulationResult, simulate
from ..trajectories import JointSample, TaskSample
from .poses import home_configuration

__all__ = ["DemoRun", "run_demo"]


@dataclass(frozen=True)
class DemoRun:
    """A set-point move of the tip, by one controller (joint-space or task-space)."""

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
    """Move the tip from fk(q0) to a goal and hold it, with constant targets (the classic
    demonstration that joint-space control moves the tip on a curve, task-space control on
    a straight line; e.g. Siciliano et al., "Robotics: Modelling, Planning and Control",
    2009, sections 8.5 and 8.6).

    control "joint": computed torque towards the joint angles q_goal of the goal: every
    joint error decays alike, so the tip moves on a curve.
    control "task": resolved acceleration towards the goal position: the task error decays
    alike in every direction, so the tip moves on a straight line. Both use critically
    damped gains Kp = omega^2, Kv = 2 omega [rad/s].
    """
    require_model(robot)
    q0 = home_configuration(robot)
    n = int(robot.n)
    rows = default_task_rows(robot)
    start = np.asarray(robot.fk(q0))[:3, 3].copy()
    q_goal = q0 + np.linspace(1.2, -0.9, n)  # a move that bends every joint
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



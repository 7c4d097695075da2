"""Sources of the per-tick Reference: a task trajectory, a joint trajectory, or both."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from .base import Reference, RobotModel
from .trajectories.base import JointTrajectory, TaskSample, TaskTrajectory

__all__ = ["ReferenceSource", "TaskReference", "JointReference"]


class ReferenceSource(Protocol):
    """Anything the simulator can ask for the reference at time t [s]."""

    duration: float

    def at(self, t: float) -> Reference: ...


class TaskReference:
    """A task trajectory, optionally with the joint trajectory that realises it (from IK),
    so that task-space and joint-space controllers can follow the same path."""

    def __init__(self, task: TaskTrajectory, joint: JointTrajectory | None = None):
        self.task, self.joint = task, joint
        self.duration = task.duration

    def at(self, t: float) -> Reference:
        return Reference(joint=None if self.joint is None else self.joint.sample(t), task=self.task.sample(t))


class JointReference:
    """A joint trajectory with the tip motion it implies (fk, J qd_d, J qdd_d + Jdot qd_d),
    so that task-space controllers can follow a joint-space trajectory too."""

    def __init__(self, robot: RobotModel, joint: JointTrajectory):
        self.robot, self.joint = robot, joint
        self.duration = joint.duration

    def at(self, t: float) -> Reference:
        s = self.joint.sample(t)
        r = self.robot
        J = r.J(s.q)
        task = TaskSample(np.asarray(r.fk(s.q)), J @ s.qd, J @ s.qdd + r.Jdot(s.q, s.qd) @ s.qd)
        return Reference(joint=s, task=task)

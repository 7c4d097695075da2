"""Sources of the per-tick Reference: a task trajectory, a joint trajectory, or both."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from .base import Reference, RobotModel
from .trajectories.base import JointTrajectory, TaskSample, TaskTrajectory

__all__ = ["ReferenceSource", "TaskReference", "JointReference", "ConstantReference", "TabulatedReference"]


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


class ConstantReference:
    """The same Reference at every tick (a set point), for ``duration`` [s]."""

    def __init__(self, reference: Reference, duration: float):
        self.reference, self.duration = reference, float(duration)

    def at(self, t: float) -> Reference:
        return self.reference


class TabulatedReference:
    """Another reference evaluated once at every control tick k * dt, 0 <= t <= duration.

    A comparison runs many controllers on one reference; tabulating it means each tick's
    samples (and a waypoint spline's SO(3) terms) are computed once, not once per run.
    At a tick the stored Reference is returned; after the end the last one (every
    trajectory rests at its end), before 0 the first; between ticks the source is asked.
    """

    def __init__(self, source: ReferenceSource, dt: float):
        self.source, self.dt = source, float(dt)
        self.duration = source.duration
        steps = int(round(self.duration / self.dt))
        self._table = [source.at(k * self.dt) for k in range(steps + 1)]

    def at(self, t: float) -> Reference:
        x = t / self.dt
        k = int(round(x))
        if k >= len(self._table):
            return self._table[-1]
        if k < 0:
            return self._table[0]
        if abs(x - k) < 1e-6:
            return self._table[k]
        return self.source.at(t)

"""What every trajectory returns: samples in joint space or task space, at a time t."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from generator.errors import GeneratorError

__all__ = ["JointSample", "TaskSample", "JointTrajectory", "TaskTrajectory", "TrajectoryError"]


class TrajectoryError(GeneratorError, ValueError):
    """A trajectory was given inconsistent or impossible data."""


@dataclass(frozen=True, slots=True)
class JointSample:
    """Desired joint state at one instant.

    q: positions [rad or m], qd: velocities [rad/s or m/s], qdd: accelerations [rad/s^2 or m/s^2].
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


@dataclass(frozen=True, slots=True)
class TaskSample:
    """Desired tip motion at one instant, in the base frame.

    pose: 4x4 tip transform; twist: [pdot [m/s]; w [rad/s]], the tip origin's velocity and
    the angular velocity in base axes (the same form as ``robot.J(q) @ qd``);
    accel: its time derivative [pddot [m/s^2]; wdot [rad/s^2]] (= J qdd + Jdot qd).
    """

    pose: np.ndarray
    twist: np.ndarray
    accel: np.ndarray

    @property
    def position(self) -> np.ndarray:
        return self.pose[:3, 3]

    @property
    def rotation(self) -> np.ndarray:
        return self.pose[:3, :3]


class JointTrajectory(ABC):
    """A joint-space path in time; before 0 and after ``duration`` it rests at its ends."""

    duration: float

    @abstractmethod
    def sample(self, t: float) -> JointSample:
        """Desired joint state at time t [s]."""


class TaskTrajectory(ABC):
    """A tip path in time; before 0 and after ``duration`` it rests at its ends."""

    duration: float

    @abstractmethod
    def sample(self, t: float) -> TaskSample:
        """Desired tip pose, twist and acceleration at time t [s]."""

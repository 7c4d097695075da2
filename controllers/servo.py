"""Visual servoing in simulation: follow a marker on a table seen by a slow, noisy camera.

A marker moves over a table through seven straight segments. A camera sees it at a low
rate, with pixel noise and one frame of latency; the desired tip pose is a fixed offset
above the measured marker. Between frames the reference is extrapolated with the velocity
estimated from the last two frames. Joint-space controllers get the joint target from
inverse kinematics of each frame, warm-started from the previous one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .base import Reference, RobotModel, default_task_rows
from .ik import solve_ik
from .trajectories.base import JointSample, TaskSample, TaskTrajectory
from .trajectories.task import Polygon

__all__ = ["marker_course", "CameraReference", "SEGMENTS"]

SEGMENTS = 7

# The course on the table, relative to the point under the start pose [m]: eight marks,
# seven segments (straight, diagonal, back and forth), a course that exercises every direction.
_MARKS = ((0.0, 0.0), (0.10, 0.0), (0.10, 0.10), (0.0, 0.05), (-0.08, 0.12), (-0.08, -0.05), (0.05, -0.10), (0.0, 0.0))


def marker_course(start_pose: np.ndarray, height: float = 0.15, segment_time: float = 3.0) -> Polygon:
    """The marker's path: seven rest-to-rest segments through eight marks on a table.

    The table is ``height`` [m] below the start tip position (base z), the marks are
    around the point under it; every segment lasts ``segment_time`` [s] on average (edge
    times are proportional to lengths). The marker keeps the start tip orientation, so the
    desired tip pose is the marker pose raised by ``height``.
    """
    p0 = np.asarray(start_pose)[:3, 3]
    marks = np.array([[p0[0] + x, p0[1] + y, p0[2] - height] for x, y in _MARKS])
    return Polygon(marks, np.asarray(start_pose)[:3, :3], duration=SEGMENTS * segment_time, closed=False)


@dataclass(frozen=True)
class _Frame:
    time: float
    pose: np.ndarray       # desired tip pose from this frame
    velocity: np.ndarray   # estimated tip velocity [m/s]
    q: np.ndarray | None
    qd: np.ndarray | None


class CameraReference:
    """The reference a visual servo sees: camera frames of ``marker`` at ``camera_rate`` [Hz].

    Each frame measures the marker position as it was ``latency`` [s] earlier, plus
    Gaussian noise of ``noise`` [m] per axis (seeded); the desired tip pose is the marker
    raised by ``height`` [m]. Between frames the desired position is extrapolated with the
    finite-difference velocity of the last two frames (the feed-forward twist), and the
    joint target likewise from successive IK solutions. Stateful: build one per run and
    query it in time order (as :func:`controllers.simulation.simulate` does).
    """

    def __init__(self, robot: RobotModel, marker: TaskTrajectory, q0: Sequence[float], height: float = 0.15,
                 camera_rate: float = 30.0, latency: float | None = None, noise: float = 0.0005, seed: int = 0,
                 joint_targets: bool = True, rows: Sequence[int] | None = None):
        self.robot, self.marker = robot, marker
        self.duration = marker.duration
        self.height = float(height)
        self.period = 1.0 / float(camera_rate)
        self.latency = self.period if latency is None else float(latency)
        self.noise = float(noise)
        self.rows = tuple(default_task_rows(robot) if rows is None else rows)
        self.joint_targets = joint_targets
        self._rng = np.random.default_rng(seed)
        self._q = np.array(q0, dtype=float)
        self._frame: _Frame | None = None
        self._count = -1

    def desired_pose(self, t: float) -> np.ndarray:
        """The true desired tip pose at t (the marker raised by ``height``), for scoring."""
        g = self.marker.sample(t).pose.copy()
        g[2, 3] += self.height
        return g

    def _capture(self, k: int) -> _Frame:
        t = k * self.period
        g = self.desired_pose(max(t - self.latency, 0.0))
        g[:3, 3] += self.noise * self._rng.standard_normal(3)
        q = qd = None
        if self.joint_targets:
            q = solve_ik(self.robot, g, self._q, rows=self.rows, tol=1e-9).q
            qd = np.zeros_like(q) if self._frame is None else (q - self._frame.q) / self.period
            self._q = q
        v = np.zeros(3) if self._frame is None else (g[:3, 3] - self._frame.pose[:3, 3]) / self.period
        return _Frame(t, g, v, q, qd)

    def at(self, t: float) -> Reference:
        k = int(math.floor(t / self.period + 1e-9))
        while self._count < k:
            self._count += 1
            self._frame = self._capture(self._count)
        f = self._frame
        assert f is not None
        dt = t - f.time
        g = f.pose.copy()
        g[:3, 3] += f.velocity * dt
        twist = np.zeros(6)
        twist[:3] = f.velocity
        task = TaskSample(g, twist, np.zeros(6))
        joint = None
        if f.q is not None and f.qd is not None:
            joint = JointSample(f.q + f.qd * dt, f.qd, np.zeros_like(f.q))
        return Reference(joint=joint, task=task)

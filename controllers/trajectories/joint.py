"""Joint-space trajectories: quintic and trapezoidal point-to-point, and sampled paths."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .base import JointSample, JointTrajectory, TrajectoryError
from .profiles import quintic

__all__ = ["Quintic", "Trapezoidal", "SampledJointTrajectory"]


def _joint_vector(x: Sequence[float] | np.ndarray, what: str, n: int | None = None) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or (n is not None and a.shape != (n,)):
        want = f"({n},)" if n is not None else "(n,)"
        raise TrajectoryError(f"{what}: expected shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise TrajectoryError(f"{what}: values must be finite, got {a}")
    return a


class Quintic(JointTrajectory):
    """Rest-to-rest quintic from q0 to q1 in ``duration`` [s]: zero velocity and acceleration at both ends."""

    def __init__(self, q0: Sequence[float], q1: Sequence[float], duration: float):
        self.q0 = _joint_vector(q0, "q0")
        self.q1 = _joint_vector(q1, "q1", len(self.q0))
        self.duration = float(duration)
        if not self.duration > 0:
            raise TrajectoryError(f"duration: expected > 0, got {duration}")

    def sample(self, t: float) -> JointSample:
        s, sd, sdd = quintic(t, self.duration)
        d = self.q1 - self.q0
        return JointSample(self.q0 + s * d, sd * d, sdd * d)


class Trapezoidal(JointTrajectory):
    """Synchronised trapezoidal velocity profile from q0 to q1: every joint accelerates,
    cruises and decelerates at the same instants, so the path is a straight line in joint space.

    Give either ``duration`` [s] (with ``accel_fraction`` = ta/T in (0, 0.5]) or per-joint
    ``velocity_limit`` [rad/s] and ``acceleration_limit`` [rad/s^2]; with limits, the
    shortest duration that respects every joint's limits is used (a triangle when the
    cruise phase would be empty).
    """

    def __init__(self, q0: Sequence[float], q1: Sequence[float], duration: float | None = None,
                 accel_fraction: float = 0.25, velocity_limit: Sequence[float] | float | None = None,
                 acceleration_limit: Sequence[float] | float | None = None):
        self.q0 = _joint_vector(q0, "q0")
        self.q1 = _joint_vector(q1, "q1", len(self.q0))
        dist = np.abs(self.q1 - self.q0)
        if duration is not None:
            if not 0.0 < accel_fraction <= 0.5:
                raise TrajectoryError(f"accel_fraction: expected in (0, 0.5], got {accel_fraction}")
            if not duration > 0:
                raise TrajectoryError(f"duration: expected > 0, got {duration}")
            T = float(duration)
            ta = accel_fraction * T
        else:
            if velocity_limit is None or acceleration_limit is None:
                raise TrajectoryError("give duration, or both velocity_limit and acceleration_limit")
            vmax = np.broadcast_to(np.asarray(velocity_limit, dtype=float), dist.shape)
            amax = np.broadcast_to(np.asarray(acceleration_limit, dtype=float), dist.shape)
            if np.any(vmax <= 0) or np.any(amax <= 0):
                raise TrajectoryError("velocity_limit and acceleration_limit must be positive")
            # Normalised profile s(t) with cruise time x = T - ta and blend ta:
            # peak rate 1/x, acceleration 1/(ta x). Joint i needs x >= d_i/vmax_i, ta x >= d_i/amax_i.
            tv = float(np.max(dist / vmax))
            c = float(np.max(dist / amax))
            if c == 0.0:
                T, ta = 1e-9, 0.5e-9
            elif math.sqrt(c) >= tv:
                ta = math.sqrt(c)
                T = 2.0 * ta
            else:
                ta = c / tv
                T = ta + tv
        self.duration, self.blend = T, ta
        self._peak = 1.0 / (T - ta)          # peak ds/dt [1/s]
        self._acc = self._peak / ta           # d2s/dt2 during the blends [1/s^2]

    def _s(self, t: float) -> tuple[float, float, float]:
        T, ta, a, vp = self.duration, self.blend, self._acc, self._peak
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if t >= T:
            return 1.0, 0.0, 0.0
        if t < ta:
            return 0.5 * a * t * t, a * t, a
        if t <= T - ta:
            return 0.5 * a * ta * ta + vp * (t - ta), vp, 0.0
        r = T - t
        return 1.0 - 0.5 * a * r * r, a * r, -a

    def sample(self, t: float) -> JointSample:
        s, sd, sdd = self._s(t)
        d = self.q1 - self.q0
        return JointSample(self.q0 + s * d, sd * d, sdd * d)


class SampledJointTrajectory(JointTrajectory):
    """A joint path known at equally spaced times (e.g. from inverse kinematics).

    times: (N,) [s] from 0 in steps dt; q, qd, qdd: (N, n). Between samples every quantity
    is interpolated linearly; at a sample time the stored values are returned exactly.
    """

    def __init__(self, dt: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray):
        q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
        if q.ndim != 2 or q.shape != qd.shape or q.shape != qdd.shape or len(q) < 2:
            raise TrajectoryError(f"q, qd, qdd: expected equal shapes (N >= 2, n), got {q.shape}, {qd.shape}, {qdd.shape}")
        self.dt = float(dt)
        self.q, self.qd, self.qdd = q, qd, qdd
        self.duration = self.dt * (len(q) - 1)

    def sample(self, t: float) -> JointSample:
        x = t / self.dt
        last = len(self.q) - 1
        if x <= 0.0:
            return JointSample(self.q[0], np.zeros_like(self.q[0]), np.zeros_like(self.q[0]))
        if x >= last:
            return JointSample(self.q[last], np.zeros_like(self.q[0]), np.zeros_like(self.q[0]))
        i = int(x)
        f = x - i
        if f < 1e-9:
            return JointSample(self.q[i], self.qd[i], self.qdd[i])
        g = 1.0 - f
        return JointSample(g * self.q[i] + f * self.q[i + 1], g * self.qd[i] + f * self.qd[i + 1],
                           g * self.qdd[i] + f * self.qdd[i + 1])

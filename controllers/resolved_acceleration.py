"""Resolved acceleration control: a task-space PD law mapped through the inverse dynamics."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import (Controller, ControllerError, JointTerms, Reference, RobotModel, compact_gain, default_task_rows,
                   gain_matrix, gain_times, model_evaluator)
from .compiled_task import DampedLaw, embedded_gain, flat_pose, row_mask, task_law
from .linalg import damped_gram_inverse
from .se3 import pose_error

__all__ = ["ResolvedAcceleration"]


class ResolvedAcceleration(Controller):
    """tau = M J^+ (xdd_d + Kv edot + Kp e - Jdot qd) + C qd + G  (Luh, Walker & Paul 1980).

    e = x_d - x: on the position rows p_d - p [m], on the orientation rows the rotation
    vector log(R_d R^T) [rad] (SO(3), base axes); edot = V_d - J qd with V_d the desired
    [pdot; w]. ``rows`` picks the controlled rows of [x y z wx wy wz] (default
    :func:`controllers.base.default_task_rows`: the full pose for 6+ joints, (0, 1) for a
    planar arm). With an exact model and J of full row rank the position rows obey
    edd + Kv edot + Kp e = 0 exactly, so a set-point move goes along a straight line.

    J^+ = J^T W is the damped pseudo-inverse of :func:`controllers.linalg.damped_gram_inverse`
    (no damping while the smallest singular value is above ``epsilon``), so torques stay
    bounded near singularities. When the arm has more joints than task rows, the self-motion is shaped by
    adding (I - J^+ J)(posture_gain (q_rest - q) - null_damping qd) to the joint
    acceleration: damping [1/s] stops the self-motion once the task is still, and a posture
    stiffness [1/s^2] towards q_rest keeps it bounded under disturbances the model does not
    know (an unmodelled payload otherwise drives an undamped drift along the self-motion).
    Neither moves the task.

    Declared motor armature and joint friction are added as in ComputedTorque.

    Kp [1/s^2], Kv [1/s]: scalar, vector of len(rows) or square symmetric positive definite.
    Output: joint torques [N m].

    compiled: on a model from ``generator.load``, a tick is one call of the model's compiled law
    (:mod:`controllers.compiled_task`, the same arithmetic up to rounding); None (default) uses it
    when available, False always takes the NumPy path, True requires it.
    """

    output = "torque"
    space = "task"

    def __init__(self, robot: RobotModel, Kp: float | Sequence[float] | np.ndarray,
                 Kv: float | Sequence[float] | np.ndarray, rows: Sequence[int] | None = None,
                 null_damping: float = 10.0, posture_gain: float = 0.0, q_rest: Sequence[float] | None = None,
                 epsilon: float = 0.05, max_damping: float = 0.05, compiled: bool | None = None):
        super().__init__(robot)
        self.rows = tuple(default_task_rows(robot) if rows is None else rows)
        if not self.rows or len(set(self.rows)) != len(self.rows) or any(r not in range(6) for r in self.rows):
            raise ControllerError(f"rows: expected distinct indices in 0..5, got {self.rows}")
        m = len(self.rows)
        self.Kp = gain_matrix(Kp, m, "Kp")
        self.Kv = gain_matrix(Kv, m, "Kv")
        if not null_damping >= 0.0:
            raise ControllerError(f"null_damping: expected >= 0, got {null_damping}")
        self.null_damping = float(null_damping)
        if not posture_gain >= 0.0:
            raise ControllerError(f"posture_gain: expected >= 0, got {posture_gain}")
        if posture_gain > 0.0 and q_rest is None:
            raise ControllerError("posture_gain > 0 needs q_rest, the posture to pull towards [rad]")
        self.posture_gain = float(posture_gain)
        self.q_rest = None if q_rest is None else np.array(q_rest, dtype=float)
        if self.q_rest is not None and self.q_rest.shape != (self.n,):
            raise ControllerError(f"q_rest: expected shape ({self.n},), got {self.q_rest.shape}")
        self.epsilon, self.max_damping = float(epsilon), float(max_damping)
        self._kp, self._kv = compact_gain(self.Kp), compact_gain(self.Kv)
        self._rows = np.array(self.rows)
        self._all_rows = self.rows == (0, 1, 2, 3, 4, 5)
        self._redundant = self.n > m
        self._terms = model_evaluator(robot, ("M", "C", "G", "J", "Jdot", "fk"))
        joint_terms = JointTerms(robot)
        self._joint_terms = joint_terms if joint_terms.active else None
        law = task_law(robot, "resolved_acceleration", compiled)
        self._law = None if law is None else DampedLaw(law, self.rows, self.epsilon, self.max_damping)
        q_rest = np.zeros(self.n) if self.q_rest is None else self.q_rest
        self._gains = np.concatenate([embedded_gain(self.Kp, self.rows), embedded_gain(self.Kv, self.rows),
                                      [self.null_damping, self.posture_gain, float(self._redundant)],
                                      row_mask(self.rows), q_rest])
        self._gains.setflags(write=False)

    @property
    def compiled(self) -> bool:
        """True when a tick is one call of the model's compiled law."""
        return self._law is not None

    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        if self._law is None:
            return self.numpy_command(q, qd, ref)
        d = self._task(ref)
        return self._law(q, qd, flat_pose(d.pose), d.twist, d.accel, self._gains)

    def numpy_command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        """The same law on the NumPy path (the model's fused terms, controllers.se3 and
        controllers.linalg), whether or not the compiled law is used."""
        d = self._task(ref)
        M, C, G, J, Jd, g = self._terms(q, qd)
        e = pose_error(d.pose, g)
        a = d.accel - Jd @ qd
        if not self._all_rows:
            r = self._rows
            J, a, e, v_d = J[r], a[r], e[r], d.twist[r]
        else:
            v_d = d.twist
        a += gain_times(self._kv, v_d - J @ qd) + gain_times(self._kp, e)
        W = damped_gram_inverse(J, self.epsilon, self.max_damping)
        if self._redundant and (self.null_damping > 0.0 or self.posture_gain > 0.0):
            z = -self.null_damping * qd
            if self.posture_gain > 0.0:
                z += self.posture_gain * (self.q_rest - q)
            qdd = J.T @ (W @ (a - J @ z)) + z
        else:
            qdd = J.T @ (W @ a)
        tau = M @ qdd + C @ qd + G
        if self._joint_terms is not None:
            tau += self._joint_terms.torque(qdd, qd, J.T @ (W @ v_d))   # desired joint velocity
        return tau

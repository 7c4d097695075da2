"""Joint-space PD torque control with gravity compensation."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import Controller, JointTerms, Reference, RobotModel, compact_gain, gain_matrix, gain_times

__all__ = ["PDGravity"]


class PDGravity(Controller):
    """tau = Kp e + Kv edot + G(q) (+ friction), with e = q_d - q, edot = qd_d - qd.

    The classic PD law with gravity compensation (Takegaki & Arimoto): globally
    asymptotically stable for a set point with an exact gravity model; for a moving
    reference it lags by roughly Kp^-1 (M qdd_d + C qd_d). Unlike computed torque, the
    gains are torques: Kp [N m/rad], Kv [N m s/rad], symmetric positive definite.
    The package's defaults (:data:`controllers.experiments.CONTROLLERS`) shape them by the
    inertia at the start pose, Kp = w^2 M(q0), Kv = 2 w M(q0). Fixed gains meet a
    sampled-data limit that computed torque does not: with control period dt the velocity
    loop needs roughly dt * Kv * lambda_max(M(q)^-1) < 2 along the whole path, so where the
    inertia falls far below M(q0) (a Panda stretching out: M(q)^-1 M(q0) reaches 15) a slow
    loop (250 Hz) with w = 20 rad/s goes unstable while 1 kHz is fine.
    The form M (qdd_d - Kv edot - Kp e) + N, without Coriolis, is ComputedTorque(coriolis="none").
    With ``friction`` (default on) the joint friction the model declares is compensated
    too, viscous * qd + coulomb * sign(qd_d) (the desired velocity, see JointTerms.torque); there is no acceleration term,
    so armature is not.
    """

    output = "torque"
    space = "joint"

    def __init__(self, robot: RobotModel, Kp: float | Sequence[float] | np.ndarray,
                 Kv: float | Sequence[float] | np.ndarray, friction: bool = True):
        super().__init__(robot)
        self.Kp = gain_matrix(Kp, self.n, "Kp")
        self.Kv = gain_matrix(Kv, self.n, "Kv")
        self._kp, self._kv = compact_gain(self.Kp), compact_gain(self.Kv)
        self._gravity = robot.G
        terms = JointTerms(robot)
        self._friction = terms if friction and terms.friction_active else None
        self._zero = np.zeros(self.n)

    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        d = self._joint(ref)
        tau = gain_times(self._kp, d.q - q) + gain_times(self._kv, d.qd - qd) + self._gravity(q)
        if self._friction is not None:
            tau += self._friction.torque(self._zero, qd, d.qd)
        return tau

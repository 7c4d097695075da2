"""Joint-space PD torque control with gravity compensation."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import Controller, Reference, RobotModel, compact_gain, gain_matrix, gain_times, model_evaluator

__all__ = ["PDGravity"]


class PDGravity(Controller):
    """tau = Kp e + Kv edot + G(q), with e = q_d - q, edot = qd_d - qd.

    The classic PD law with gravity compensation (Takegaki & Arimoto): globally
    asymptotically stable for a set point with an exact gravity model; for a moving
    reference it lags by roughly Kp^-1 (M qdd_d + C qd_d). Unlike computed torque, the
    gains are torques: Kp [N m/rad], Kv [N m s/rad], symmetric positive definite.
    :func:`controllers.experiments.default_gains` scales them by the inertia seen at each joint.
    Seed 002's eq. 6 (M (qdd_d - Kv edot - Kp e) + N) is ComputedTorque(coriolis="none").
    """

    output = "torque"
    space = "joint"

    def __init__(self, robot: RobotModel, Kp: float | Sequence[float] | np.ndarray,
                 Kv: float | Sequence[float] | np.ndarray):
        super().__init__(robot)
        self.Kp = gain_matrix(Kp, self.n, "Kp")
        self.Kv = gain_matrix(Kv, self.n, "Kv")
        self._kp, self._kv = compact_gain(self.Kp), compact_gain(self.Kv)
        self._gravity = robot.G

    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        d = self._joint(ref)
        return gain_times(self._kp, d.q - q) + gain_times(self._kv, d.qd - qd) + self._gravity(q)

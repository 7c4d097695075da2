"""Joint-space PD velocity control for a velocity-controlled arm."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import Controller, Reference, RobotModel, compact_gain, gain_matrix, gain_times

__all__ = ["JointVelocityPD"]


class JointVelocityPD(Controller):
    """qd_cmd = qd_d + Kp e + Kv edot, with e = q_d - q, edot = qd_d - qd.

    For a velocity-controlled arm. Kp [1/s] is positive definite: with an ideal velocity
    loop each joint error decays as exp(-Kp t). Kv [-] is positive semidefinite with every
    eigenvalue < 1: the measured qd follows the previous command, so edot feeds back the
    previous command and a gain of 1 or more makes the discrete loop oscillate or diverge
    (on the default velocity-controlled arm the measured qd lags the command through the
    inner loop, the same argument with a smoother loop).
    Output: joint velocities [rad/s].
    """

    output = "velocity"
    space = "joint"

    def __init__(self, robot: RobotModel, Kp: float | Sequence[float] | np.ndarray,
                 Kv: float | Sequence[float] | np.ndarray = 0.0):
        super().__init__(robot)
        self.Kp = gain_matrix(Kp, self.n, "Kp")
        self.Kv = gain_matrix(Kv, self.n, "Kv", semidefinite=True, below=1.0)
        self._kp, self._kv = compact_gain(self.Kp), compact_gain(self.Kv)

    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        d = self._joint(ref)
        return d.qd + gain_times(self._kp, d.q - q) + gain_times(self._kv, d.qd - qd)

"""Computed torque (inverse dynamics) control in joint space."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import (Controller, ControllerError, JointTerms, Reference, RobotModel, compact_gain, gain_matrix, gain_times,
                   model_evaluator)

__all__ = ["ComputedTorque"]

_CORIOLIS = ("actual", "desired", "none")
_SIGNS = ("feedback", "as_printed")


class ComputedTorque(Controller):
    """tau = M(q) (qdd_d + Kv edot + Kp e) + C(q, qd) v + G(q), with e = q_d - q, edot = qd_d - qd.

    ``coriolis`` chooses v:

    - "actual": v = qd. With an exact model the closed loop is exactly
      edd + Kv edot + Kp e = 0, whatever the configuration.
    - "desired" (the form of Murray, Li & Sastry 1994, section 4.5,
      M qdd_d + C qd_d + N + M(-Kv edot - Kp e), with their e = q - q_d): v = qd_d. The error
      dynamics keep a term M^-1 C(q, qd) edot, small near the trajectory; still stable for
      reasonable gains, but not exactly linear.
    - "none": no Coriolis/centrifugal term, tau = M (qdd_d + ...) + G; the error dynamics
      keep -M^-1 C(q, qd) qd, a disturbance that grows with the square of the joint speed.

    ``sign="as_printed"`` implements the law as some course reports print it: they define
    e = q_d - q and edot = qd_d - qd (as here) and then write M(-Kv edot - Kp e) (MLS's form,
    whose e is q - q_d). Taken literally that is positive feedback, and the error grows
    exponentially; the variant exists to show that, never to control an arm.

    When the model declares motor armature or joint friction they belong to its equation
    of motion, and ``joint_terms`` (default on) adds armature * a + viscous * qd +
    coulomb * sign(qd_d) (the desired velocity: see JointTerms.torque), so the
    cancellation stays exact while the arm moves and cannot chatter near rest.

    Kp [1/s^2], Kv [1/s]: scalars, vectors of n or n x n symmetric positive definite
    matrices. Critically damped per joint with Kv = 2 sqrt(Kp). Output: joint torques [N m].
    """

    output = "torque"
    space = "joint"

    def __init__(self, robot: RobotModel, Kp: float | Sequence[float] | np.ndarray,
                 Kv: float | Sequence[float] | np.ndarray, coriolis: str = "actual", joint_terms: bool = True,
                 sign: str = "feedback"):
        super().__init__(robot)
        if coriolis not in _CORIOLIS:
            raise ControllerError(f"coriolis: expected one of {', '.join(_CORIOLIS)}, got {coriolis!r}")
        if sign not in _SIGNS:
            raise ControllerError(f"sign: expected one of {', '.join(_SIGNS)}, got {sign!r}")
        self.sign = sign
        self._fb = 1.0 if sign == "feedback" else -1.0
        self.Kp = gain_matrix(Kp, self.n, "Kp")
        self.Kv = gain_matrix(Kv, self.n, "Kv")
        self.coriolis = coriolis
        self._kp, self._kv = compact_gain(self.Kp), compact_gain(self.Kv)
        self._terms = model_evaluator(robot, ("M", "G") if coriolis == "none" else ("M", "C", "G"))
        self._joint_terms = JointTerms(robot) if joint_terms else None
        if self._joint_terms is not None and not self._joint_terms.active:
            self._joint_terms = None

    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        d = self._joint(ref)
        a = d.qdd + self._fb * (gain_times(self._kv, d.qd - qd) + gain_times(self._kp, d.q - q))
        if self.coriolis == "none":
            M, G = self._terms(q, qd)
            tau = M @ a + G
        else:
            M, C, G = self._terms(q, qd)
            tau = M @ a + C @ (qd if self.coriolis == "actual" else d.qd) + G
        if self._joint_terms is not None:
            tau += self._joint_terms.torque(a, qd, d.qd)
        return tau

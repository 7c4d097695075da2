"""Workspace (Cartesian) velocity control on SE(3) (Murray, Li & Sastry 1994, chapter 4 and 5)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import Controller, ControllerError, Reference, RobotModel, compact_gain, default_task_rows, gain_matrix, gain_times, model_evaluator
from .compiled_task import DampedLaw, embedded_gain, flat_pose, row_mask, task_law
from .linalg import damped_gram_inverse
from .se3 import adjoint, body_to_tip_world, error_twist, se3_inverse, se3_log, spatial_to_tip_world

__all__ = ["WorkspaceVelocity", "FRAMES"]

FRAMES = ("tip", "spatial", "body")


class WorkspaceVelocity(Controller):
    """qd_cmd = J^+ (V_d + Kp xi): the MLS workspace law, written for the generated Jacobian.

    MLS take g_td = g_st^-1 g_sd, xi^b = log(g_td)^vee (a body twist, tip
    axes), map it with Ad_{g_st} to the spatial twist xi^s and use the spatial Jacobian.
    ``robot.J`` is not spatial: it maps qd to [pdot; w], the tip origin's velocity in base
    axes. So the error twist is put in that form directly, xi = blockdiag(R, R) xi^b (which
    is Ad_{g_st} xi^b moved from the base origin to the tip origin, see
    :func:`controllers.se3.spatial_to_tip_world`), and the feed-forward desired twist is
    moved from the desired tip origin p_d to the current one, V_d = [pdot_d + w_d x (p - p_d); w_d]
    (the same rigid motion as MLS's V_d^s, and as the body-frame form Ad_{g_td} V_d^b).
    Kp = diag(Kx, Ky, Kz, Kwx, Kwy, Kwz) [1/s] then acts along base axes at the tip: a pure
    orientation error commands no tip translation, whatever the gains.

    The error convention is MLS's: xi is the motion from the current pose to the desired
    one, fed back with +Kp. ``rows`` as for ResolvedAcceleration; J^+ is the damped
    pseudo-inverse. Redundant arms may pull towards a posture q_rest in the null space
    with ``posture_gain`` [1/s] (default 0: the minimum-norm joint velocity).

    ``frame`` chooses the coordinates the gain multiplies (all three agree for a scalar Kp):
    "tip" (default, above), "spatial" (MLS's U^s = V_d^s + Kp xi^s with xi^s = Ad_g xi^b,
    whose linear part is the velocity of the body point at the base origin) or "body"
    (Kp xi^b in tip axes). The feed-forward twist is the same rigid motion in every frame.
    "spatial" and "body" need all six rows. Output: joint velocities [rad/s].

    compiled: on a model from ``generator.load``, a tick is one call of the model's compiled law
    (:mod:`controllers.compiled_task`); None (default) uses it when available, False always takes
    the NumPy path, True requires it.
    """

    output = "velocity"
    space = "task"

    def __init__(self, robot: RobotModel, Kp: float | Sequence[float] | np.ndarray,
                 rows: Sequence[int] | None = None, posture_gain: float = 0.0,
                 q_rest: Sequence[float] | None = None, epsilon: float = 0.05, max_damping: float = 0.05,
                 frame: str = "tip", compiled: bool | None = None):
        super().__init__(robot)
        self.rows = tuple(default_task_rows(robot) if rows is None else rows)
        if not self.rows or len(set(self.rows)) != len(self.rows) or any(r not in range(6) for r in self.rows):
            raise ControllerError(f"rows: expected distinct indices in 0..5, got {self.rows}")
        if frame not in FRAMES:
            raise ControllerError(f"frame: expected one of {', '.join(FRAMES)}, got {frame!r}")
        if frame != "tip" and self.rows != (0, 1, 2, 3, 4, 5):
            raise ControllerError(f"frame {frame!r} needs all six task rows (the arm controls rows {self.rows}); "
                                  "use frame='tip'")
        self.frame = frame
        self.Kp = gain_matrix(Kp, len(self.rows), "Kp")
        self._kp = compact_gain(self.Kp)
        if not posture_gain >= 0.0:
            raise ControllerError(f"posture_gain: expected >= 0, got {posture_gain}")
        if posture_gain > 0.0 and q_rest is None:
            raise ControllerError("posture_gain > 0 needs q_rest, the posture to pull towards [rad]")
        self.posture_gain = float(posture_gain)
        self.q_rest = None if q_rest is None else np.asarray(q_rest, dtype=float).copy()
        if self.q_rest is not None and self.q_rest.shape != (self.n,):
            raise ControllerError(f"q_rest: expected shape ({self.n},), got {self.q_rest.shape}")
        self.epsilon, self.max_damping = float(epsilon), float(max_damping)
        self._rows = np.array(self.rows)
        self._all_rows = self.rows == (0, 1, 2, 3, 4, 5)
        self._orientation = any(r >= 3 for r in self.rows)
        self._terms = model_evaluator(robot, ("J", "fk"))
        law = task_law(robot, "workspace_velocity", compiled)
        self._law = None if law is None else DampedLaw(law, self.rows, self.epsilon, self.max_damping)
        q_rest = np.zeros(self.n) if self.q_rest is None else self.q_rest
        self._gains = np.concatenate([embedded_gain(self.Kp, self.rows),
                                      [self.posture_gain, FRAMES.index(frame), float(self._orientation)],
                                      row_mask(self.rows), q_rest])
        self._gains.setflags(write=False)

    @property
    def compiled(self) -> bool:
        """True when a tick is one call of the model's compiled law."""
        return self._law is not None

    def error_twist(self, g: np.ndarray, g_desired: np.ndarray) -> np.ndarray:
        """xi = blockdiag(R, R) log(g^-1 g_d)^vee: the error as a [pdot; w] twist at the tip, base axes.

        When no orientation row is controlled the desired orientation is irrelevant, and
        the log is taken of (R, p_d) instead of (R_d, p_d): xi = [p_d - p; 0], so an
        uncontrolled orientation error does not bend the translation (screw) direction.
        """
        if not self._orientation:
            out = np.zeros(6)
            out[:3] = g_desired[:3, 3] - g[:3, 3]
            return out
        return error_twist(g, g_desired)

    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        if self._law is None:
            return self.numpy_command(q, qd, ref)
        d = self._task(ref)
        return self._law(q, flat_pose(d.pose), d.twist, self._gains)

    def numpy_command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        """The same law on the NumPy path (the model's fused terms, controllers.se3 and
        controllers.linalg), whether or not the compiled law is used."""
        d = self._task(ref)
        J, g = self._terms(q, qd)
        xi = self.error_twist(g, d.pose)
        # Desired twist, moved from the desired tip origin to the current one.
        w = d.twist[3:]
        r = g[:3, 3] - d.pose[:3, 3]
        U = d.twist.copy()
        U[0] += w[1] * r[2] - w[2] * r[1]
        U[1] += w[2] * r[0] - w[0] * r[2]
        U[2] += w[0] * r[1] - w[1] * r[0]
        if self.frame == "tip":
            if not self._all_rows:
                J, U, xi = J[self._rows], U[self._rows], xi[self._rows]
            U += gain_times(self._kp, xi)
        else:
            xi_b = se3_log(se3_inverse(g) @ d.pose)
            if self.frame == "body":
                U += body_to_tip_world(g, gain_times(self._kp, xi_b))
            else:
                U += spatial_to_tip_world(g[:3, 3], gain_times(self._kp, adjoint(g) @ xi_b))
        W = damped_gram_inverse(J, self.epsilon, self.max_damping)
        if self.posture_gain > 0.0:
            z = self.posture_gain * (self.q_rest - q)
            return J.T @ (W @ (U - J @ z)) + z
        return J.T @ (W @ U)

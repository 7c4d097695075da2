"""The compiled path of the task-space controllers: one call of the model's "task" group a tick.

``generator.load`` models carry the laws of :class:`~controllers.ResolvedAcceleration` and
:class:`~controllers.WorkspaceVelocity` as compiled functions (generator/task_space.py; the
group is generated on first use, a few seconds, then kept with the build). They cover every
option of the two controllers (task rows, error frames, null-space terms; the rows as a 0/1 mask
and the gains embedded in 6x6 matrices); a model that is not a generated build runs the NumPy
path of the controller. Both paths compute the same law.

Damping: the compiled law takes lam2 and returns f = ||(J J^T + lam2 I)^-1||_F^2. A tick calls
it with lam2 = 0; when epsilon^4 f <= 1 the smallest singular value of J is at least epsilon,
so no damping is due and the answer stands (the test of controllers.linalg.damped_gram_inverse).
Otherwise lam2 comes from the smallest eigenvalue of J J^T, which the law returns too
(:func:`controllers.linalg.damping`), and, if it is positive, the law is called again with it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .base import ControllerError, RobotModel
from .linalg import damping

__all__ = ["task_law", "DampedLaw", "flat_pose", "embedded_gain", "row_mask"]

_NO_DAMPING = np.zeros(1)
_NO_DAMPING.setflags(write=False)


def task_law(robot: RobotModel, name: str, compiled: bool | None) -> Any | None:
    """The compiled law ``name`` of ``robot``'s task group, or None for the NumPy path.

    compiled: True (the compiled law or a ControllerError saying why not), False (None), or None
    (the compiled law when there is one: ``robot`` is a model from generator.load).
    """
    if compiled is False:
        return None
    from generator.model import Model
    if not isinstance(robot, Model):
        unsupported = f"{type(robot).__name__} is not a model from generator.load"
        if compiled:
            raise ControllerError(f"no compiled law for this controller: {unsupported}; pass compiled=None or False")
        return None
    return robot.group("task").functions[name]


def flat_pose(pose: Any) -> np.ndarray:
    """A desired 4x4 tip pose as the (16,) row-major input of the compiled laws (a view when it can)."""
    if getattr(pose, "shape", None) == (4, 4):
        return pose.reshape(16)
    a = np.asarray(pose, dtype=float)
    if a.shape != (4, 4):
        raise ControllerError(f"reference pose: expected a 4x4 transform, got shape {a.shape}")
    return a.reshape(16)


def embedded_gain(K: np.ndarray, rows: tuple[int, ...]) -> np.ndarray:
    """A gain on the task rows (m, m) as the row-major (36,) 6x6 matrix with zeros outside them."""
    out = np.zeros((6, 6))
    out[np.ix_(rows, rows)] = K
    return out.ravel()


def row_mask(rows: tuple[int, ...]) -> np.ndarray:
    """(6,) with 1 on the task rows, 0 elsewhere."""
    mask = np.zeros(6)
    mask[list(rows)] = 1.0
    return mask


class DampedLaw:
    """Calls a compiled task law with the damping of :func:`controllers.linalg.damped_gram_inverse`.

    law(*args, lam2) -> (result, ||W||_F^2, J_S J_S^T embedded in 6x6); the task ``rows`` S pick
    the Gram matrix whose smallest eigenvalue sets the damping when the fast bound fails.
    """

    def __init__(self, law: Callable[..., Any], rows: tuple[int, ...], epsilon: float, max_damping: float):
        self.law = law
        self.rows = None if rows == (0, 1, 2, 3, 4, 5) else np.ix_(rows, rows)
        self.epsilon, self.max_damping = float(epsilon), float(max_damping)
        self._eps4 = self.epsilon ** 4

    def __call__(self, q: np.ndarray, *args: Any) -> np.ndarray:
        out, frob2, gram = self.law(q, *args, _NO_DAMPING)
        if 1.0 >= self._eps4 * frob2[0]:     # False for nan or inf (a singular J J^T)
            return out
        if self.rows is not None:
            gram = gram[self.rows]
        lam2 = damping(float(np.linalg.eigvalsh(gram)[0]), self.epsilon, self.max_damping)
        if lam2 > 0.0:
            out = self.law(q, *args, np.array([lam2]))[0]
        return out

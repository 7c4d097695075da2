"""What all controllers share: the reference they read, gain validation, model evaluation.

A controller is configured once (model, gains) and then called every control tick with the
measured state and the current reference; it keeps no state between ticks.

Error convention used throughout the package: e = q_d - q (or x_d - x) and
edot = qd_d - qd, with feedback +Kv edot + Kp e. Murray, Li & Sastry (and seeds 001, 002)
write -Kv edot - Kp e with e = q - q_d: the same law with the sign folded into e.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from operator import itemgetter
from typing import Any, ClassVar, Protocol

import numpy as np
from generator.errors import GeneratorError

from .trajectories.base import JointSample, TaskSample

__all__ = [
    "ControllerError",
    "GainError",
    "MissingReferenceError",
    "RobotModel",
    "Reference",
    "Controller",
    "gain_matrix",
    "compact_gain",
    "gain_times",
    "model_evaluator",
    "default_task_rows",
    "JointTerms",
]


class ControllerError(GeneratorError):
    """Base of every error raised by the controllers package (a GeneratorError, the project's
    one exception base, so cli.py reports it like any other: one line, exit status 2)."""


class GainError(ControllerError, ValueError):
    """A gain has the wrong shape, is not finite, or is not positive (semi)definite."""


class MissingReferenceError(ControllerError, ValueError):
    """A controller was given a reference without the part (joint or task) it needs."""


class RobotModel(Protocol):
    """The part of a generated model (``generator.load``) that controllers use."""

    name: str
    n: int

    def M(self, q: np.ndarray) -> np.ndarray: ...
    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray: ...
    def G(self, q: np.ndarray) -> np.ndarray: ...
    def J(self, q: np.ndarray) -> np.ndarray: ...
    def Jdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray: ...
    def fk(self, q: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True, slots=True)
class Reference:
    """What the controller should follow at this tick: a joint target, a task target, or both."""

    joint: JointSample | None = None
    task: TaskSample | None = None


class Controller(ABC):
    """Common base: the robot model, what the output is, which reference it reads.

    Subclasses set ``output`` ("torque" [N m] or "velocity" [rad/s]) and ``space``
    ("joint" or "task", the part of :class:`Reference` they read), and implement
    :meth:`command`.
    """

    output: ClassVar[str]
    space: ClassVar[str]

    def __init__(self, robot: RobotModel):
        self.robot = robot
        self.n = int(robot.n)

    @abstractmethod
    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        """Joint torques [N m] or joint velocities [rad/s] for state (q, qd) and reference ref."""

    def _joint(self, ref: Reference) -> JointSample:
        if ref.joint is None:
            raise MissingReferenceError(
                f"{type(self).__name__} follows a joint-space reference, but the reference has none; "
                "convert a task trajectory with controllers.ik.joint_trajectory_from_task")
        return ref.joint

    def _task(self, ref: Reference) -> TaskSample:
        if ref.task is None:
            raise MissingReferenceError(
                f"{type(self).__name__} follows a task-space reference, but the reference has none; "
                "wrap a joint trajectory with controllers.references.JointReference to add one")
        return ref.task

    def __repr__(self) -> str:
        return f"{type(self).__name__}(robot={getattr(self.robot, 'name', '?')!r})"


def gain_matrix(value: float | Sequence[float] | np.ndarray, size: int, name: str, *,
                semidefinite: bool = False, below: float | None = None) -> np.ndarray:
    """Validate a gain and return it as a (size, size) symmetric matrix.

    value: a scalar (times the identity), a vector of ``size`` (a diagonal) or a
    (size, size) symmetric matrix. It must be finite and positive definite (positive
    semidefinite when ``semidefinite``); with ``below``, every eigenvalue must be < below.
    Raises GainError naming the gain, the shape received and what would be valid.
    """
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        K = float(a) * np.eye(size)
    elif a.shape == (size,):
        K = np.diag(a)
    elif a.shape == (size, size):
        K = a.copy()
    else:
        raise GainError(f"{name}: expected a scalar, a vector of {size} or a {size}x{size} matrix, got shape {a.shape}")
    if not np.all(np.isfinite(K)):
        raise GainError(f"{name}: values must be finite, got {value!r}")
    if not np.allclose(K, K.T, rtol=1e-10, atol=1e-12):
        raise GainError(f"{name}: a gain matrix must be symmetric, got {K.tolist()}")
    eig = np.linalg.eigvalsh(K)
    if semidefinite:
        if eig[0] < 0.0:
            raise GainError(f"{name}: must be positive semidefinite, but has eigenvalue {eig[0]:.6g}")
    elif eig[0] <= 0.0:
        raise GainError(f"{name}: must be positive definite, but has eigenvalue {eig[0]:.6g}")
    if below is not None and eig[-1] >= below:
        raise GainError(f"{name}: every eigenvalue must be < {below:g}, but the largest is {eig[-1]:.6g}")
    return K


def compact_gain(K: np.ndarray) -> np.ndarray:
    """The cheapest form of a validated gain for the tick: its diagonal if K is diagonal, else K.

    Apply it with :func:`gain_times`.
    """
    if np.count_nonzero(K - np.diag(np.diag(K))) == 0:
        return np.diag(K).copy()
    return K


def gain_times(K: np.ndarray, e: np.ndarray) -> np.ndarray:
    """K e for a gain in the form :func:`compact_gain` returns (1-D diagonal or 2-D matrix)."""
    return K * e if K.ndim == 1 else K @ e


_TERM_ORDER = ("M", "C", "G", "J", "Jdot", "fk")


def model_evaluator(robot: RobotModel, names: Sequence[str]) -> Callable[[np.ndarray, np.ndarray], tuple[Any, ...]]:
    """A function (q, qd) -> the model terms ``names`` (from M, C, G, J, Jdot, fk), in that order.

    Uses the fused ``robot.all(q, qd)`` when the model has one (a mapping with those keys,
    or a tuple in the order M, C, G, J, Jdot, fk; which one is found by one call at q = 0
    here, not per tick), otherwise calls only the terms needed.
    """
    unknown = [n for n in names if n not in _TERM_ORDER]
    if unknown:
        raise ControllerError(f"unknown model terms {unknown}; known: {', '.join(_TERM_ORDER)}")
    fused = getattr(robot, "all", None)
    if callable(fused):
        zero = np.zeros(int(robot.n))
        keys = tuple(names) if isinstance(fused(zero, zero), Mapping) else tuple(_TERM_ORDER.index(n) for n in names)
        if keys == tuple(range(len(_TERM_ORDER))):
            return lambda q, qd: tuple(fused(q, qd))
        pick = itemgetter(*keys)
        if len(keys) == 1:
            return lambda q, qd: (pick(fused(q, qd)),)
        return lambda q, qd: pick(fused(q, qd))

    calls = []
    for n in names:
        f = getattr(robot, n)
        calls.append((f, n in ("C", "Jdot")))

    def evaluate(q: np.ndarray, qd: np.ndarray) -> tuple[Any, ...]:
        return tuple(f(q, qd) if with_qd else f(q) for f, with_qd in calls)

    return evaluate


def default_task_rows(robot: RobotModel) -> tuple[int, ...]:
    """Rows of J = [v; w] a task-space controller should control on this robot.

    The full pose (0..5) for arms with 6 or more joints. For fewer joints, the position
    rows that the joints can move at all (e.g. (0, 1) for an arm in the x-y plane), found
    from J at a generic configuration, at most n of them.
    """
    n = int(robot.n)
    if n >= 6:
        return (0, 1, 2, 3, 4, 5)
    q = np.linspace(0.3, 0.9, n)  # generic: no joint at 0 or at a multiple of pi/2
    J = np.asarray(robot.J(q))
    rows = tuple(i for i in range(3) if float(np.max(np.abs(J[i]))) > 1e-9)
    return rows[:n]


class JointTerms:
    """The joint-level terms a model may declare besides M, C, G: motor armature [kg m^2]
    (adds diag(armature) to M) and friction viscous * qd + coulomb * sign(qd) [N m].

    The generated inverse and forward dynamics include them (DESIGN.md: tau = M qdd + C qd
    + G + friction and armature), so model-based torque controllers add them too.
    ``active`` is False when the model declares none, and then :meth:`torque` is not needed.
    """

    def __init__(self, robot: RobotModel):
        n = int(robot.n)

        def vector(name: str) -> np.ndarray | None:
            v = np.asarray(getattr(robot, name, np.zeros(n)), dtype=float)
            return v.copy() if v.shape == (n,) and np.any(v != 0.0) else None

        self.armature, self.viscous, self.coulomb = vector("armature"), vector("viscous"), vector("coulomb")
        self.active = any(v is not None for v in (self.armature, self.viscous, self.coulomb))

    def torque(self, qdd: np.ndarray, qd: np.ndarray, direction: np.ndarray | None = None) -> np.ndarray:
        """armature * qdd + viscous * qd + coulomb * sign(direction) [N m].

        direction: the joint velocity whose sign the Coulomb term follows, by default the
        measured qd. Controllers pass the desired joint velocity: the measured one flips sign
        inside a control period near rest, and a compensation held for the whole period then
        leaves up to twice the Coulomb torque uncancelled (the arm never settles).
        """
        out = np.zeros_like(qd, dtype=float)
        if self.armature is not None:
            out += self.armature * qdd
        if self.viscous is not None:
            out += self.viscous * qd
        if self.coulomb is not None:
            out += self.coulomb * np.sign(qd if direction is None else direction)
        return out

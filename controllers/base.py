"""What all controllers share: the reference they read, gain validation, model evaluation.

A controller is configured once (model, gains) and then called every control tick with the
measured state and the current reference; it keeps no state between ticks.

Error convention used throughout the package: e = q_d - q (or x_d - x) and
edot = qd_d - qd, with feedback +Kv edot + Kp e. Murray, Li & Sastry ("A Mathematical
Introduction to Robotic Manipulation", 1994, section 4.5) write -Kv edot - Kp e with
e = q - q_d: the same law with the sign folded into e. (A text that defines e = q_d - q and
then feeds back -Kv edot - Kp e has positive feedback: :class:`ComputedTorque` offers that
literal form as ``sign="as_printed"`` to show how it diverges.)
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from operator import itemgetter
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from generator import joint_law
from generator.errors import GeneratorError

from .trajectories.base import JointSample, TaskSample

__all__ = [
    "ControllerError",
    "GainError",
    "MissingReferenceError",
    "RobotModel",
    "MODEL_MEMBERS",
    "require_model",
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


@runtime_checkable
class RobotModel(Protocol):
    """Everything of a generated model (``generator.load``) that this package uses.

    Shapes for n joints: vectors (n,), M and C (n, n), J and Jdot (6, n), fk (4, 4).
    ``isinstance(robot, RobotModel)`` checks that every member is present;
    :func:`require_model` turns a missing one into a ControllerError naming it.
    """

    name: str
    n: int
    joint_names: list[str]       # (n,) in chain order
    gravity: np.ndarray          # (3,) gravity in the base frame [m/s^2]
    lower: np.ndarray            # (n,) joint lower limits [rad or m], -inf when none
    upper: np.ndarray            # (n,) joint upper limits [rad or m], +inf when none
    velocity_limit: np.ndarray   # (n,) [rad/s or m/s], +inf when none
    effort_limit: np.ndarray     # (n,) [N m or N], +inf when none
    armature: np.ndarray         # (n,) reflected motor inertia [kg m^2 or kg]
    viscous: np.ndarray          # (n,) viscous friction [N m s/rad or N s/m]
    coulomb: np.ndarray          # (n,) Coulomb friction [N m or N]

    def M(self, q: np.ndarray) -> np.ndarray: ...
    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray: ...
    def G(self, q: np.ndarray) -> np.ndarray: ...
    def J(self, q: np.ndarray) -> np.ndarray: ...
    def Jdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray: ...
    def fk(self, q: np.ndarray) -> np.ndarray: ...
    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray: ...
    def all(self, q: np.ndarray, qd: np.ndarray) -> tuple[Any, ...]: ...


MODEL_MEMBERS: tuple[str, ...] = ("name", "n", "joint_names", "gravity", "lower", "upper", "velocity_limit",
                                  "effort_limit", "armature", "viscous", "coulomb", "M", "C", "G", "J", "Jdot", "fk",
                                  "forward_dynamics", "all")


_METHODS = frozenset(("M", "C", "G", "J", "Jdot", "fk", "forward_dynamics", "all"))


def require_model(robot: object) -> RobotModel:
    """``robot`` itself if it has every member of :class:`RobotModel`, else a ControllerError
    naming the missing members (no member is ever replaced by a default)."""
    if isinstance(robot, RobotModel):
        return robot
    missing = [m for m in MODEL_MEMBERS if getattr(robot, m, None) is None
               or (m in _METHODS and not callable(getattr(robot, m)))]
    raise ControllerError(f"{type(robot).__name__} is not a robot model for the controllers: it lacks "
                          f"{', '.join(missing)} (a model from generator.load has all of "
                          f"{', '.join(MODEL_MEMBERS)})")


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
        self.robot = require_model(robot)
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
        return f"{type(self).__name__}(robot={self.robot.name!r})"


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
_FIELD_NAMES = {"fk": "T"}  # the name of the tip pose in the named tuple ``robot.all`` returns


def model_evaluator(robot: RobotModel, names: Sequence[str]) -> Callable[[np.ndarray, np.ndarray], tuple[Any, ...]]:
    """A function (q, qd) -> the model terms ``names`` (from M, C, G, J, Jdot, fk), in that order.

    Picks them from one fused ``robot.all(q, qd)`` call, which returns M, C, G, J, Jdot and
    the tip pose in that order: a plain tuple (indexed by position) or a named tuple (indexed
    by its field names, the tip pose being field ``T``). Which of the two is found by one call
    at construction, not per tick.
    """
    unknown = [n for n in names if n not in _TERM_ORDER]
    if unknown:
        raise ControllerError(f"unknown model terms {unknown}; known: {', '.join(_TERM_ORDER)}")
    require_model(robot)
    fused = robot.all
    n = int(robot.n)
    probe = fused(np.zeros(n), np.zeros(n))
    fields = getattr(probe, "_fields", None)
    if fields is None:
        if len(probe) != len(_TERM_ORDER):
            raise ControllerError(f"{robot.name}: robot.all returned {len(probe)} terms, expected "
                                  f"{len(_TERM_ORDER)} ({', '.join(_TERM_ORDER)})")
        keys = tuple(_TERM_ORDER.index(name) for name in names)
    else:
        wanted = [name if name in fields else _FIELD_NAMES.get(name, name) for name in names]
        absent = [w for w in wanted if w not in fields]
        if absent:
            raise ControllerError(f"{robot.name}: robot.all has fields {', '.join(fields)}, not {', '.join(absent)}")
        keys = tuple(fields.index(w) for w in wanted)
    pick = itemgetter(*keys)
    if len(keys) == 1:
        return lambda q, qd: (pick(fused(q, qd)),)
    return lambda q, qd: pick(fused(q, qd))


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
    """The joint-level terms a model declares besides M, C, G: motor armature [kg m^2]
    (adds diag(armature) to M) and viscous and Coulomb friction [N m].

    The law is :func:`generator.joint_law.joint_torque`, the one definition the emitted
    inverse and forward dynamics use too, so model-based torque controllers add exactly
    what the model's equation of motion contains. ``active`` is False when the model
    declares none (all zero), and then :meth:`torque` is not needed.
    """

    def __init__(self, robot: RobotModel):
        require_model(robot)
        n = int(robot.n)

        def vector(name: str) -> np.ndarray:
            v = np.asarray(getattr(robot, name), dtype=float)
            if v.shape != (n,):
                raise ControllerError(f"{robot.name}: robot.{name} has shape {v.shape}, expected ({n},)")
            return v.copy()

        self.armature, self.viscous, self.coulomb = vector("armature"), vector("viscous"), vector("coulomb")
        self.active = bool(np.any(self.armature) or np.any(self.viscous) or np.any(self.coulomb))
        self.friction_active = bool(np.any(self.viscous) or np.any(self.coulomb))

    def torque(self, qdd: np.ndarray, qd: np.ndarray, direction: np.ndarray | None = None) -> np.ndarray:
        """armature * qdd + viscous * qd + coulomb * sign(direction) [N m], each (n,).

        direction: the joint velocity whose sign the Coulomb term follows, by default the
        measured qd. Controllers pass the desired joint velocity: the measured one flips sign
        inside a control period near rest, and a compensation held for the whole period then
        leaves up to twice the Coulomb torque uncancelled (the arm never settles).
        """
        return np.asarray(joint_law.joint_torque(qdd, qd, self.armature, self.viscous, self.coulomb, np.sign,
                                                 direction), dtype=float)

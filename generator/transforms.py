"""Elementary rigid transforms, shared by the description, the derivation and the check.

A fixed transform is kept as a tuple of :class:`Step` (translations along and rotations about
the axes of the current frame, applied left to right), so that a DH table keeps its structure
and its lengths can become symbols for the LaTeX document. ``steps_matrix`` evaluates one
numerically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Literal

import numpy as np

StepKind = Literal["tx", "ty", "tz", "rx", "ry", "rz"]

# Angles this close to a multiple of pi/2 get exact sine and cosine (0, +1, -1). The float
# nearest to pi/2 is 6e-17 away from it, so DH tables written with 1.5707963267948966 keep
# exact zeros (smaller generated code) while URDF values such as 1.5708 stay as written.
EXACT_ANGLE_TOL = 1e-12


@dataclass(frozen=True)
class Step:
    """One elementary transform: ``kind`` in tx, ty, tz [m] or rx, ry, rz [rad].

    ``symbol`` names the parameter when the derivation is asked for symbolic parameters
    (DH lengths such as ``a_2``); ``None`` keeps it numeric.
    """

    kind: StepKind
    value: float
    symbol: str | None = None


def quarter_turns(angle: float) -> int | None:
    """The integer k with angle = k pi/2 (within EXACT_ANGLE_TOL), else None."""
    k = round(angle / (math.pi / 2))
    if abs(angle - k * math.pi / 2) <= EXACT_ANGLE_TOL:
        return k
    return None


# The largest tolerance a description may ask for with ``snap_angles:`` [rad].
SNAP_ANGLES_MAX = 1e-3


def snap_quarter_turns(steps: tuple[Step, ...], tol: float) -> tuple[tuple[Step, ...], float]:
    """``steps`` with every rotation within ``tol`` of a multiple of pi/2 made that multiple, and
    the largest change made [rad] (0.0 when none)."""
    out, largest = [], 0.0
    for step in steps:
        if step.kind[0] == "r" and step.symbol is None:
            k = round(step.value / (math.pi / 2))
            change = abs(step.value - k * math.pi / 2)
            if 0.0 < change <= tol:
                step = Step(step.kind, k * (math.pi / 2))
                largest = max(largest, change)
        out.append(step)
    return tuple(out), largest


def cos_sin(angle: float) -> tuple[float, float]:
    """cos and sin of a fixed angle [rad], exact at multiples of pi/2."""
    k = quarter_turns(angle)
    if k is not None:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[k % 4]
    return math.cos(angle), math.sin(angle)


def rotation(axis: str, angle: float) -> np.ndarray:
    """3x3 rotation about the x, y or z axis by ``angle`` [rad]."""
    c, s = cos_sin(angle)
    if axis == "x":
        return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def step_matrix(step: Step) -> np.ndarray:
    """4x4 homogeneous matrix of one step."""
    T = np.eye(4)
    axis = step.kind[1]
    if step.kind[0] == "t":
        T["xyz".index(axis), 3] = step.value
    else:
        T[:3, :3] = rotation(axis, step.value)
    return T


def steps_matrix(steps: Iterable[Step]) -> np.ndarray:
    """4x4 homogeneous matrix of a sequence of steps (applied left to right)."""
    T = np.eye(4)
    for step in steps:
        T = T @ step_matrix(step)
    return T


def xyz_rpy_steps(xyz: Iterable[float], rpy: Iterable[float]) -> tuple[Step, ...]:
    """Steps of a URDF origin: translate by xyz, then R = Rz(yaw) Ry(pitch) Rx(roll)."""
    x, y, z = (float(v) for v in xyz)
    roll, pitch, yaw = (float(v) for v in rpy)
    steps = [Step("tx", x), Step("ty", y), Step("tz", z), Step("rz", yaw), Step("ry", pitch),
             Step("rx", roll)]
    return tuple(s for s in steps if s.value != 0.0)


def rpy_matrix(rpy: Iterable[float]) -> np.ndarray:
    """3x3 rotation R = Rz(yaw) Ry(pitch) Rx(roll) of URDF roll-pitch-yaw angles [rad]."""
    roll, pitch, yaw = (float(v) for v in rpy)
    return rotation("z", yaw) @ rotation("y", pitch) @ rotation("x", roll)


def axis_angle_matrix(axis: Iterable[float], angle: float) -> np.ndarray:
    """3x3 rotation about a unit ``axis`` by ``angle`` [rad] (Rodrigues)."""
    a = np.asarray(list(axis), dtype=float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)


"""Rotations and rigid motions: hat/vee, exp/log on SO(3) and SE(3), adjoints, twist frames.

Twist coordinates follow Murray, Li and Sastry (MLS): ``xi = [v; w]``. Three frames for a
twist of the tip appear in this package, and the difference matters:

- *body* twist ``V^b`` (MLS): ``[R^T pdot; w_b]``, both in tip axes;
- *spatial* twist ``V^s = Ad_g V^b`` (MLS): ``[pdot - w x p; w]``; its linear part is the
  velocity of the (imaginary) body point at the base origin, not of the tip;
- *tip-world* twist ``[pdot; w]`` in base axes: what the generated ``robot.J(q)`` returns
  (Pinocchio's LOCAL_WORLD_ALIGNED). Controllers in this package work in this one.

:func:`spatial_to_tip_world` and :func:`body_to_tip_world` convert between them.
Every function takes and returns NumPy arrays; angles in [rad], lengths in [m].
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "hat",
    "vee",
    "so3_exp",
    "so3_log",
    "so3_right_jacobian",
    "se3_exp",
    "se3_log",
    "se3_inverse",
    "adjoint",
    "rotation_error",
    "pose_error",
    "body_to_tip_world",
    "spatial_to_tip_world",
    "tip_world_to_spatial",
    "rpy_to_matrix",
    "pose",
]

# Below this angle [rad] the series expansions replace the closed forms.
_SMALL = 1e-6
# Above pi minus this [rad] the rotation axis is taken from the symmetric part of R.
_NEAR_PI = 1e-4


def hat(w: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix ``[w]x`` with ``[w]x a = w x a`` (w: 3-vector)."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def vee(W: np.ndarray) -> np.ndarray:
    """Inverse of :func:`hat` (antisymmetric part of W, as a 3-vector)."""
    return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rotation matrix exp([w]x) for a rotation vector w [rad] (Rodrigues' formula)."""
    w = np.asarray(w, dtype=float)
    theta = math.sqrt(float(w @ w))
    W = hat(w)
    if theta < _SMALL:
        a, b = 1.0 - theta * theta / 6.0, 0.5 - theta * theta / 24.0
    else:
        a, b = math.sin(theta) / theta, (1.0 - math.cos(theta)) / (theta * theta)
    return np.eye(3) + a * W + b * (W @ W)


def so3_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector w [rad], |w| in [0, pi], with so3_exp(w) = R.

    Accurate near the identity (series) and near pi (axis from the symmetric part of R,
    sign from the antisymmetric part); at exactly pi either of the two answers is valid.
    """
    R = np.asarray(R, dtype=float)
    cos_theta = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    cos_theta = min(1.0, max(-1.0, cos_theta))
    theta = math.acos(cos_theta)
    s = vee(R)  # = sin(theta) * axis
    if theta < _SMALL:
        return (1.0 + theta * theta / 6.0) * s
    if theta < math.pi - _NEAR_PI:
        return (theta / math.sin(theta)) * s
    # Near pi: (R + R^T)/2 - cos(theta) I = (1 - cos(theta)) a a^T.
    B = 0.5 * (R + R.T) - cos_theta * np.eye(3)
    k = int(np.argmax(np.diag(B)))
    axis = B[:, k] / math.sqrt(max(B[k, k], 1e-300))
    axis /= np.linalg.norm(axis)
    if float(axis @ s) < 0.0:
        axis = -axis
    return theta * axis


def so3_right_jacobian(w: np.ndarray) -> np.ndarray:
    """Right Jacobian Jr(w) of SO(3): d/dt exp(w) = exp(w) [Jr(w) wdot]x.

    So the body angular velocity of R(t) = R0 exp(w(t)) is Jr(w) wdot.
    """
    w = np.asarray(w, dtype=float)
    theta = math.sqrt(float(w @ w))
    W = hat(w)
    if theta < _SMALL:
        a, b = 0.5 - theta * theta / 24.0, 1.0 / 6.0 - theta * theta / 120.0
    else:
        a = (1.0 - math.cos(theta)) / (theta * theta)
        b = (theta - math.sin(theta)) / (theta ** 3)
    return np.eye(3) - a * W + b * (W @ W)


def _v_matrix(w: np.ndarray, theta: float, W: np.ndarray) -> np.ndarray:
    if theta < _SMALL:
        a, b = 0.5 - theta * theta / 24.0, 1.0 / 6.0 - theta * theta / 120.0
    else:
        a = (1.0 - math.cos(theta)) / (theta * theta)
        b = (theta - math.sin(theta)) / (theta ** 3)
    return np.eye(3) + a * W + b * (W @ W)


def se3_exp(xi: np.ndarray) -> np.ndarray:
    """4x4 transform exp(xi^) for twist coordinates xi = [v; w] (MLS order)."""
    xi = np.asarray(xi, dtype=float)
    v, w = xi[:3], xi[3:]
    theta = math.sqrt(float(w @ w))
    W = hat(w)
    g = np.eye(4)
    g[:3, :3] = so3_exp(w)
    g[:3, 3] = _v_matrix(w, theta, W) @ v
    return g


def se3_log(g: np.ndarray) -> np.ndarray:
    """Twist coordinates xi = [v; w] with se3_exp(xi) = g (|w| <= pi)."""
    g = np.asarray(g, dtype=float)
    w = so3_log(g[:3, :3])
    theta = math.sqrt(float(w @ w))
    W = hat(w)
    if theta < _SMALL:
        c = 1.0 / 12.0 + theta * theta / 720.0
    else:
        half = 0.5 * theta
        c = (1.0 - half / math.tan(half)) / (theta * theta)
    V_inv = np.eye(3) - 0.5 * W + c * (W @ W)
    out = np.empty(6)
    out[:3] = V_inv @ g[:3, 3]
    out[3:] = w
    return out


def se3_inverse(g: np.ndarray) -> np.ndarray:
    """Inverse of a 4x4 rigid transform, without a general matrix inverse."""
    R, p = g[:3, :3], g[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -(R.T @ p)
    return out


def adjoint(g: np.ndarray) -> np.ndarray:
    """6x6 adjoint Ad_g = [[R, p^ R], [0, R]] mapping body to spatial twists (MLS order)."""
    R, p = g[:3, :3], g[:3, 3]
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[3:, 3:] = R
    A[:3, 3:] = hat(p) @ R
    return A


def rotation_error(R_desired: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Orientation error as a rotation vector in base axes, log(R_d R^T)^vee [rad].

    Zero when R = R_desired; rotating R about this vector by its norm gives R_desired.
    """
    return so3_log(R_desired @ R.T)


def pose_error(g_desired: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Tip pose error [p_d - p [m]; log(R_d R^T)^vee [rad]], both in base axes.

    The form resolved-acceleration control and inverse kinematics feed back: its time
    derivative is approximately the twist error [pdot_d - pdot; w_d - w] (exactly for the
    position part, to first order in the angle for the orientation part).
    """
    out = np.empty(6)
    out[:3] = g_desired[:3, 3] - g[:3, 3]
    out[3:] = so3_log(g_desired[:3, :3] @ g[:3, :3].T)
    return out


def body_to_tip_world(g: np.ndarray, xi_body: np.ndarray) -> np.ndarray:
    """Body twist [v_b; w_b] (tip axes) -> tip-world twist [pdot; w] (base axes).

    The tip-world form is what ``robot.J(q) @ qd`` returns; it is blockdiag(R, R) xi_body.
    """
    R = g[:3, :3]
    out = np.empty(6)
    out[:3] = R @ xi_body[:3]
    out[3:] = R @ xi_body[3:]
    return out


def spatial_to_tip_world(p: np.ndarray, xi_spatial: np.ndarray) -> np.ndarray:
    """MLS spatial twist [v_s; w] -> [pdot; w] at the point p [m] (both in base axes).

    v_s is the velocity of the body point at the base origin, so pdot = v_s + w x p.
    """
    out = np.array(xi_spatial, dtype=float)
    out[:3] += np.cross(xi_spatial[3:], p)
    return out


def tip_world_to_spatial(p: np.ndarray, xi_tip: np.ndarray) -> np.ndarray:
    """Inverse of :func:`spatial_to_tip_world`: [pdot; w] at p -> MLS spatial twist."""
    out = np.array(xi_tip, dtype=float)
    out[:3] -= np.cross(xi_tip[3:], p)
    return out


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF roll-pitch-yaw [rad]: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return so3_exp([0.0, 0.0, yaw]) @ so3_exp([0.0, pitch, 0.0]) @ so3_exp([roll, 0.0, 0.0])


def pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """4x4 transform from a rotation matrix R and a position p [m]."""
    g = np.eye(4)
    g[:3, :3] = R
    g[:3, 3] = p
    return g

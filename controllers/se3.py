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
    "error_twist",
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
# Above pi minus this [rad] the rotation axis is taken from the symmetric part of R. At 3 pi/4
# both forms are accurate to about 1e-16: theta / sin(theta) * s loses eps / sin(theta) as the
# angle nears pi (1e-12 at pi - 1e-4), the symmetric part loses eps / (1 - cos(theta)) near 0.
_NEAR_PI = math.pi / 4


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

    The angle is atan2(|s|, cos) with s the antisymmetric part, accurate at every angle;
    near pi the axis comes from the symmetric part of R (sign from s); at exactly pi
    either of the two answers is valid. Scalar arithmetic: this runs every control tick.
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(R, dtype=float).tolist()
    sx, sy, sz = 0.5 * (r21 - r12), 0.5 * (r02 - r20), 0.5 * (r10 - r01)  # sin(theta) * axis
    cos_theta = 0.5 * (r00 + r11 + r22 - 1.0)
    sin_theta = math.sqrt(sx * sx + sy * sy + sz * sz)
    theta = math.atan2(sin_theta, cos_theta)
    if theta < _SMALL:
        k = 1.0 + theta * theta / 6.0
        return np.array([k * sx, k * sy, k * sz])
    if theta < math.pi - _NEAR_PI:
        k = theta / sin_theta
        return np.array([k * sx, k * sy, k * sz])
    # Near pi: (R + R^T)/2 - cos(theta) I = (1 - cos(theta)) a a^T.
    R = np.asarray(R, dtype=float)
    B = 0.5 * (R + R.T) - cos_theta * np.eye(3)
    i = int(np.argmax(np.diag(B)))
    axis = B[:, i] / math.sqrt(max(float(B[i, i]), 1e-300))
    axis /= np.linalg.norm(axis)
    if axis[0] * sx + axis[1] * sy + axis[2] * sz < 0.0:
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


def _v_inverse_times(w: np.ndarray, p: np.ndarray) -> tuple[float, float, float]:
    """V(w)^-1 p = p - 1/2 w x p + c w x (w x p), the translation part of the SE(3) log."""
    wx, wy, wz = float(w[0]), float(w[1]), float(w[2])
    px, py, pz = float(p[0]), float(p[1]), float(p[2])
    theta = math.sqrt(wx * wx + wy * wy + wz * wz)
    if theta < _SMALL:
        c = 1.0 / 12.0 + theta * theta / 720.0
    else:
        half = 0.5 * theta
        c = (1.0 - half * math.cos(half) / math.sin(half)) / (theta * theta)
    ax, ay, az = wy * pz - wz * py, wz * px - wx * pz, wx * py - wy * px  # w x p
    bx, by, bz = wy * az - wz * ay, wz * ax - wx * az, wx * ay - wy * ax  # w x (w x p)
    return px - 0.5 * ax + c * bx, py - 0.5 * ay + c * by, pz - 0.5 * az + c * bz


def se3_log(g: np.ndarray) -> np.ndarray:
    """Twist coordinates xi = [v; w] with se3_exp(xi) = g (|w| <= pi)."""
    g = np.asarray(g, dtype=float)
    w = so3_log(g[:3, :3])
    out = np.empty(6)
    out[:3] = _v_inverse_times(w, g[:3, 3])
    out[3:] = w
    return out


def error_twist(g: np.ndarray, g_desired: np.ndarray) -> np.ndarray:
    """MLS's body error twist log(g^-1 g_d)^vee, expressed as a tip-world twist [v; w].

    Equals blockdiag(R, R) se3_log(se3_inverse(g) @ g_desired), computed without the
    inverse: conjugating by R gives w = log(R_d R^T)^vee and v = V(w)^-1 (p_d - p), both in
    base axes. A pure rotation error (p_d = p) gives v = 0.
    """
    e = pose_error(g_desired, g)
    e[:3] = _v_inverse_times(e[3:], e[:3])
    return e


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
    position part, to first order in the angle for the orientation part). Scalar
    arithmetic on the two transforms: this runs every control tick.
    """
    (a00, a01, a02, ax), (a10, a11, a12, ay), (a20, a21, a22, az), _ = np.asarray(g_desired, dtype=float).tolist()
    (b00, b01, b02, bx), (b10, b11, b12, by), (b20, b21, b22, bz), _ = np.asarray(g, dtype=float).tolist()
    # E = R_d R^T: E_ij = sum_k a_ik b_jk; only the trace and the antisymmetric part are needed.
    e01 = a00 * b10 + a01 * b11 + a02 * b12
    e10 = a10 * b00 + a11 * b01 + a12 * b02
    e02 = a00 * b20 + a01 * b21 + a02 * b22
    e20 = a20 * b00 + a21 * b01 + a22 * b02
    e12 = a10 * b20 + a11 * b21 + a12 * b22
    e21 = a20 * b10 + a21 * b11 + a22 * b12
    trace = (a00 * b00 + a01 * b01 + a02 * b02) + (a10 * b10 + a11 * b11 + a12 * b12) + (a20 * b20 + a21 * b21 + a22 * b22)
    sx, sy, sz = 0.5 * (e21 - e12), 0.5 * (e02 - e20), 0.5 * (e10 - e01)
    cos_theta = 0.5 * (trace - 1.0)
    sin_theta = math.sqrt(sx * sx + sy * sy + sz * sz)
    theta = math.atan2(sin_theta, cos_theta)
    if theta < _SMALL:
        k = 1.0 + theta * theta / 6.0
    elif theta < math.pi - _NEAR_PI:
        k = theta / sin_theta
    else:
        w = so3_log(np.asarray(g_desired)[:3, :3] @ np.asarray(g)[:3, :3].T)
        return np.array([ax - bx, ay - by, az - bz, w[0], w[1], w[2]])
    return np.array([ax - bx, ay - by, az - bz, k * sx, k * sy, k * sz])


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

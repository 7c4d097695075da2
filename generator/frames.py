"""Frames of fewer operations: a chain re-expressed in modified Denavit-Hartenberg frames.

A URDF places each joint frame where its author found convenient and writes the rotation from
one joint frame to the next as roll, pitch and yaw. Quarter turns cost nothing in the derivation
(their sines and cosines are exact), but two of them written as 1.57079632679 rad make every
entry of the rotation a number, and every product through it a full one. Yet between two joint
axes only two angles are physical: the twist between the axes and, along the later axis, the
angle between the common normals before and after it (Craig, "Introduction to Robotics", 3rd
ed., 2005, sec. 3.4). Everything else is the choice of frames.

:func:`reframed` gives every body two frames of the same link, with z on its joint's axis and x
on the common normal to the next joint's axis: the joint frame where the normal from the
previous axis meets the axis, the link frame (the body's inertia) where the normal to the next
axis does, a translation along the axis (``post``) between them. Each joint's fixed transform
becomes

    origin_i = translation t_i, then Rz(phi_i) Rx(alpha_i) Rz(theta_i)

with phi_i zero up to rounding from the second joint on (the previous x axis lies on the normal)
and theta_i about the joint's own axis, which the derivation folds into the joint's angle (cos
and sin of q_i + theta_i, derive._fold). What is left is the twist Rx(alpha_i): two of its
entries are zero whatever alpha is, and all four are exact at a quarter turn; t_i lies along
the previous axis and the normal. The inertias are carried into the new link frames and the
tool transform onto the last one. The joint variables and their senses, the base frame, gravity,
the joint quantities and every output (M, C, G, the torques, the tip's pose, J, Jdot) are
unchanged; only the internal frames differ, by rotations about and translations along the
joints' own axes, which commute with the joints' motions.

The new parameters are computed in double precision, so the outputs agree with those of the
chain as given to the rounding of the arithmetic. derive.kinematics reframes a numeric
derivation whose frames are not minimal already (:func:`derivation_chain`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .description import Chain, Inertial
from .transforms import EXACT_ANGLE_TOL, Step, steps_matrix

# A direction or length below this is zero: the common normal of two axes closer to parallel
# than this (sine of their angle) is not unique, and one through the current origin is taken.
PARALLEL_TOL = 1e-9
# Translations below this fraction of the chain's largest one are rounding residue [m / m].
LENGTH_TOL = 1e-14
# Angles closer than this to zero are rounding residue [rad]; the derivation treats angles
# within transforms.EXACT_ANGLE_TOL of a quarter turn as exact in any case.
ANGLE_TOL = 1e-14


def _rotation_taking_z_to(a: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit vector ``a`` and whose first column is the
    part of ``x_hint`` perpendicular to ``a`` (any perpendicular when that is zero)."""
    x = x_hint - (x_hint @ a) * a
    if np.linalg.norm(x) < PARALLEL_TOL:
        # the coordinate axis least aligned with a, made perpendicular
        e = np.eye(3)[int(np.argmin(np.abs(a)))]
        x = e - (e @ a) * a
    x = x / np.linalg.norm(x)
    y = np.cross(a, x)
    return np.column_stack([x, y, a])


def _closest(a: np.ndarray, o: np.ndarray, u: np.ndarray, limit: float
             ) -> tuple[float, np.ndarray] | None:
    """The foot t a on the axis through 0 along ``a`` of the common normal with the axis through
    ``o`` along ``u`` (both unit), and the normal's direction (either sense); None when the axes are
    parallel (no unique normal) or so nearly parallel that the foot lies beyond ``limit`` [m]
    (a frame that far would cost the products' precision)."""
    # 1 - (a.u)^2 as |a x u|^2: the former rounds to 0 for axes within 1.5e-8 rad of parallel
    x = np.cross(a, u)
    sine = float(np.linalg.norm(x))
    if sine < PARALLEL_TOL:
        return None
    b_, d, e = float(a @ u), float(-(a @ o)), float(-(u @ o))
    t = (b_ * e - d) / (sine * sine)
    if abs(t) > limit:
        return None
    # the normal's direction from the cross product (well conditioned, unlike the difference
    # of the feet on nearly intersecting axes); its sense is chosen by the caller
    return t, x / sine


def _axes_of(a: np.ndarray, o: np.ndarray, found: tuple[float, np.ndarray] | None) -> np.ndarray:
    """The modified DH axes on the axis through 0 along ``a`` for the next axis through ``o``
    (``found``: _closest of the two): z along a, x along their common normal (for parallel
    axes, the one through 0)."""
    if found is None:
        x = o - (o @ a) * a
        x = _nearer(x, a) if np.linalg.norm(x) >= PARALLEL_TOL else np.array([1.0, 0.0, 0.0])
    else:
        x = _nearer(found[1], a)
    return _rotation_taking_z_to(a, x)


def _nearer(x: np.ndarray, a: np.ndarray) -> np.ndarray:
    """x or -x, whichever is nearer the joint frame's x axis (its y axis if x is
    perpendicular to that, as seen after taking out the axis a)."""
    for e in np.eye(3)[:2]:
        e = e - (e @ a) * a
        d = float(x @ e)
        if abs(d) > PARALLEL_TOL:
            return x if d > 0 else -x
    return x


def _transform(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _inverse(T: np.ndarray) -> np.ndarray:
    """The inverse of a rigid transform (R^T, -R^T p)."""
    return _transform(T[:3, :3].T, -T[:3, :3].T @ T[:3, 3])


def _rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _zxz(R: np.ndarray) -> tuple[float, float, float]:
    """Angles (phi, alpha, theta) with R = Rz(phi) Rx(alpha) Rz(theta), phi in [-pi/2, pi/2].

    phi comes from R's third column; theta from the first row of Rz(-phi) R, so that theta
    makes up for any error in phi when alpha is small (phi alone is ill-conditioned there)."""
    if math.hypot(R[0, 2], R[1, 2]) < ANGLE_TOL:
        phi = 0.0                                  # alpha 0 or pi: theta takes the whole turn
    else:
        phi = math.atan2(R[0, 2], -R[1, 2])
        if abs(phi) > math.pi / 2:                 # Rz(phi - pi) Rx(-alpha) Rz(theta + pi)
            phi -= math.copysign(math.pi, phi)
    M = R if phi == 0.0 else _rz(-phi) @ R
    alpha = math.atan2(-M[1, 2], M[2, 2])
    theta = math.atan2(-M[0, 1], M[0, 0])
    return phi, alpha, theta


def _zyx(R: np.ndarray) -> tuple[float, float, float]:
    """Angles (yaw, pitch, roll) with R = Rz(yaw) Ry(pitch) Rx(roll); roll from Rz(-yaw) R, as
    theta in _zxz."""
    yaw = math.atan2(R[1, 0], R[0, 0]) if math.hypot(R[0, 0], R[1, 0]) >= ANGLE_TOL else 0.0
    M = R if yaw == 0.0 else _rz(-yaw) @ R
    pitch = math.atan2(-M[2, 0], M[0, 0])
    roll = math.atan2(-M[1, 2], M[1, 1])
    return yaw, pitch, roll


def _angle(v: float) -> float:
    return 0.0 if abs(v) < ANGLE_TOL else v


def _translation_steps(p: np.ndarray, scale: float) -> list[Step]:
    return [Step(k, float(v)) for k, v in zip(("tx", "ty", "tz"), p) if abs(v) > LENGTH_TOL * scale]


def _origin_steps(T: np.ndarray, scale: float) -> tuple[Step, ...]:
    phi, alpha, theta = (_angle(v) for v in _zxz(T[:3, :3]))
    steps = _translation_steps(T[:3, 3], scale)
    steps += [Step(k, v) for k, v in (("rz", phi), ("rx", alpha), ("rz", theta)) if v != 0.0]
    return tuple(steps)


def _tool_steps(T: np.ndarray, scale: float) -> tuple[Step, ...]:
    yaw, pitch, roll = (_angle(v) for v in _zyx(T[:3, :3]))
    steps = _translation_steps(T[:3, 3], scale)
    steps += [Step(k, v) for k, v in (("rz", yaw), ("ry", pitch), ("rx", roll)) if v != 0.0]
    return tuple(steps)


def _inertial(link: Inertial, T: np.ndarray) -> Inertial:
    """The link's inertial in a frame where its link frame sits at T."""
    R, p = T[:3, :3], T[:3, 3]
    com = R @ np.asarray(link.com, dtype=float) + p
    I = R @ link.tensor() @ R.T
    I = (I + I.T) / 2.0
    return Inertial(link.mass, tuple(float(v) for v in com),
                    (float(I[0, 0]), float(I[0, 1]), float(I[0, 2]), float(I[1, 1]),
                     float(I[1, 2]), float(I[2, 2])))


def axis_tail(steps: tuple[Step, ...], axis: tuple[float, float, float]
              ) -> tuple[tuple[Step, ...], float] | None:
    """``steps`` without the rotations about the joint axis at their end, and those rotations'
    angle about ``axis`` (which must be +-e_k); None when the axis is not one or the steps do
    not end in such a rotation. Translations along the axis among them stay (they commute with
    the rotations); the revolute joint's angle absorbs the angle (derive._fold)."""
    nz = [k for k, v in enumerate(axis) if v != 0.0]
    if len(nz) != 1 or abs(axis[nz[0]]) != 1.0:
        return None
    letter, sign = "xyz"[nz[0]], 1.0 if axis[nz[0]] > 0 else -1.0
    end = len(steps)
    while end and steps[end - 1].kind[1] == letter:
        end -= 1
    tail = steps[end:]
    if not any(s.kind[0] == "r" for s in tail):
        return None
    rest = steps[:end] + tuple(s for s in tail if s.kind[0] == "t")
    return rest, sign * sum(s.value for s in tail if s.kind[0] == "r")


def derivation_chain(chain: Chain) -> Chain:
    """The chain the numeric derivation works on: :func:`reframed` where the frames are not
    minimal and the new ones represent the chain to rounding, else ``chain`` itself.

    The derivation takes every angle within transforms.EXACT_ANGLE_TOL of a quarter turn as that
    quarter turn (a rule for the angles a description writes). A reframed angle that lands
    farther than rounding (ANGLE_TOL) but within that tolerance from a quarter turn would be
    changed by it, so such a chain keeps its own frames.
    """
    if frames_are_minimal(chain):
        return chain
    new = reframed(chain)
    for steps in [j.origin for j in new.joints] + [new.tool]:
        for step in steps:
            if step.kind[0] == "r":
                off = abs(step.value - round(step.value / (math.pi / 2)) * (math.pi / 2))
                if ANGLE_TOL < off <= EXACT_ANGLE_TOL:
                    return chain
    return new


def frames_are_minimal(chain: Chain) -> bool:
    """True when every fixed rotation between consecutive joint frames, without the rotation about
    a revolute joint's own axis that ends it (the joint's angle absorbs that), is one about a
    coordinate axis, quarter turns aside: at most four of its entries are other than 0 and +-1.

    Such frames are what reframed() would give up to quarter turns, and the counts said to keep
    them (`python bench/frames.py`): on the shipped and example URDFs and DH tables whose frames
    are minimal, the modified DH frames saved operations on some functions and cost them on
    others (ur5 M 204 -> 204, C
    1377 -> 1370, all 1735 -> 1740; xarm7 M 752 -> 798, whose quarter turns of 1.5708 put the
    normals' feet micrometres off the joint origins; ur10 M 213 -> 202, J 97 -> 107). Where a
    rotation combines turns about two or three axes (sawyer's and baxter's 1.57079632679 rad
    pairs), reframing pays on every function (sawyer M 991 -> 696, C 3787 -> 3243).
    """
    before: tuple[Step, ...] = ()
    for joint in chain.joints:
        steps = before + joint.origin
        tail = axis_tail(steps, joint.axis) if joint.kind == "revolute" else None
        R = steps_matrix(tail[0] if tail is not None else steps)[:3, :3]
        if int(np.sum((R != 0.0) & (np.abs(R) != 1.0))) > 4:
            return False
        before = joint.post
    return True


def reframed(chain: Chain) -> Chain:
    """``chain`` in modified DH frames (module docstring): the same dynamics, every joint axis
    +z, posts a translation along it, origins a translation then Rz Rx Rz."""
    n = chain.n
    F, P = [], []                       # F_i: joint frame i-1 (after motion) -> joint frame i
    before: tuple[Step, ...] = ()
    for joint in chain.joints:
        F.append(steps_matrix(before + joint.origin))
        P.append(steps_matrix(joint.post))
        before = joint.post
    tool = steps_matrix(before + chain.tool)
    axes = [np.asarray(j.axis, dtype=float) / np.linalg.norm(j.axis) for j in chain.joints]
    scale = max([1.0] + [float(np.abs(T[:3, 3]).max()) for T in F + [tool]])
    limit = 10.0 * scale

    # Body i gets two frames on its axis with the same axes (z along the axis, x along the
    # normal to the next axis): the joint frame at the foot of the normal from the previous
    # axis, so that the translation to it lies along that axis and that normal (two numbers),
    # and the link frame at the foot of the normal to the next axis, where the base-frame
    # products of the link's pose are cheapest; the post translates along the axis between them.
    Yj, Yl = [], []
    for i in range(n):
        t_prev = 0.0
        if i > 0:                        # the previous axis in joint frame i's coordinates
            Ri, pi = F[i][:3, :3], F[i][:3, 3]
            found = _closest(axes[i], -Ri.T @ pi, Ri.T @ axes[i - 1], limit)
            t_prev = found[0] if found is not None else 0.0
        t_next = t_prev
        if i + 1 < n:
            o, u = F[i + 1][:3, 3], F[i + 1][:3, :3] @ axes[i + 1]
            found = _closest(axes[i], o, u, limit)
            R = _axes_of(axes[i], o, found)
            t_next = found[0] if found is not None else t_prev
        else:
            R = _rotation_taking_z_to(axes[i], np.array([1.0, 0.0, 0.0]))
        Yj.append(_transform(R, t_prev * axes[i]))
        Yl.append(_transform(R, t_next * axes[i]))

    joints, links = [], []
    prev = np.eye(4)
    for i, joint in enumerate(chain.joints):
        origin = _inverse(prev) @ F[i] @ Yj[i]
        post = _inverse(Yj[i]) @ Yl[i]
        joints.append(replace(joint, origin=_origin_steps(origin, scale), axis=(0.0, 0.0, 1.0),
                              post=tuple(_translation_steps(post[:3, 3], scale))))
        links.append(_inertial(chain.links[i], _inverse(Yl[i]) @ P[i]))
        prev = Yl[i]
    return replace(chain, joints=tuple(joints), links=tuple(links),
                   tool=_tool_steps(_inverse(prev) @ tool, scale))

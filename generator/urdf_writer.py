"""A :class:`Chain` (from a DH table, URDF or MJCF) -> a URDF with the same kinematics and dynamics.

URDF has no ``post`` transform: a URDF link frame is the joint frame after the motion. Our link
frame i is that frame times ``post_i`` (see description.py), so the URDF joint i gets the origin
``post_{i-1} * origin_i`` and the inertial of link i is re-expressed through ``post_i``. The tool
transform becomes a fixed joint to a tip link. Inertials are written at the centre of mass with
the inertia about it in link axes (``rpy`` 0), numbers with 17 significant digits.

What URDF cannot hold: armature (written as an XML comment only), and unbounded limits where
urdfdom requires a number (the position range of a prismatic joint, effort and velocity whenever a
<limit> is written): a missing position range is written as +-POSITION_UNBOUNDED (1e3 m, the
largest position limit a description may state, robots/README.md) and missing effort and velocity
as UNBOUNDED (1e9). A revolute joint without position limits is written as continuous. Gravity
is not part of a URDF.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .description import POSITION_LIMIT_MAX, Chain, Inertial, Joint
from .errors import BuildError
from .escape import xml_comment
from .transforms import steps_matrix

# Written where URDF (urdfdom) requires a number and the chain has no bound: position limits of an
# unbounded prismatic joint [m] (or of the open side of a half-bounded revolute joint), effort
# [N m or N] and velocity [rad/s or m/s] of a joint without them.
UNBOUNDED = 1e9
POSITION_UNBOUNDED = POSITION_LIMIT_MAX    # the readers refuse larger position limits


def rpy_from_matrix(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw [rad] with R = Rz(yaw) Ry(pitch) Rx(roll), stable at pitch = +-pi/2.

    Yaw is taken first; the rest, Rz(-yaw) R = Ry(pitch) Rx(roll), is then read from entries that
    stay well conditioned, so R is reproduced to rounding everywhere (also at gimbal lock).
    """
    yaw = math.atan2(R[1, 0], R[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    r00 = c * R[0, 0] + s * R[1, 0]
    r11 = -s * R[0, 1] + c * R[1, 1]
    r12 = -s * R[0, 2] + c * R[1, 2]
    pitch = math.atan2(-R[2, 0], r00)
    roll = math.atan2(-r12, r11)
    return roll, pitch, yaw


def _num(x: float) -> str:
    """A float as URDF text: shortest repr that reads back exactly ('0' for +-0)."""
    x = float(x)
    return "0" if x == 0 else repr(x)


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def _origin(T: np.ndarray, indent: str) -> str:
    rpy = rpy_from_matrix(T[:3, :3])
    return f'{indent}<origin xyz="{_vec(T[:3, 3])}" rpy="{_vec(rpy)}"/>\n'


def _inertial_xml(inertial: Inertial, P: np.ndarray) -> str:
    """<inertial> of ``inertial`` (given in our link frame) in the URDF frame, x_urdf = P x_link."""
    if inertial.mass == 0 and not np.any(inertial.tensor()):
        return ""
    R = P[:3, :3]
    com = R @ np.array(inertial.com) + P[:3, 3]
    t = R @ inertial.tensor() @ R.T
    t = (t + t.T) / 2
    return ("    <inertial>\n"
            f'      <origin xyz="{_vec(com)}" rpy="0 0 0"/>\n'
            f'      <mass value="{_num(inertial.mass)}"/>\n'
            f'      <inertia ixx="{_num(t[0, 0])}" ixy="{_num(t[0, 1])}" ixz="{_num(t[0, 2])}" '
            f'iyy="{_num(t[1, 1])}" iyz="{_num(t[1, 2])}" izz="{_num(t[2, 2])}"/>\n'
            "    </inertial>\n")


def _tip_transform(chain: Chain) -> np.ndarray:
    """Last URDF link frame -> tip frame: the last joint's ``post`` and the tool."""
    return steps_matrix(chain.joints[-1].post) @ steps_matrix(chain.tool)


def _link_names(chain: Chain) -> list[str]:
    """Base, one per joint, and a tip link (unless the tip is the last link frame), distinct."""
    names = [chain.base_link]
    for i in range(chain.n):
        cand = chain.link_names[i] if i < len(chain.link_names) else f"link{i + 1}"
        names.append(cand)
    if not np.array_equal(_tip_transform(chain), np.eye(4)):
        names.append(chain.tip_link)
    seen: set[str] = set()
    out = []
    for k, name in enumerate(names):
        base = name or f"link{k}"
        unique, m = base, 1
        while unique in seen:
            unique, m = f"{base}_{m}", m + 1
        seen.add(unique)
        out.append(unique)
    return out


def _limit_xml(joint: Joint, urdf_type: str) -> str:
    """<limit>: urdfdom requires it for revolute and prismatic joints, always with effort and
    velocity; a bound the chain does not have is written as +-UNBOUNDED there."""
    finite = [math.isfinite(v) for v in (joint.lower, joint.upper, joint.effort, joint.velocity)]
    if urdf_type == "continuous" and not (finite[2] or finite[3]):
        return ""
    value = lambda x, sign: _num(x) if math.isfinite(x) else _num(sign * UNBOUNDED)  # noqa: E731
    attrs = []
    if urdf_type != "continuous":
        pos = lambda x, sign: _num(x) if math.isfinite(x) else _num(sign * POSITION_UNBOUNDED)  # noqa: E731
        attrs += [f'lower="{pos(joint.lower, -1)}"', f'upper="{pos(joint.upper, 1)}"']
    attrs += [f'effort="{value(joint.effort, 1)}"', f'velocity="{value(joint.velocity, 1)}"']
    return f'    <limit {" ".join(attrs)}/>\n'


def urdf_text(chain: Chain) -> str:
    """The URDF document of ``chain`` (a string; see the module docstring)."""
    links = _link_names(chain)
    origin = f"Written by robot-dyngen from {Path(chain.source).name or chain.name} ({chain.kind} chain)."
    out = ['<?xml version="1.0"?>\n', f"<!-- {xml_comment(origin)} -->\n"]
    lost = [(j.name, j.armature) for j in chain.joints if j.armature]
    if lost:
        text = ", ".join(f"{name}={arm!r}" for name, arm in lost)
        out.append(f"<!-- {xml_comment('armature [kg m^2 or kg], not representable in URDF: ' + text)} -->\n")
    out.append(f"<robot name={quoteattr(chain.name)}>\n")
    out.append(f"  <link name={quoteattr(links[0])}/>\n")
    prev_post = np.eye(4)
    for i, (joint, inertial) in enumerate(zip(chain.joints, chain.links)):
        post = steps_matrix(joint.post)
        out.append(f"  <link name={quoteattr(links[i + 1])}>\n"
                   f"{_inertial_xml(inertial, post)}  </link>\n")
        unbounded = not (math.isfinite(joint.lower) or math.isfinite(joint.upper))
        urdf_type = joint.kind if joint.kind == "prismatic" or not unbounded else "continuous"
        out.append(f"  <joint name={quoteattr(joint.name)} type=\"{urdf_type}\">\n"
                   f"    <parent link={quoteattr(links[i])}/>\n"
                   f"    <child link={quoteattr(links[i + 1])}/>\n"
                   f"{_origin(prev_post @ steps_matrix(joint.origin), '    ')}"
                   f'    <axis xyz="{_vec(joint.axis)}"/>\n'
                   f"{_limit_xml(joint, urdf_type)}")
        if joint.viscous or joint.coulomb:
            out.append(f'    <dynamics damping="{_num(joint.viscous)}" friction="{_num(joint.coulomb)}"/>\n')
        out.append("  </joint>\n")
        prev_post = post
    if len(links) > chain.n + 1:
        out.append(f"  <link name={quoteattr(links[-1])}/>\n"
                   f"  <joint name={quoteattr(links[-1] + '_fixed')} type=\"fixed\">\n"
                   f"    <parent link={quoteattr(links[-2])}/>\n"
                   f"    <child link={quoteattr(links[-1])}/>\n"
                   f"{_origin(_tip_transform(chain), '    ')}"
                   "  </joint>\n")
    out.append("</robot>\n")
    return "".join(out)


def tip_link_name(chain: Chain) -> str:
    """Name of the written URDF's tip link (the frame of fk and J)."""
    return _link_names(chain)[-1]


def write_urdf(chain: Chain, path: Path) -> Path:
    """Write :func:`urdf_text` to ``path`` atomically (a temporary file renamed); returns the path.

    The tip frame of the chain is the last link of the file (:func:`tip_link_name`); the gravity
    of the chain is not part of a URDF (give it to the program that reads the file).
    """
    path = Path(path)
    text = urdf_text(chain)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise BuildError(f"{path}: cannot write the URDF: {exc.strerror or exc}") from None
    return path


__all__ = ["urdf_text", "write_urdf", "tip_link_name", "rpy_from_matrix"]

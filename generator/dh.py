"""DH tables (standard and modified conventions) -> :class:`Chain`.

Standard DH (frame i at the distal end of link i):
    T_{i-1,i} = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)
Modified DH (Craig; row i holds a_{i-1} and alpha_{i-1}):
    T_{i-1,i} = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)
Revolute: theta_i = q_i + offset_i; prismatic: d_i = q_i + offset_i. Each row is split around
the joint variable into ``origin`` (before it) and ``post`` (after it), see description.py.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .description import (ANGLE_MAX, INERTIA_MAX, INF, JOINT_MAX, LENGTH_MAX, MASS_MAX, MAX_JOINTS,
                          POSITION_LIMIT_MAX, Chain, Inertial, Joint, check_chain, check_inertial,
                          gravity_vector, inertia_mode, joint_name, mapping, number, snap_angles,
                          snap_tolerance, vector3, yaml_inertia_hint)
from .errors import DescriptionError
from .transforms import Step, xyz_rpy_steps

TOP_KEYS = ("name", "source", "licence", "license", "units", "convention", "gravity", "base",
            "tool", "joints", "notes", "inertia_check", "snap_angles")
JOINT_KEYS = ("name", "type", "a", "alpha", "d", "theta", "offset", "limits", "armature",
              "friction", "inertial")
INERTIAL_KEYS = ("mass", "com", "inertia")
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
LIMIT_KEYS = ("lower", "upper", "velocity", "effort")
FRICTION_KEYS = ("viscous", "coulomb")
UNITS = {"length": ("m",), "angle": ("rad",), "mass": ("kg",),
         "inertia": ("kg*m^2", "kg m^2", "kg.m^2")}


def frame(value: Any, src: Path, name: str) -> tuple[Step, ...]:
    """A fixed transform written as {xyz: [..], rpy: [..]} (either key optional)."""
    if value is None:
        return ()
    m = mapping(value, src, name, ("xyz", "rpy"))
    xyz = vector3(m.get("xyz", [0, 0, 0]), src, f"{name}.xyz", limit=LENGTH_MAX)
    rpy = vector3(m.get("rpy", [0, 0, 0]), src, f"{name}.rpy", limit=ANGLE_MAX)
    return xyz_rpy_steps(xyz, rpy)


def read_inertial(value: Any, src: Path, name: str, mode: str = "strict") -> Inertial:
    if value is None:
        return Inertial()
    m = mapping(value, src, name, INERTIAL_KEYS)
    if "mass" not in m:
        raise DescriptionError(src, f"{name}.mass", "missing; give the link mass in kg (0 for massless)")
    mass = number(m["mass"], src, f"{name}.mass", limit=MASS_MAX)
    if mass < 0:
        raise DescriptionError(src, f"{name}.mass", f"must be >= 0 kg, got {mass:g}")
    com = vector3(m.get("com", [0, 0, 0]), src, f"{name}.com", limit=LENGTH_MAX)
    tensor = mapping(m.get("inertia", {}), src, f"{name}.inertia", INERTIA_KEYS)
    inertia = tuple(number(tensor.get(k, 0.0), src, f"{name}.inertia.{k}", limit=INERTIA_MAX)
                    for k in INERTIA_KEYS)
    return check_inertial(Inertial(mass, com, inertia), src, name, mode,  # type: ignore[arg-type]
                          yaml_inertia_hint(src))


def read_dh(data: dict[str, Any], src: Path, name: str, inertia_check: str | None = None) -> Chain:
    """Build the chain of a DH YAML document already loaded into ``data``.

    inertia_check: the caller's mode, which wins over the file's ``inertia_check`` key.
    """
    mapping(data, src, "", TOP_KEYS)
    convention = data.get("convention")
    if convention not in ("standard", "modified"):
        raise DescriptionError(src, "convention",
                               f"unknown DH convention {convention!r:.40}; valid: standard, modified")
    units = data.get("units") or {}
    mapping(units, src, "units", tuple(UNITS))
    for key, unit in units.items():
        if not isinstance(unit, str) or unit not in UNITS[key]:
            raise DescriptionError(src, f"units.{key}",
                                   f"unsupported unit {unit!r:.40}; valid: {', '.join(UNITS[key])} (SI only)")
    mode = inertia_mode(data, src, inertia_check)
    rows = data.get("joints")
    if not isinstance(rows, list) or not rows:
        raise DescriptionError(src, "joints", "expected a non-empty list of DH rows")
    if len(rows) > MAX_JOINTS:
        raise DescriptionError(src, "joints", f"the table has {len(rows)} rows; at most "
                               f"{MAX_JOINTS} joints are supported")
    gravity = gravity_vector(data.get("gravity", [0.0, 0.0, -9.81]), src)
    base = frame(data.get("base"), src, "base")
    tool = frame(data.get("tool"), src, "tool")

    joints: list[Joint] = []
    links: list[Inertial] = []
    for i, row in enumerate(rows):
        f = f"joints[{i}]"
        row = mapping(row, src, f, JOINT_KEYS)
        kind = row.get("type", "revolute")
        if kind not in ("revolute", "prismatic"):
            raise DescriptionError(src, f"{f}.type", f"unknown joint type {kind!r:.40}; valid: revolute, prismatic")
        k = i + 1   # DH numbering starts at 1
        a = number(row.get("a", 0.0), src, f"{f}.a", limit=LENGTH_MAX)
        alpha = number(row.get("alpha", 0.0), src, f"{f}.alpha", limit=ANGLE_MAX)
        offset = number(row.get("offset", 0.0), src, f"{f}.offset",
                        limit=ANGLE_MAX if kind == "revolute" else LENGTH_MAX)
        if kind == "revolute":
            if "theta" in row:
                raise DescriptionError(src, f"{f}.theta",
                                       "a revolute row has theta = q + offset; give 'offset', not 'theta'")
            d = number(row.get("d", 0.0), src, f"{f}.d", limit=LENGTH_MAX)
            theta = 0.0
        else:
            if "d" in row:
                raise DescriptionError(src, f"{f}.d",
                                       "a prismatic row has d = q + offset; give 'offset', not 'd'")
            theta = number(row.get("theta", 0.0), src, f"{f}.theta", limit=ANGLE_MAX)
            d = 0.0
        # Symbol names used when the derivation is asked for symbolic parameters.
        ai = "a_%d" % (k - 1 if convention == "modified" else k)
        pre_joint: list[Step] = []
        post: list[Step] = []
        if convention == "modified":
            pre_joint += [Step("rx", alpha), Step("tx", a, ai)]
        if kind == "revolute":
            pre_joint.append(Step("rz", offset))
            post.append(Step("tz", d, f"d_{k}"))
        else:
            pre_joint += [Step("rz", theta), Step("tz", offset, f"d_{k}^0")]
        if convention == "standard":
            post += [Step("tx", a, ai), Step("rx", alpha)]
        origin = tuple(s for s in pre_joint if s.value != 0.0)
        if i == 0:
            origin = base + origin

        limits = mapping(row.get("limits", {}) or {}, src, f"{f}.limits", LIMIT_KEYS)
        friction = mapping(row.get("friction", {}) or {}, src, f"{f}.friction", FRICTION_KEYS)
        joints.append(Joint(
            name=joint_name(row.get("name", f"q{k}"), src, f"{f}.name"),
            kind=kind,
            origin=origin,
            axis=(0.0, 0.0, 1.0),
            post=tuple(s for s in post if s.value != 0.0),
            lower=number(limits.get("lower", -INF), src, f"{f}.limits.lower",
                         limit=POSITION_LIMIT_MAX, allow_inf=True),
            upper=number(limits.get("upper", INF), src, f"{f}.limits.upper",
                         limit=POSITION_LIMIT_MAX, allow_inf=True),
            velocity=number(limits.get("velocity", INF), src, f"{f}.limits.velocity", minimum=0,
                            limit=JOINT_MAX, allow_inf=True),
            effort=number(limits.get("effort", INF), src, f"{f}.limits.effort", minimum=0,
                          limit=JOINT_MAX, allow_inf=True),
            armature=number(row.get("armature", 0.0), src, f"{f}.armature", minimum=0, limit=JOINT_MAX),
            viscous=number(friction.get("viscous", 0.0), src, f"{f}.friction.viscous", minimum=0,
                           limit=JOINT_MAX),
            coulomb=number(friction.get("coulomb", 0.0), src, f"{f}.friction.coulomb", minimum=0,
                           limit=JOINT_MAX),
        ))
        links.append(read_inertial(row.get("inertial"), src, f"{f}.inertial", mode))

    info = tuple((k, data[k]) for k in ("source", "licence", "license") if k in data)
    for key, value in info:
        if not isinstance(value, str):
            raise DescriptionError(src, key, "expected a string (free text)")
    chain = Chain(
        name=name, kind=f"dh-{convention}", joints=tuple(joints), links=tuple(links), tool=tool,
        gravity=gravity, base_link="base", tip_link="tip",
        link_names=tuple(f"link{i + 1}" for i in range(len(joints))), source=str(src), info=info)
    return check_chain(snap_angles(chain, snap_tolerance(data, src)))

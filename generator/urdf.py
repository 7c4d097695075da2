"""URDF (a serial chain between a base link and a tip link) -> :class:`Chain`.

XML is parsed with defusedxml, so entity-expansion ("billion laughs") and external-entity
documents are rejected instead of expanded. Fixed joints on the chain are folded into the next
joint's origin (or the tool transform); every link that is not on the chain but moves with a
chain link (fingers, sensors, a subtree behind a non-chain joint) is merged into that chain link
rigidly, at its joints' zero position. Links fixed to the base do not enter the dynamics.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from defusedxml import DefusedXmlException
from defusedxml import ElementTree as SafeET
from xml.etree.ElementTree import Element, ParseError

from .description import (ANGLE_MAX, AXIS_MAX, INERTIA_MAX, INF, JOINT_MAX, LENGTH_MAX, MASS_MAX,
                          POSITION_LIMIT_MAX, URDF_INERTIA_HINT, Chain, Inertial, Joint, check_chain,
                          check_inertial, element_name, listing, number, snap_steps)
from .errors import DescriptionError
from .transforms import Step, axis_angle_matrix, rpy_matrix, steps_matrix, xyz_rpy_steps

MOVING = ("revolute", "continuous", "prismatic")
KNOWN_TYPES = MOVING + ("fixed", "floating", "planar")


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    origin: tuple[Step, ...]
    axis: tuple[float, float, float]
    lower: float
    upper: float
    velocity: float
    effort: float
    damping: float
    friction: float
    mimic: bool


@dataclass(frozen=True)
class UrdfTree:
    """The parsed kinematic tree; links and joints are separate namespaces."""

    source: Path
    name: str
    links: dict[str, Inertial]
    joints: dict[str, UrdfJoint]
    parent_joint: dict[str, str]        # child link -> joint
    children: dict[str, list[str]]      # link -> joints below it
    root: str


# A URDF number: decimal, ASCII digits. Python's float() also takes '1_0' (ten), '١٢' and
# '１' (Unicode digits), 'infinity' and 'nan'; none of them is a number of the format.
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z", re.ASCII)
_SPACES = re.compile(r"[ \t\n\r]+")     # XML's white space (not str.split's Unicode spaces)


def _floats(text: str | None, count: int, src: Path, where: str, default: list[float],
            limit: float) -> list[float]:
    """``count`` finite numbers separated by spaces, each with |x| <= limit."""
    if text is None:
        return list(default)
    if len(text) > 400:
        raise DescriptionError(src, where, f"attribute is {len(text)} characters long; expected "
                               f"{count} number{'s' if count > 1 else ''}")
    parts = _SPACES.split(text.strip(" \t\n\r"))
    try:
        if not all(_NUMBER.match(p) for p in parts):
            raise ValueError(text)
        values = [float(p) for p in parts]
    except ValueError:
        raise DescriptionError(src, where, f"expected {count} number{'s' if count > 1 else ''}, got {text!r:.80}") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise DescriptionError(src, where, f"expected {count} finite number{'s' if count > 1 else ''}, got {text!r:.80}")
    for v in values:
        if abs(v) > limit:
            raise DescriptionError(src, where, f"{v:g} is out of range; valid: |value| <= {limit:g} "
                                   "(see 'Bounds' in robots/README.md)")
    return values


def _origin(el: Element | None, src: Path, where: str) -> tuple[list[float], list[float]]:
    if el is None:
        return [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    return (_floats(el.get("xyz"), 3, src, f"{where}/origin@xyz", [0, 0, 0], LENGTH_MAX),
            _floats(el.get("rpy"), 3, src, f"{where}/origin@rpy", [0, 0, 0], ANGLE_MAX))


def _attr(el: Element | None, key: str, src: Path, where: str, default: float, limit: float) -> float:
    if el is None or el.get(key) is None:
        return default
    return _floats(el.get(key), 1, src, f"{where}@{key}", [default], limit)[0]


def _at_most_one(el: Element, tags: tuple[str, ...], src: Path, where: str) -> None:
    """DescriptionError when ``el`` has more than one child element of one of ``tags`` (which
    of two <axis> elements counts would be the reader's choice, silently)."""
    for tag in tags:
        count = len(el.findall(tag))
        if count > 1:
            raise DescriptionError(src, f"{where}/{tag}", f"<{tag}> given {count} times; at most "
                                   "one is allowed")


def parse_urdf(path: Path) -> UrdfTree:
    """Parse a URDF file safely into a validated tree."""
    src = Path(path)
    try:
        root_el = SafeET.parse(str(src)).getroot()
    except DefusedXmlException as exc:
        raise DescriptionError(src, None, f"refused unsafe XML ({type(exc).__name__}): entity "
                               "declarations and external references are not allowed in a URDF") from None
    except ParseError as exc:
        raise DescriptionError(src, None, f"not well-formed XML: {exc}") from None
    except OSError as exc:
        raise DescriptionError(src, None, f"cannot read file: {exc.strerror}") from None
    except (LookupError, UnicodeError) as exc:   # an encoding Python does not know, or bad bytes
        raise DescriptionError(src, None, f"cannot decode the XML ({exc}); write the URDF in "
                               "UTF-8 (or another encoding Python knows)") from None
    if root_el.tag != "robot":
        raise DescriptionError(src, None, f"root element is <{root_el.tag}>, expected <robot>")

    links: dict[str, Inertial] = {}
    for el in root_el.findall("link"):
        name = el.get("name")
        if not name:
            raise DescriptionError(src, "link", "a <link> has no name attribute")
        element_name(name, src, "link", "link")
        where = f"link[{name}]"
        if name in links:
            raise DescriptionError(src, where, "link name used twice")
        _at_most_one(el, ("inertial",), src, where)
        links[name] = _inertial(el.find("inertial"), src, where)

    joints: dict[str, UrdfJoint] = {}
    parent_joint: dict[str, str] = {}
    children: dict[str, list[str]] = {name: [] for name in links}
    for el in root_el.findall("joint"):
        name = el.get("name")
        if not name:
            raise DescriptionError(src, "joint", "a <joint> has no name attribute")
        element_name(name, src, "joint", "joint")
        where = f"joint[{name}]"
        if name in joints:
            raise DescriptionError(src, where, "joint name used twice")
        jtype = el.get("type")
        if jtype not in KNOWN_TYPES:
            raise DescriptionError(src, f"{where}@type",
                                   f"unknown joint type {jtype!r}; valid: {', '.join(KNOWN_TYPES)}")
        _at_most_one(el, ("parent", "child", "origin", "axis", "limit", "dynamics", "mimic"),
                     src, where)
        parent_el, child_el = el.find("parent"), el.find("child")
        parent = parent_el.get("link") if parent_el is not None else None
        child = child_el.get("link") if child_el is not None else None
        for role, link in (("parent", parent), ("child", child)):
            if link is None:
                raise DescriptionError(src, f"{where}/{role}", f"missing <{role} link=...>")
            if link not in links:
                raise DescriptionError(src, f"{where}/{role}", f"link {link!r} is not defined")
        if child in parent_joint:
            raise DescriptionError(src, f"{where}/child",
                                   f"link {child!r} is the child of joints {parent_joint[child]!r} "
                                   f"and {name!r}; a URDF must be a tree (closed loops are not supported)")
        xyz, rpy = _origin(el.find("origin"), src, where)
        axis = np.array(_floats(el.find("axis").get("xyz") if el.find("axis") is not None else None,
                                3, src, f"{where}/axis@xyz", [1, 0, 0], AXIS_MAX))
        if jtype in MOVING:
            norm = np.linalg.norm(axis)
            if norm < 1e-12:
                raise DescriptionError(src, f"{where}/axis@xyz", "axis must be a non-zero vector")
            axis = axis / norm
        limit = el.find("limit")
        dyn = el.find("dynamics")
        lower = _attr(limit, "lower", src, f"{where}/limit", -INF, POSITION_LIMIT_MAX)
        upper = _attr(limit, "upper", src, f"{where}/limit", INF, POSITION_LIMIT_MAX)
        # Continuous joints have no position limits; a revolute joint without <limit> (or without
        # lower/upper) is taken as unlimited rather than URDF's literal default of 0..0.
        if jtype == "continuous" or (jtype == "revolute" and limit is None):
            lower, upper = -INF, INF
        for key, tag in (("velocity", limit), ("effort", limit), ("damping", dyn), ("friction", dyn)):
            if tag is not None and _attr(tag, key, src, f"{where}/{tag.tag}", 0.0, JOINT_MAX) < 0:
                raise DescriptionError(src, f"{where}/{tag.tag}@{key}", "must be >= 0")
        joints[name] = UrdfJoint(
            name=name, type=jtype, parent=parent, child=child, origin=xyz_rpy_steps(xyz, rpy),
            axis=tuple(float(v) for v in axis),  # type: ignore[arg-type]
            lower=lower, upper=upper,
            velocity=_attr(limit, "velocity", src, f"{where}/limit", INF, JOINT_MAX),
            effort=_attr(limit, "effort", src, f"{where}/limit", INF, JOINT_MAX),
            damping=_attr(dyn, "damping", src, f"{where}/dynamics", 0.0, JOINT_MAX),
            friction=_attr(dyn, "friction", src, f"{where}/dynamics", 0.0, JOINT_MAX),
            mimic=el.find("mimic") is not None)
        parent_joint[child] = name
        children[parent].append(name)

    roots = [name for name in links if name not in parent_joint]
    if not links:
        raise DescriptionError(src, "link", "the URDF defines no link")
    if len(roots) != 1:
        if not roots:
            raise DescriptionError(src, "joint", "every link has a parent: the joints form a cycle")
        raise DescriptionError(src, "link", f"the URDF has {len(roots)} root links {roots}; "
                               "expected one tree")
    # Every link must be reachable from the root; the unreachable ones sit on a cycle.
    reached, stack = set(), [roots[0]]
    while stack:
        link = stack.pop()
        reached.add(link)
        stack.extend(joints[j].child for j in children[link])
    if len(reached) != len(links):
        cyc = sorted(set(links) - reached)
        raise DescriptionError(src, "joint", f"links {cyc} are on a cycle of joints, not below the root")
    return UrdfTree(src, root_el.get("name", src.stem), links, joints, parent_joint, children, roots[0])


def _inertial(el: Element | None, src: Path, where: str) -> Inertial:
    """A URDF <inertial>, re-expressed with link-frame axes (the inertial rpy rotated away)."""
    if el is None:
        return Inertial()
    _at_most_one(el, ("origin", "mass", "inertia"), src, f"{where}/inertial")
    mass_el = el.find("mass")
    if mass_el is None or mass_el.get("value") is None:
        raise DescriptionError(src, f"{where}/inertial/mass", "missing <mass value=...>")
    mass = _floats(mass_el.get("value"), 1, src, f"{where}/inertial/mass@value", [0], MASS_MAX)[0]
    if mass < 0:
        raise DescriptionError(src, f"{where}/inertial/mass@value", f"must be >= 0 kg, got {mass:g}")
    xyz, rpy = _origin(el.find("origin"), src, f"{where}/inertial")
    ine = el.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    vals = {k: _attr(ine, k, src, f"{where}/inertial/inertia", 0.0, INERTIA_MAX) for k in keys}
    tensor = np.array([[vals["ixx"], vals["ixy"], vals["ixz"]],
                       [vals["ixy"], vals["iyy"], vals["iyz"]],
                       [vals["ixz"], vals["iyz"], vals["izz"]]])
    R = rpy_matrix(rpy)
    tensor = R @ tensor @ R.T
    return Inertial(mass, tuple(xyz), _pack(tensor))  # type: ignore[arg-type]


def _pack(t: np.ndarray) -> tuple[float, float, float, float, float, float]:
    return (float(t[0, 0]), float(t[0, 1]), float(t[0, 2]), float(t[1, 1]), float(t[1, 2]),
            float(t[2, 2]))


def merge(parts: list[tuple[np.ndarray, Inertial]]) -> Inertial:
    """Combine inertials given as (pose of their frame in a common frame, inertial)."""
    mass = sum(p.mass for _, p in parts)
    if mass > 0:
        com = sum(p.mass * (T[:3, :3] @ np.array(p.com) + T[:3, 3]) for T, p in parts) / mass
    else:
        com = np.zeros(3)
    tensor = np.zeros((3, 3))
    for T, p in parts:
        R = T[:3, :3]
        d = R @ np.array(p.com) + T[:3, 3] - com
        tensor += R @ p.tensor() @ R.T + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return Inertial(float(mass), tuple(float(v) for v in com), _pack(tensor))  # type: ignore[arg-type]


def leaves_below(tree: UrdfTree, link: str) -> list[str]:
    out, stack = [], [link]
    while stack:
        cur = stack.pop()
        kids = tree.children[cur]
        if not kids:
            out.append(cur)
        stack.extend(tree.joints[j].child for j in kids)
    return sorted(out)


def chain_from_urdf(tree: UrdfTree, name: str, base: str | None = None, tip: str | None = None,
                    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81),
                    extras: dict[str, dict[str, float]] | None = None,
                    source: Path | None = None, info: tuple[tuple[str, str], ...] = (),
                    inertia_check: str = "strict", inertia_hint: str = URDF_INERTIA_HINT,
                    snap_angles: float = 0.0) -> Chain:
    """Cut the chain from ``base`` to ``tip`` out of the tree; see the module docstring.

    inertia_check: mode of :func:`description.check_inertial`; inertia_hint: how the user
    relaxes it for the file at hand (a URDF given directly or a YAML wrapping it).
    snap_angles: the rotations of the origins of the joints on the path (fixed ones included,
    before their links are merged) within this tolerance of a quarter turn are made exact
    (description.snap_tolerance).
    """
    src = source or tree.source
    base = base or tree.root
    if base not in tree.links:
        raise DescriptionError(src, "base", f"unknown base link {base!r}; links are: "
                               f"{listing(sorted(tree.links))}")
    if tip is None:
        leaves = leaves_below(tree, base)
        if len(leaves) != 1:
            raise DescriptionError(src, "tip", f"several leaf links below {base!r}: "
                                   f"{listing(leaves)}; choose one with --tip / 'tip:'")
        tip = leaves[0]
    if tip not in tree.links:
        raise DescriptionError(src, "tip", f"unknown tip link {tip!r}; links are: "
                               f"{listing(sorted(tree.links))}")
    # Path of joints from base to tip.
    path: list[str] = []
    link = tip
    while link != base:
        if link not in tree.parent_joint:
            raise DescriptionError(src, "tip", f"no path from base link {base!r} down to tip link "
                                   f"{tip!r} (is {tip!r} below {base!r}?)")
        joint = tree.parent_joint[link]
        path.append(joint)
        link = tree.joints[joint].parent
    path.reverse()

    extras = extras or {}
    unknown = sorted(set(extras) - set(tree.joints))
    if unknown:
        raise DescriptionError(src, f"joints.{unknown[0]}", "not a joint of the URDF")
    moving_on_path = [j for j in path if tree.joints[j].type in MOVING]
    off_chain = sorted(set(extras) - set(moving_on_path))
    if off_chain:
        raise DescriptionError(src, f"joints.{off_chain[0]}", "armature and friction apply to the "
                               f"moving joints of the chain only: {listing(moving_on_path)}")

    origins = {jname: tree.joints[jname].origin for jname in path}
    if snap_angles:
        snapped, note = snap_steps(list(origins.items()), snap_angles)
        origins = dict(zip(origins, snapped))
        info = info + (note,)

    joints: list[Joint] = []
    chain_links: list[str] = []         # link moved by each chain joint
    pending: tuple[Step, ...] = ()      # fixed steps since the last moving joint
    for jname in path:
        j = tree.joints[jname]
        where = f"joint[{jname}]"
        if j.type in ("floating", "planar"):
            raise DescriptionError(src, f"{where}@type", f"{j.type} joints on the chain are not "
                                   "supported; valid chain joints: revolute, continuous, prismatic, fixed")
        if j.mimic and j.type in MOVING:
            raise DescriptionError(src, f"{where}/mimic", "mimic joints on the chain are not "
                                   "supported; remove <mimic> or choose a tip before this joint")
        if j.type == "fixed":
            pending = pending + origins[jname]
            continue
        extra = extras.get(jname, {})
        joints.append(Joint(
            name=jname, kind="prismatic" if j.type == "prismatic" else "revolute",
            origin=pending + origins[jname], axis=j.axis, lower=j.lower, upper=j.upper,
            velocity=j.velocity, effort=j.effort,
            armature=float(extra.get("armature", 0.0)),
            viscous=float(extra.get("viscous", j.damping)),
            coulomb=float(extra.get("coulomb", j.friction))))
        chain_links.append(j.child)
        pending = ()
    if not joints:
        raise DescriptionError(src, "tip", f"no revolute, continuous or prismatic joint between "
                               f"{base!r} and {tip!r}")
    tool = pending

    # Mass of each chain link: its subtree, cut where the next chain joint starts.
    next_chain_joint = {joints[k].name for k in range(1, len(joints))}
    inertials: list[Inertial] = []
    for link in chain_links:
        parts: list[tuple[np.ndarray, Inertial]] = []
        stack = [(link, np.eye(4))]
        while stack:
            cur, T = stack.pop()
            if tree.links[cur].mass > 0 or np.any(tree.links[cur].tensor()):
                parts.append((T, check_inertial(tree.links[cur], tree.source,
                                                f"link[{cur}]/inertial", inertia_check,
                                                inertia_hint, sep="/")))
            for jn in tree.children[cur]:
                if jn in next_chain_joint:
                    continue
                stack.append((tree.joints[jn].child,
                              T @ steps_matrix(origins.get(jn, tree.joints[jn].origin))))
        inertials.append(merge(parts) if parts else Inertial())

    chain = Chain(name=name, kind="urdf", joints=tuple(joints), links=tuple(inertials), tool=tool,
                  gravity=gravity, base_link=base, tip_link=tip, link_names=tuple(chain_links),
                  snap_angles=snap_angles, source=str(src), info=info)
    return check_chain(chain)


def joint_extras(value: Any, src: Path) -> dict[str, dict[str, float]]:
    """The optional per-joint `joints:` block of a URDF robot YAML."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise DescriptionError(src, "joints", "expected a mapping from URDF joint name to "
                               "{armature, friction: {viscous, coulomb}}")
    out: dict[str, dict[str, float]] = {}
    for jname, spec in value.items():
        element_name(jname, src, "joints", "joint")
        f = f"joints.{jname}"
        if not isinstance(spec, dict) or set(spec) - {"armature", "friction"}:
            raise DescriptionError(src, f, "valid keys: armature, friction")
        entry = {"armature": number(spec.get("armature", 0.0), src, f"{f}.armature", minimum=0,
                                    limit=JOINT_MAX)}
        fr = spec.get("friction") or {}
        if not isinstance(fr, dict) or set(fr) - {"viscous", "coulomb"}:
            raise DescriptionError(src, f"{f}.friction", "valid keys: viscous, coulomb")
        for k in ("viscous", "coulomb"):
            if k in fr:
                entry[k] = number(fr[k], src, f"{f}.friction.{k}", minimum=0, limit=JOINT_MAX)
        out[str(jname)] = entry
    return out


__all__ = ["parse_urdf", "chain_from_urdf", "joint_extras", "merge", "axis_angle_matrix"]

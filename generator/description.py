"""Stage 1: a robot file -> a validated, immutable :class:`Chain`.

The chain is the one form every later stage reads, whatever the input was (standard or
modified DH table, URDF). Joint i moves link i; frames follow one rule:

    link frame i = link frame i-1 * origin_i * motion_i(q_i) * post_i

with link frame -1 the base frame, ``motion`` a rotation about (revolute) or translation along
(prismatic) the unit ``axis`` of the joint frame, and ``post`` the fixed part of a DH row that
follows the joint variable (empty for URDF). The tip frame is the last link frame * ``tool``.
Inertials are expressed in their link frame.
"""

from __future__ import annotations

import hashlib
import json
import keyword
import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .errors import DescriptionError
from .transforms import Step

JointKind = Literal["revolute", "prismatic"]
INF = math.inf

# Reserved words of C (C11 plus common extensions) that a robot name may not be.
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if "
    "inline int long register restrict return short signed sizeof static struct switch typedef "
    "union unsigned void volatile while _Bool _Complex _Imaginary _Alignas _Alignof _Atomic "
    "_Generic _Noreturn _Static_assert _Thread_local asm bool true false".split()
)
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class Inertial:
    """Mass properties of one rigid link.

    mass: [kg]; com: centre of mass in the link frame [m];
    inertia: (ixx, ixy, ixz, iyy, iyz, izz) about the centre of mass, link-frame axes [kg m^2].
    """

    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, float, float, float, float, float] = (0.0,) * 6

    def tensor(self) -> np.ndarray:
        """3x3 inertia tensor about the centre of mass [kg m^2]."""
        ixx, ixy, ixz, iyy, iyz, izz = self.inertia
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


@dataclass(frozen=True)
class Joint:
    """One actuated joint of the chain and the fixed transforms around it."""

    name: str
    kind: JointKind
    origin: tuple[Step, ...]          # previous link frame -> joint frame
    axis: tuple[float, float, float]  # unit vector in the joint frame
    post: tuple[Step, ...] = ()       # joint frame after the motion -> link frame
    lower: float = -INF               # position limits [rad] or [m]
    upper: float = INF
    velocity: float = INF             # [rad/s] or [m/s]
    effort: float = INF               # [N m] or [N]
    armature: float = 0.0             # reflected motor inertia [kg m^2] or [kg]
    viscous: float = 0.0              # viscous friction [N m s/rad] or [N s/m]
    coulomb: float = 0.0              # Coulomb friction [N m] or [N]


@dataclass(frozen=True)
class Chain:
    """A validated serial chain: everything the derivation needs, nothing it does not."""

    name: str
    kind: Literal["dh-standard", "dh-modified", "urdf"]
    joints: tuple[Joint, ...]
    links: tuple[Inertial, ...]              # links[i] is moved by joints[i]
    tool: tuple[Step, ...] = ()              # last link frame -> tip frame
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)  # in the base frame [m/s^2]
    base_link: str = "base"
    tip_link: str = "tip"
    link_names: tuple[str, ...] = ()
    source: str = field(default="", compare=False)   # the file it came from (not hashed)
    info: tuple[tuple[str, str], ...] = field(default=(), compare=False)  # source/licence text

    @property
    def n(self) -> int:
        """Number of joints (degrees of freedom)."""
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def content(self) -> dict[str, Any]:
        """Everything that determines the generated code, as plain JSON-able data."""
        data = asdict(self)
        data.pop("source")
        data.pop("info")
        return data

    def content_hash(self) -> str:
        """SHA-256 of :meth:`content` (floats written with full precision)."""
        text = json.dumps(self.content(), sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()


# ---------------------------------------------------------------------------------------------
# Validation helpers shared by the DH and URDF readers.


def check_robot_name(name: str, source: str | Path | None, field_name: str = "name") -> str:
    """A robot name must be a C and Python identifier (it names generated symbols and modules)."""
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise DescriptionError(
            source, field_name,
            f"robot name {name!r:.80} is not a valid identifier; use letters, digits and '_', "
            "not starting with a digit (e.g. 'my_arm')")
    if len(name) > 64:
        raise DescriptionError(source, field_name, f"robot name is {len(name)} characters long; "
                               "use at most 64")
    if keyword.iskeyword(name) or name in C_KEYWORDS:
        raise DescriptionError(
            source, field_name,
            f"robot name {name!r} is a reserved word in C or Python; choose another name")
    return name


def number(value: Any, source: str | Path | None, field_name: str, *, minimum: float | None = None,
           allow_inf: bool = False) -> float:
    """A finite real number (bools and strings are rejected), optionally >= minimum."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DescriptionError(source, field_name, f"expected a number, got {value!r:.80}")
    try:
        x = float(value)
    except OverflowError:
        raise DescriptionError(source, field_name, "expected a finite number, got a huge integer") from None
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise DescriptionError(source, field_name, f"expected a finite number, got {value!r:.80}")
    if minimum is not None and x < minimum:
        raise DescriptionError(source, field_name, f"must be >= {minimum:g}, got {x:g}")
    return x


def vector3(value: Any, source: str | Path | None, field_name: str) -> tuple[float, float, float]:
    """A list of exactly three numbers."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise DescriptionError(source, field_name,
                               f"expected a list of 3 numbers [x, y, z], got {value!r:.80}")
    return tuple(number(v, source, f"{field_name}[{k}]") for k, v in enumerate(value))  # type: ignore[return-value]


def mapping(value: Any, source: str | Path | None, field_name: str,
            allowed: tuple[str, ...]) -> dict[str, Any]:
    """A YAML mapping whose keys are all in ``allowed`` (typos are errors, not ignored)."""
    if not isinstance(value, dict):
        raise DescriptionError(source, field_name, f"expected a mapping, got {value!r:.80}")
    unknown = [k for k in value if k not in allowed]
    if unknown:
        raise DescriptionError(source, f"{field_name}.{unknown[0]}" if field_name else str(unknown[0]),
                               f"unknown key; valid keys are: {', '.join(allowed)}")
    return value


INERTIA_CHECKS = ("strict", "semidefinite")
# Published tables round their inertias (a thin disc written as 0.000833, 0.000833, 0.001667);
# the triangle inequality is enforced up to this relative rounding allowance.
TRIANGLE_TOL = 1e-3


def inertia_mode(data: dict[str, Any], source: str | Path | None) -> str:
    """The description's ``inertia_check`` choice (default strict)."""
    mode = data.get("inertia_check", "strict")
    if mode not in INERTIA_CHECKS:
        raise DescriptionError(source, "inertia_check",
                               f"unknown value {mode!r:.40}; valid: {', '.join(INERTIA_CHECKS)}")
    return mode


def joint_name(value: Any, source: str | Path | None, field_name: str) -> str:
    """A joint name: a non-empty string of printable characters."""
    if not isinstance(value, str) or not value or not value.isprintable():
        raise DescriptionError(source, field_name,
                               f"expected a joint name (non-empty printable string), got {value!r:.80}")
    return value


def check_inertial(inertial: Inertial, source: str | Path | None, field_name: str,
                   mode: str = "strict") -> Inertial:
    """Mass >= 0 and a physically realisable inertia tensor.

    strict (the default): the tensor about the centre of mass must be zero (point mass) or
    positive definite with principal moments that satisfy the triangle inequality (each <= the
    sum of the other two). semidefinite: only positive semidefinite; for published parameter
    sets that are known to violate the triangle inequality (the PUMA 560 consensus set), chosen
    explicitly in the description with ``inertia_check: semidefinite``.
    """
    if inertial.mass < 0:
        raise DescriptionError(source, f"{field_name}.mass", f"must be >= 0, got {inertial.mass:g}")
    tensor = inertial.tensor()
    if not np.any(tensor):
        return inertial
    eig = np.linalg.eigvalsh(tensor)
    scale = max(abs(eig).max(), 1e-300)
    if mode == "semidefinite":
        if eig[0] < -1e-12 * scale:
            raise DescriptionError(
                source, f"{field_name}.inertia",
                f"inertia tensor is not positive semidefinite (principal moments {eig.tolist()})")
        return inertial
    if eig[0] <= 1e-12 * scale:
        raise DescriptionError(
            source, f"{field_name}.inertia",
            f"inertia tensor is not positive definite (principal moments {eig.tolist()}); "
            "give all-zero inertia for a point mass or a positive definite tensor about the COM")
    if eig[0] + eig[1] < eig[2] * (1 - TRIANGLE_TOL):
        raise DescriptionError(
            source, f"{field_name}.inertia",
            f"principal moments {eig.tolist()} violate the triangle inequality "
            "(I1 + I2 >= I3); no rigid body has this inertia (a published set that is known to "
            "violate it can be kept with 'inertia_check: semidefinite' at the top of the file)")
    return inertial


def check_chain(chain: Chain) -> Chain:
    """Checks that need the whole chain (names unique, axes unit, limits ordered)."""
    src = chain.source
    if chain.n == 0:
        raise DescriptionError(src, "joints", "the chain has no moving joint")
    seen: dict[str, int] = {}
    for i, joint in enumerate(chain.joints):
        if joint.name in seen:
            raise DescriptionError(src, f"joints[{i}].name",
                                   f"joint name {joint.name!r} already used by joints[{seen[joint.name]}]")
        seen[joint.name] = i
        if abs(np.linalg.norm(joint.axis) - 1.0) > 1e-9:
            raise DescriptionError(src, f"joints[{i}].axis", "axis must be a unit vector")
        if joint.lower > joint.upper or joint.lower == INF or joint.upper == -INF:
            raise DescriptionError(src, f"joints[{i}].limits" if chain.kind != "urdf" else f"joint[{joint.name}]/limit",
                                   f"lower {joint.lower:g} and upper {joint.upper:g} do not bound "
                                   "a range (need lower <= upper, lower < inf, upper > -inf)")
    if len(chain.links) != chain.n:
        raise DescriptionError(src, "links", f"expected {chain.n} link inertials, got {len(chain.links)}")
    return chain

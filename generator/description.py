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
import warnings
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .arith import ArithmeticTextError, evaluate
from .errors import DescriptionError
from .transforms import SNAP_ANGLES_MAX, Step, snap_quarter_turns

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
    snap_angles: float = 0.0                 # the description's snap_angles: tolerance [rad]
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


def snap_tolerance(data: dict[str, Any], source: str | Path | None) -> float:
    """The ``snap_angles:`` tolerance of a YAML description [rad]; 0.0 without the key.

    With it, every fixed rotation of the chain (the joints' origins and posts, DH alpha, theta
    and revolute offset, the tool; for a URDF the origins of the joints on the path from base
    to tip) within the tolerance of a multiple of pi/2 becomes that multiple, so that its sine
    and cosine are exact (URDFs often write a quarter turn as 1.57079632679 or 1.5708, which
    costs every product through that frame its exact zeros). The model then differs from the
    file by at most the tolerance per rotation; :func:`snap_steps` records what changed in the
    chain's info (manifest, exports), and the tolerance is part of the chain (its hash).
    """
    if "snap_angles" not in data:
        return 0.0
    return number(data["snap_angles"], source, "snap_angles", limit=SNAP_ANGLES_MAX, minimum=0.0)


def snap_steps(named: list[tuple[str, tuple[Step, ...]]], tol: float
               ) -> tuple[list[tuple[Step, ...]], tuple[str, str]]:
    """Each (name, steps) of ``named`` with its rotations within ``tol`` of a quarter turn made
    exact (transforms.snap_quarter_turns), and the chain's info entry saying what changed."""
    out, changed, largest = [], [], 0.0
    for name, steps in named:
        snapped, change = snap_quarter_turns(steps, tol)
        out.append(snapped)
        if change:
            changed += [name] if name not in changed else []
            largest = max(largest, change)
    note = (f"fixed rotations within {tol:g} rad of a quarter turn made exact: "
            + (f"{', '.join(changed)} (largest change {largest:.2g} rad)" if changed else "none found"))
    return out, ("snap_angles", note)


def snap_angles(chain: Chain, tol: float) -> Chain:
    """``chain`` with the fixed rotations of its joints (origins and posts) and of its tool
    within ``tol`` of a quarter turn made exact (see :func:`snap_tolerance`); unchanged when
    ``tol`` is 0."""
    if not tol:
        return chain
    named = [(j.name, steps) for j in chain.joints for steps in (j.origin, j.post)]
    snapped, note = snap_steps(named + [("tool", chain.tool)], tol)
    joints = tuple(replace(j, origin=snapped[2 * k], post=snapped[2 * k + 1])
                   for k, j in enumerate(chain.joints))
    return replace(chain, joints=joints, tool=snapped[-1], snap_angles=tol, info=chain.info + (note,))


# ---------------------------------------------------------------------------------------------
# Validation helpers shared by the DH and URDF readers.


# ---------------------------------------------------------------------------------------------
# Bounds on magnitudes (documented in robots/README.md). They keep every later stage finite: with
# them, a chain of MAX_JOINTS joints has masses, lengths and M entries far from float overflow.

LENGTH_MAX = 1e3          # [m] DH a, d, prismatic offsets, origins (xyz), centres of mass
ANGLE_MAX = 1e2           # [rad] DH alpha, theta, revolute offsets, rpy angles
MASS_MAX = 1e6            # [kg]
INERTIA_MAX = 1e9         # [kg m^2] each component of a tensor about the centre of mass
GRAVITY_MAX = 1e3         # [m/s^2] each component and the norm of the gravity vector
POSITION_LIMIT_MAX = 1e3  # [rad] or [m] joint position limits (or +-inf: no limit)
JOINT_MAX = 1e9           # velocity and effort limits (or inf), armature, viscous, Coulomb
AXIS_MAX = 1e3            # URDF <axis xyz> components (normalised afterwards)
MAX_JOINTS = 64           # moving joints of a chain
NAME_MAX = 128            # characters of a joint or link name
ROBOT_NAME_MAX = 64       # characters of a robot name


def check_robot_name(name: str, source: str | Path | None, field_name: str = "name",
                     fix: str = "") -> str:
    """A robot name must be a C and Python identifier (it prefixes generated C symbols and names
    modules and the build folder): ``[A-Za-z_][A-Za-z0-9_]*``, at most ROBOT_NAME_MAX
    characters, not a C or Python keyword, not a name C reserves (``__x``, ``_X``).

    fix: how to repair it in one step (appended to the message).
    """
    fix = f"; {fix}" if fix else ""
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise DescriptionError(
            source, field_name,
            f"robot name {name!r:.80} is not a valid identifier; use letters, digits and '_', "
            f"not starting with a digit (e.g. 'my_arm'){fix}")
    if len(name) > ROBOT_NAME_MAX:
        raise DescriptionError(source, field_name, f"robot name is {len(name)} characters long; "
                               f"use at most {ROBOT_NAME_MAX}{fix}")
    if keyword.iskeyword(name) or name in C_KEYWORDS:
        raise DescriptionError(
            source, field_name,
            f"robot name {name!r} is a reserved word in C or Python; choose another name{fix}")
    if name.startswith("__") or re.match(r"_[A-Z]", name):
        raise DescriptionError(
            source, field_name,
            f"robot name {name!r} is reserved in C (it starts with '__' or '_' and a capital "
            f"letter); choose another name{fix}")
    return name


def safe_name_suggestion(text: str) -> str:
    """A valid robot name close to ``text`` (for error messages only)."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", text)[:ROBOT_NAME_MAX].strip("_") or "my_arm"
    if name[0].isdigit() or keyword.iskeyword(name) or name in C_KEYWORDS:
        name = f"robot_{name}"[:ROBOT_NAME_MAX]
    return name


def number(value: Any, source: str | Path | None, field_name: str, *, limit: float,
           minimum: float | None = None, allow_inf: bool = False) -> float:
    """A finite real number with ``|x| <= limit`` (bools are rejected), optionally >= minimum.

    A YAML number, or text in the safe arithmetic grammar of :mod:`generator.arith`
    (``-pi/2``, ``0.5*0.3``). With allow_inf, +-inf (no bound) is accepted too.
    """
    if isinstance(value, str):
        try:
            value = evaluate(value)
        except ArithmeticTextError as exc:
            raise DescriptionError(source, field_name,
                                   f"expected a number or arithmetic of numbers and pi "
                                   f"(+ - * / and parentheses), got {value!r:.80}: {exc}") from None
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
    return bounded(x, source, field_name, limit)


def bounded(x: float, source: str | Path | None, field_name: str, limit: float) -> float:
    """x itself if ``|x| <= limit`` or x is infinite; otherwise a DescriptionError."""
    if math.isfinite(x) and abs(x) > limit:
        raise DescriptionError(source, field_name,
                               f"{x:g} is out of range; valid: |value| <= {limit:g} "
                               "(see 'Bounds' in robots/README.md)")
    return x


def vector3(value: Any, source: str | Path | None, field_name: str, *,
            limit: float) -> tuple[float, float, float]:
    """A list of exactly three numbers, each with |x| <= limit."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise DescriptionError(source, field_name,
                               f"expected a list of 3 numbers [x, y, z], got {value!r:.80}")
    return tuple(number(v, source, f"{field_name}[{k}]", limit=limit)  # type: ignore[return-value]
                 for k, v in enumerate(value))


def gravity_vector(value: Any, source: str | Path | None, field_name: str = "gravity"
                   ) -> tuple[float, float, float]:
    """The gravity vector [m/s^2]: three numbers with norm <= GRAVITY_MAX."""
    g = vector3(value, source, field_name, limit=GRAVITY_MAX)
    norm = math.sqrt(sum(v * v for v in g))
    if norm > GRAVITY_MAX:
        raise DescriptionError(source, field_name, f"norm {norm:g} m/s^2 is out of range; valid: "
                               f"<= {GRAVITY_MAX:g} m/s^2")
    return g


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
# the triangle inequality is enforced up to this relative rounding allowance ...
TRIANGLE_TOL = 1e-3
# ... plus mass * TRIANGLE_LENGTH^2: a tensor that misses the inequality by less than that is
# within a sub-millimetre thickness of a realisable body (a rank-1 tensor of a tiny link).
TRIANGLE_LENGTH = 1e-3    # [m]
URDF_INERTIA_HINT = ("pass --inertia-check semidefinite on the command line or "
                     "inertia_check='semidefinite' to generator.load/read/generate")


def yaml_inertia_hint(path: str | Path | None) -> str:
    """How to relax the inertia check for a YAML description."""
    name = Path(path).name if path else "the YAML file"
    return (f"add the key 'inertia_check: semidefinite' at the top level of {name} (or pass "
            "--inertia-check semidefinite / inertia_check='semidefinite')")


class DescriptionWarning(UserWarning):
    """A description is accepted but something in it deserves a look (e.g. a singular inertia)."""


def inertia_mode(data: dict[str, Any], source: str | Path | None,
                 override: str | None = None) -> str:
    """The inertia check mode: ``override`` (the caller's explicit choice) wins over the file's
    ``inertia_check`` key; the default is strict."""
    if override is not None:
        if override not in INERTIA_CHECKS:
            raise DescriptionError(source, "inertia_check", f"unknown value {override!r:.40} of "
                                   f"--inertia-check / inertia_check=; valid: {', '.join(INERTIA_CHECKS)}")
        return override
    mode = data.get("inertia_check", "strict")
    if mode not in INERTIA_CHECKS:
        raise DescriptionError(source, "inertia_check",
                               f"unknown value {mode!r:.40}; valid: {', '.join(INERTIA_CHECKS)}")
    return mode


def listing(names, limit: int = 20) -> str:
    """``names`` comma-separated for a message, the first ``limit`` of them when there are more
    (a file with thousands of links gets a message of one line, not of many kilobytes)."""
    names = list(names)
    shown = ", ".join(str(n) for n in names[:limit])
    return shown if len(names) <= limit else f"{shown}, ... ({len(names)} in all)"


def element_name(value: Any, source: str | Path | None, field_name: str, what: str = "joint") -> str:
    """A joint or link name: a non-empty string of printable characters, at most NAME_MAX long."""
    if not isinstance(value, str) or not value or not value.isprintable():
        raise DescriptionError(source, field_name, f"expected a {what} name (non-empty printable "
                               f"string, no newline or control character), got {value!r:.80}")
    if len(value) > NAME_MAX:
        raise DescriptionError(source, field_name, f"{what} name is {len(value)} characters long; "
                               f"use at most {NAME_MAX}")
    return value


def joint_name(value: Any, source: str | Path | None, field_name: str) -> str:
    """A joint name (see :func:`element_name`)."""
    return element_name(value, source, field_name, "joint")


def check_inertial(inertial: Inertial, source: str | Path | None, field_name: str,
                   mode: str = "strict", hint: str = "", sep: str = ".") -> Inertial:
    """Mass in [0, MASS_MAX] and a physically realisable inertia tensor about the COM.

    strict (the default): positive semidefinite with principal moments that satisfy the
    triangle inequality I1 + I2 >= I3 (up to TRIANGLE_TOL I3 + mass TRIANGLE_LENGTH^2). A zero
    principal moment (a thin rod, a lamina's limit) is accepted with a DescriptionWarning.
    semidefinite: only positive semidefinite; for published parameter sets known to violate
    the triangle inequality (the PUMA 560 consensus set). hint: how the caller relaxes the
    check for this file (named in the triangle-inequality message). sep: "." for YAML fields,
    "/" for URDF elements.
    """
    if not 0 <= inertial.mass <= MASS_MAX:
        raise DescriptionError(source, f"{field_name}{sep}mass",
                               f"must be in [0, {MASS_MAX:g}] kg, got {inertial.mass:g}")
    tensor = inertial.tensor()
    where = f"{field_name}{sep}inertia"
    if not np.all(np.isfinite(tensor)) or np.abs(tensor).max() > INERTIA_MAX:
        raise DescriptionError(source, where, f"components must be finite with |value| <= "
                               f"{INERTIA_MAX:g} kg m^2")
    if not np.any(tensor):
        return inertial
    eig = np.linalg.eigvalsh(tensor)
    scale = float(abs(eig).max())
    if eig[0] < -1e-12 * scale:
        raise DescriptionError(
            source, where,
            f"inertia tensor is not positive semidefinite (principal moments {eig.tolist()}); "
            "give all-zero inertia for a point mass or a tensor about the COM with moments >= 0")
    if mode == "semidefinite":
        return inertial
    allowance = TRIANGLE_TOL * eig[2] + inertial.mass * TRIANGLE_LENGTH ** 2
    if eig[0] + eig[1] < eig[2] - allowance:
        raise DescriptionError(
            source, where,
            f"principal moments {eig.tolist()} violate the triangle inequality "
            "(I1 + I2 >= I3); no rigid body has this inertia (a published set that is known to "
            f"violate it can be kept: {hint or 'set inertia_check to semidefinite'})")
    if eig[0] <= 1e-12 * scale:
        warnings.warn(f"{source}: {where}: inertia tensor is singular (principal moments "
                      f"{eig.tolist()}); accepted as the limit of a thin body",
                      DescriptionWarning, stacklevel=2)
    return inertial


def _where(chain: Chain, i: int, dh_field: str, urdf_field: str) -> str:
    """A field name in the vocabulary of the chain's file: DH rows or URDF elements."""
    if chain.kind == "urdf":
        return f"joint[{chain.joints[i].name}]{urdf_field}"
    return f"joints[{i}]{dh_field}"


def check_chain(chain: Chain) -> Chain:
    """Checks that need the whole chain (joint count, names unique, axes unit, limits ordered)."""
    src = chain.source
    if chain.n == 0:
        raise DescriptionError(src, "joints", "the chain has no moving joint")
    if chain.n > MAX_JOINTS:
        raise DescriptionError(src, "joints", f"the chain has {chain.n} moving joints; at most "
                               f"{MAX_JOINTS} are supported (choose a shorter chain with --tip)")
    seen: dict[str, int] = {}
    for i, joint in enumerate(chain.joints):
        if joint.name in seen:
            raise DescriptionError(src, _where(chain, i, ".name", ""),
                                   f"joint name {joint.name!r} already used by joints[{seen[joint.name]}]")
        seen[joint.name] = i
        if abs(np.linalg.norm(joint.axis) - 1.0) > 1e-9:
            raise DescriptionError(src, _where(chain, i, ".axis", "/axis@xyz"), "axis must be a unit vector")
        if joint.lower > joint.upper or joint.lower == INF or joint.upper == -INF:
            raise DescriptionError(src, _where(chain, i, ".limits", "/limit"),
                                   f"lower {joint.lower:g} and upper {joint.upper:g} do not bound "
                                   "a range (need lower <= upper, lower < inf, upper > -inf)")
    if len(chain.links) != chain.n:
        raise DescriptionError(src, "links", f"expected {chain.n} link inertials, got {len(chain.links)}")
    return chain

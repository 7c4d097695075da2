"""MJCF (MuJoCo's XML) -> :class:`Chain`, through the ``mujoco`` package (optional extra).

The file is compiled by MuJoCo itself (includes, defaults, angle units, inertia from geoms,
``fullinertia``/``diaginertia`` with ``quat``), and the chain is read from the compiled model:
body_pos/body_quat, jnt_pos/jnt_axis, body_mass/body_ipos/body_iquat/body_inertia,
dof_armature/dof_damping/dof_frictionloss, jnt_range and actuator force ranges.

Same rules as the URDF reader: the chain runs from ``base`` (default ``world``) down to ``tip``
(default the single leaf body below the base); bodies on the path without joints are fixed
transforms; bodies that hang off the chain are merged rigidly into the chain link they hang from,
with their own joints frozen at MuJoCo's reference configuration qpos0 (the pose the file is
written in: 0 unless a joint sets ``ref``); bodies fixed to the base, and everything above it,
do not enter. A body with several hinge/slide joints gives one chain joint each (massless links
in between, MuJoCo's order). The link frame of a chain body is its MuJoCo body frame.

q_i is MuJoCo's qpos of the joint (so a joint ``ref`` is honoured: the body is where the file puts
it at q = ref). Gravity is ``<option gravity>`` (zero when the gravity flag is disabled),
rotated into the base body's frame at qpos0.
"""

from __future__ import annotations

import math
import threading
from pathlib import Path

import numpy as np

from .description import (INF, JOINT_MAX, LENGTH_MAX, POSITION_LIMIT_MAX, Chain, Inertial, Joint,
                          check_chain, check_inertial, element_name, gravity_vector, listing, number)
from .errors import DescriptionError, GeneratorError
from .transforms import Step, xyz_rpy_steps
from .urdf import merge
from .urdf_writer import rpy_from_matrix

EXTRA_HINT = "pip install robot-dyngen[mujoco]"


class OptionalDependencyError(GeneratorError, ImportError):
    """An optional extra (mujoco, xacro) is needed for what was asked and is not installed."""


def _mujoco():
    try:
        import mujoco
    except ImportError:
        raise OptionalDependencyError(
            f"reading MJCF files needs the 'mujoco' package: {EXTRA_HINT}") from None
    return mujoco


_COMPILE_LOCK = threading.Lock()


def compile_model(path: Path):
    """MuJoCo's compiled model (mujoco.MjModel) of an MJCF file; errors name the file."""
    mujoco = _mujoco()
    path = Path(path)
    if not path.is_file():
        raise DescriptionError(path, None, "no such MJCF file")
    warnings: list[str] = []
    # MuJoCo's warning handler is one per process: compiles take turns, each restoring the
    # handler it found (another thread's simulation warnings meanwhile land in this list)
    with _COMPILE_LOCK:
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(warnings.append)   # instead of printing them to the terminal
        try:
            model = mujoco.MjModel.from_xml_path(str(path))
        except ValueError as exc:   # MuJoCo's compiler and XML errors
            text = " ".join(str(exc).split())
            raise DescriptionError(path, None, f"MuJoCo cannot compile this MJCF file: {text:.400}") from None
        finally:
            mujoco.set_mju_user_warning(previous)
    # MuJoCo reads "nan" as a number and only warns ("XML contains a 'NaN'"); a NaN it then
    # replaces (an inertial pos, for one) would reach the chain as some other value
    nan = [w for w in warnings if "xml contains a 'nan'" in w.lower()]
    if nan:
        raise DescriptionError(path, None, f"a number is NaN (MuJoCo: {nan[0].strip():.200}); "
                               "expected finite numbers in every attribute")
    return model


def _names(model, kind: str) -> list[str]:
    """The name of every body (kind "body") or joint ("joint") by id. An unnamed one gets
    ``<kind><id>``, or, when the file itself uses that name, ``<kind><id>_unnamed`` (then
    ``_unnamed2``, ...): unique, and the same on every read of the file."""
    count = model.nbody if kind == "body" else model.njnt
    given = [(model.body(i) if kind == "body" else model.joint(i)).name for i in range(count)]
    taken = {name for name in given if name}
    out = []
    for i, name in enumerate(given):
        if not name:
            name, k = f"{kind}{i}", 1
            while name in taken:
                name = f"{kind}{i}_unnamed{k if k > 1 else ''}"
                k += 1
            taken.add(name)
        out.append(name)
    return out


def body_names(model) -> list[str]:
    """Every body's name by id (world first), unnamed bodies named as in _names."""
    return _names(model, "body")


def joint_names(model) -> list[str]:
    """Every joint's name by id, unnamed joints named as in _names."""
    return _names(model, "joint")


def joint_type(model, j: int) -> str:
    """MuJoCo's type of joint j: "free", "ball", "slide" or "hinge"."""
    return ("free", "ball", "slide", "hinge")[int(model.jnt_type[j])]


def _quat_matrix(quat) -> np.ndarray:
    w, x, y, z = (float(v) for v in quat)
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _pose(pos, quat) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = _quat_matrix(quat)
    T[:3, 3] = pos
    return T


def matrix_steps(T: np.ndarray) -> tuple[Step, ...]:
    """Steps (translation, then URDF rpy) of a 4x4 rigid transform."""
    return xyz_rpy_steps(T[:3, 3], rpy_from_matrix(T[:3, :3]))


def _translation(v) -> tuple[Step, ...]:
    return tuple(Step(k, float(x)) for k, x in zip(("tx", "ty", "tz"), v) if x != 0.0)


def _rotation_about(axis: np.ndarray, angle: float) -> tuple[Step, ...]:
    """Steps of a rotation by ``angle`` [rad] about a unit axis (one step for +-x, y, z)."""
    if angle == 0.0:
        return ()
    for k, name in enumerate(("rx", "ry", "rz")):
        if abs(axis[k]) == 1.0:
            return (Step(name, float(axis[k]) * angle),)
    from .transforms import axis_angle_matrix
    T = np.eye(4)
    T[:3, :3] = axis_angle_matrix(axis, angle)
    return matrix_steps(T)


def _inertial(model, b: int) -> Inertial:
    """Body b's mass properties in its body frame (principal inertia rotated by body_iquat)."""
    R = _quat_matrix(model.body_iquat[b])
    t = R @ np.diag(model.body_inertia[b]) @ R.T
    t = (t + t.T) / 2
    return Inertial(float(model.body_mass[b]), tuple(float(v) for v in model.body_ipos[b]),
                    (float(t[0, 0]), float(t[0, 1]), float(t[0, 2]), float(t[1, 1]),
                     float(t[1, 2]), float(t[2, 2])))


def _effort(model, j: int) -> float:
    """Largest joint torque [N m] or force [N] the file allows, INF when it sets none.

    jnt_actfrcrange (``actuatorfrcrange``) bounds the joint directly; otherwise the actuators on
    the joint: |gear| * max|forcerange| each, or for a plain motor |gear| * gain * max|ctrlrange|.
    """
    mujoco = _mujoco()
    effort = INF
    if model.jnt_actfrclimited[j]:
        effort = float(np.max(np.abs(model.jnt_actfrcrange[j])))
    total, any_actuator = 0.0, False
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT) or model.actuator_trnid[a, 0] != j:
            continue
        any_actuator = True
        gear = abs(float(model.actuator_gear[a, 0]))
        motor = (int(model.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
                 and int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_NONE)
                 and int(model.actuator_dyntype[a]) == int(mujoco.mjtDyn.mjDYN_NONE))
        if model.actuator_forcelimited[a]:
            total += gear * float(np.max(np.abs(model.actuator_forcerange[a])))
        elif motor and model.actuator_ctrllimited[a]:
            total += gear * abs(float(model.actuator_gainprm[a, 0])) * float(
                np.max(np.abs(model.actuator_ctrlrange[a])))
        else:
            total = INF
    if any_actuator:
        effort = min(effort, total)
    return effort


def _select(model, src: Path, base: str | None, tip: str | None, bodies: list[str]) -> list[int]:
    """Body ids on the path from base (first) to tip (last); bodies: body_names(model)."""
    names = {name: b for b, name in enumerate(bodies)}
    children: dict[int, list[int]] = {b: [] for b in range(model.nbody)}
    for b in range(1, model.nbody):
        children[int(model.body_parentid[b])].append(b)
    base = base or "world"
    if base not in names:
        raise DescriptionError(src, "base", f"unknown base body {base!r}; bodies are: "
                               f"{listing(sorted(names))}")
    b0 = names[base]
    if tip is None:
        leaves, stack = [], [b0]
        while stack:
            cur = stack.pop()
            stack.extend(children[cur])
            if not children[cur]:
                leaves.append(bodies[cur])
        if len(leaves) != 1:
            raise DescriptionError(src, "tip", f"several leaf bodies below {base!r}: "
                                   f"{listing(sorted(leaves))}; choose one with --tip / 'tip:'")
        tip = leaves[0]
    if tip not in names:
        raise DescriptionError(src, "tip", f"unknown tip body {tip!r}; bodies are: "
                               f"{listing(sorted(names))}")
    path, cur = [], names[tip]
    while cur != b0:
        if cur == 0:
            raise DescriptionError(src, "tip", f"no path from base body {base!r} down to tip body "
                                   f"{tip!r} (is {tip!r} below {base!r}?)")
        path.append(cur)
        cur = int(model.body_parentid[cur])
    return [b0] + path[::-1]


def _chain_joints(model, src: Path, path: list[int], bodies: list[str]):
    """Chain joints, the body each moves, and the tool steps, walking the path base -> tip."""
    mujoco = _mujoco()
    jnames = joint_names(model)
    hinge, slide = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
    joints: list[Joint] = []
    owners: list[tuple[int, bool]] = []        # (body, last joint of that body)
    pending: tuple[Step, ...] = ()
    springs: list[str] = []
    for b in path[1:]:
        pending = pending + matrix_steps(_pose(model.body_pos[b], model.body_quat[b]))
        first, count = int(model.body_jntadr[b]), int(model.body_jntnum[b])
        for j in range(first, first + count):
            jname = jnames[j]
            jtype = int(model.jnt_type[j])
            if jtype not in (hinge, slide):
                kind = "free" if jtype == int(mujoco.mjtJoint.mjJNT_FREE) else "ball"
                raise DescriptionError(src, f"joint[{jname}]@type", f"{kind} joints on the chain "
                                       "are not supported; valid chain joints: hinge, slide (choose "
                                       "a base below it with --base)")
            axis = np.array(model.jnt_axis[j], dtype=float)
            axis = axis / np.linalg.norm(axis)
            ref = float(model.qpos0[model.jnt_qposadr[j]])
            d = int(model.jnt_dofadr[j])
            limited = bool(model.jnt_limited[j])
            common = dict(
                name=jname, axis=tuple(float(v) for v in axis),
                lower=float(model.jnt_range[j, 0]) if limited else -INF,
                upper=float(model.jnt_range[j, 1]) if limited else INF,
                effort=_effort(model, j), armature=float(model.dof_armature[d]),
                viscous=float(model.dof_damping[d]), coulomb=float(model.dof_frictionloss[d]))
            if jtype == hinge:
                anchor = np.array(model.jnt_pos[j], dtype=float)
                joints.append(Joint(kind="revolute", origin=pending + _translation(anchor)
                                    + _rotation_about(axis, -ref), post=_translation(-anchor),
                                    **common))  # type: ignore[arg-type]
            else:
                joints.append(Joint(kind="prismatic", origin=pending + _translation(-ref * axis),
                                    **common))  # type: ignore[arg-type]
            owners.append((b, j == first + count - 1))
            if model.jnt_stiffness[j] != 0:
                springs.append(jname)
            pending = ()
    if not joints:
        raise DescriptionError(src, "tip", f"no hinge or slide joint between "
                               f"{bodies[path[0]]!r} and {bodies[path[-1]]!r}")
    return joints, owners, pending, springs


def _checked_joint(joint: Joint, k: int, src: Path) -> Joint:
    """The bounds a URDF's joint is held to (robots/README.md, Bounds), on what MuJoCo compiled:
    a printable name of at most NAME_MAX characters, limits, effort, armature, damping and
    frictionloss finite and in range (the three last >= 0)."""
    name = element_name(joint.name, src, f"joint[{k}]@name")
    where = f"joint[{name}]"
    for attr, key in (("lower", "range"), ("upper", "range")):
        number(getattr(joint, attr), src, f"{where}@{key}", limit=POSITION_LIMIT_MAX, allow_inf=True)
    number(joint.effort, src, f"{where}@actuatorfrcrange (or its actuators' forcerange)",
           limit=JOINT_MAX, minimum=0, allow_inf=True)
    for attr, key in (("armature", "armature"), ("viscous", "damping"), ("coulomb", "frictionloss")):
        number(getattr(joint, attr), src, f"{where}@{key}", limit=JOINT_MAX, minimum=0)
    return joint


def _link_inertials(model, src: Path, owners: list[tuple[int, bool]], mode: str,
                    bodies: list[str]) -> list[Inertial]:
    """Each chain body with the subtree hanging from it (cut at the next chain body), merged."""
    children: dict[int, list[int]] = {b: [] for b in range(model.nbody)}
    for b in range(1, model.nbody):
        children[int(model.body_parentid[b])].append(b)
    chain_bodies = {b for b, _ in owners}
    out: list[Inertial] = []
    for b, last in owners:
        if not last:
            out.append(Inertial())
            continue
        parts, stack = [], [(b, np.eye(4))]
        while stack:
            cur, T = stack.pop()
            inertial = _inertial(model, cur)
            if inertial.mass > 0 or np.any(inertial.tensor()):
                parts.append((T, check_inertial(inertial, src, f"body[{bodies[cur]}]"
                                                "/inertial", mode)))
            for c in children[cur]:
                if c not in chain_bodies:
                    stack.append((c, T @ _pose(model.body_pos[c], model.body_quat[c])))
        out.append(merge(parts) if parts else Inertial())
    return out


# What the chain is read from, per body and per joint, with the MJCF attribute each comes from.
_BODY_FIELDS = (("body_pos", "pos"), ("body_quat", "quat (or euler, axisangle, xyaxes, zaxis)"),
                ("body_ipos", "inertial@pos"), ("body_iquat", "inertial@quat"),
                ("body_mass", "inertial@mass"), ("body_inertia", "inertial@diaginertia "
                                                               "(or fullinertia)"))
_JOINT_FIELDS = (("jnt_pos", "pos"), ("jnt_axis", "axis"), ("jnt_range", "range"))


def _check_finite(model, src: Path, bodies: list[str]) -> None:
    """DescriptionError naming the body or joint and the attribute when the compiled model holds
    a NaN or an infinity where the chain is read from (MuJoCo compiles ``quat="nan 0 0 1"``
    with a warning only)."""
    for field, attribute in _BODY_FIELDS:
        values = np.asarray(getattr(model, field), dtype=float).reshape(model.nbody, -1)
        for b in np.flatnonzero(~np.isfinite(values).all(axis=1)):
            raise DescriptionError(src, f"body[{bodies[b]}]@{attribute}",
                                   "not finite (NaN or infinity); expected finite numbers")
    names = joint_names(model)
    for field, attribute in _JOINT_FIELDS:
        values = np.asarray(getattr(model, field), dtype=float).reshape(model.njnt, -1)
        for j in np.flatnonzero(~np.isfinite(values).all(axis=1)):
            raise DescriptionError(src, f"joint[{names[j]}]@{attribute}",
                                   "not finite (NaN or infinity); expected finite numbers")
    qpos0 = np.asarray(model.qpos0, dtype=float)
    for j in range(model.njnt):
        if not np.isfinite(qpos0[int(model.jnt_qposadr[j])]).all():
            raise DescriptionError(src, f"joint[{names[j]}]@ref", "not finite (NaN or infinity); "
                                   "expected a finite number")


def _stages(model, path: list[int]):
    """stage(body): how many chain joints lie between the base and ``body`` as the chain sees
    it, the count at ``body``'s nearest ancestor on the path (a body hanging off the chain is
    rigid with it; one above the base, or the base, 0). Two bodies are moved apart by the
    chain's joints exactly when their stages differ."""
    counts, total = {path[0]: 0}, 0
    for b in path[1:]:
        total += int(model.body_jntnum[b])
        counts[b] = total

    def stage(body: int) -> int:
        while body not in counts:
            if body <= 0:
                return 0
            body = int(model.body_parentid[body])
        return counts[body]
    return stage


def _tendon_bodies_and_joints(model, t: int) -> tuple[list[int], list[int]]:
    """The bodies (of its sites and wrapping geoms) and the joints a tendon passes over."""
    mujoco = _mujoco()
    wrap = mujoco.mjtWrap
    bodies, joints = [], []
    for w in range(int(model.tendon_adr[t]), int(model.tendon_adr[t]) + int(model.tendon_num[t])):
        kind, obj = int(model.wrap_type[w]), int(model.wrap_objid[w])
        if kind == int(wrap.mjWRAP_JOINT):
            joints.append(obj)
        elif kind == int(wrap.mjWRAP_SITE):
            bodies.append(int(model.site_bodyid[obj]))
        elif kind in (int(wrap.mjWRAP_SPHERE), int(wrap.mjWRAP_CYLINDER)):
            bodies.append(int(model.geom_bodyid[obj]))
    return bodies, joints


def _constraints(model, src: Path, path: list[int], joints: list[Joint]) -> int:
    """DescriptionError for an active equality constraint that closes a loop or couples joints
    of the chain (the chain's dynamics would silently be those of another mechanism); else the
    number of active constraints, all of which touch nothing the chain moves (a gripper's
    coupled fingers below the tip, frozen at qpos0) and are ignored.

    joint: refused when it names a chain joint; connect and weld: when the chain's joints move
    its two bodies apart; tendon: when a tendon it names passes over a chain joint or over
    bodies the chain moves apart; any other kind (flex, distance): refused."""
    mujoco = _mujoco()
    eq = mujoco.mjtEq
    chain_joints = {j.name for j in joints}
    jnames, bodies = joint_names(model), body_names(model)
    fix = ("; a serial chain cannot describe it (deactivate it with active=\"false\" or choose "
           "another chain with --base/--tip)")
    stage, ignored = _stages(model, path), 0
    for i in range(model.neq):
        if not bool(model.eq_active0[i]):
            continue
        kind, a, b = int(model.eq_type[i]), int(model.eq_obj1id[i]), int(model.eq_obj2id[i])
        label = f"{model.equality(i).name or i!s:.60}"
        if kind == int(eq.mjEQ_JOINT):
            named = chain_joints & {jnames[x] for x in (a, b) if x >= 0}
            if named:
                raise DescriptionError(src, f"equality/joint[{label}]", "couples the chain's "
                                       f"joint(s) {', '.join(sorted(named))}" + fix)
        elif kind in (int(eq.mjEQ_CONNECT), int(eq.mjEQ_WELD)):
            if int(model.eq_objtype[i]) == int(mujoco.mjtObj.mjOBJ_SITE):
                a, b = int(model.site_bodyid[a]), int(model.site_bodyid[b])
            if stage(a) != stage(b):
                tag = "connect" if kind == int(eq.mjEQ_CONNECT) else "weld"
                raise DescriptionError(src, f"equality/{tag}[{label}]", f"joins bodies {bodies[a]!r} "
                                       f"and {bodies[b]!r}, which the chain's joints move apart: a "
                                       "closed loop" + fix)
        elif kind == int(eq.mjEQ_TENDON):
            for t in (a, b):
                if t < 0:
                    continue
                on, over = _tendon_bodies_and_joints(model, t)
                named = chain_joints & {jnames[j] for j in over}
                if named or len({stage(x) for x in on}) > 1:
                    what = (f"joint(s) {', '.join(sorted(named))}" if named
                            else "bodies that the chain's joints move apart")
                    raise DescriptionError(src, f"equality/tendon[{label}]", "couples the chain "
                                           f"through a tendon over the chain's {what}" + fix)
        else:
            names = {int(v): k for k, v in eq.__members__.items()}
            raise DescriptionError(src, f"equality[{label}]", f"a constraint of kind "
                                   f"{names.get(kind, kind)} is not supported; valid on a chain's "
                                   "model: joint, connect, weld and tendon constraints that leave "
                                   "the chain free" + fix)
        ignored += 1
    return ignored


def _gravity(model, base_body: int) -> tuple[float, float, float]:
    """<option gravity> in the base body's frame at qpos0 [m/s^2] (zero if disabled)."""
    mujoco = _mujoco()
    if int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_GRAVITY):
        return (0.0, 0.0, 0.0)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    R = np.array(data.xmat[base_body]).reshape(3, 3)
    g = R.T @ np.array(model.opt.gravity, dtype=float)
    return tuple(float(v) + 0.0 for v in g)  # type: ignore[return-value]


def chain_from_mjcf(path: Path, name: str, base: str | None = None, tip: str | None = None,
                    gravity: tuple[float, float, float] | None = None,
                    inertia_check: str = "strict") -> Chain:
    """Cut the serial chain base -> tip out of an MJCF file (see the module docstring).

    path: the .xml file; name: the robot name (a valid identifier, checked by the caller);
    base, tip: body names (default ``world`` and the single leaf below it); gravity: in the base
    frame [m/s^2], default the file's ``<option gravity>``. Kind "urdf" (a tree cut into a chain);
    ``info`` records the origin.
    """
    mujoco = _mujoco()
    src = Path(path)
    model = compile_model(src)
    bodies = body_names(model)
    _check_finite(model, src, bodies)
    path_bodies = _select(model, src, base, tip, bodies)
    joints, owners, tool, springs = _chain_joints(model, src, path_bodies, bodies)
    inertials = _link_inertials(model, src, owners, inertia_check, bodies)
    link_names = [bodies[b] if last else f"{bodies[b]}.{joints[k].name}"
                  for k, (b, last) in enumerate(owners)]
    info = [("source", f"MJCF {src.name}, compiled by mujoco {mujoco.__version__}; joints off "
             "the chain frozen at qpos0")]
    if springs:
        info.append(("ignored", f"joint springs (stiffness) of {', '.join(springs)}"))
    constraints = _constraints(model, src, path_bodies, joints)
    if constraints or model.ntendon:   # counts only: their names stay out of generated files
        info.append(("ignored", ", ".join(
            ([f"{constraints} equality constraint(s) off the chain"] if constraints else [])
            + ([f"{model.ntendon} tendon(s)"] if model.ntendon else []))))
    joints = [_checked_joint(j, k, src) for k, j in enumerate(joints)]
    for b in path_bodies:
        element_name(bodies[b], src, f"body[{b}]@name", "body")
    for k, steps in [(k, j.origin) for k, j in enumerate(joints)] + [(len(joints), tool)]:
        for step in steps:
            if step.kind[0] == "t":
                number(step.value, src, f"joint[{k}]: a body's pos or a joint's pos (the "
                       f"translation to {'the tip' if k == len(joints) else repr(joints[k].name)})",
                       limit=LENGTH_MAX)
    if gravity is None:
        gravity = gravity_vector(list(_gravity(model, path_bodies[0])), src, "option@gravity")
    chain = Chain(name=name, kind="urdf", joints=tuple(joints), links=tuple(inertials),
                  tool=tool, gravity=gravity,
                  base_link=bodies[path_bodies[0]],
                  tip_link=bodies[path_bodies[-1]], link_names=tuple(link_names),
                  source=str(src), info=tuple(info))
    return check_chain(chain)


__all__ = ["chain_from_mjcf", "compile_model", "body_names", "joint_names", "joint_type",
           "OptionalDependencyError"]

"""Independent Pinocchio oracle for the generated dynamics.

This module deliberately does NOT import anything from the package under test
(`generator`).  It reads a robot description (the YAML schema of robots/README.md,
DH or URDF kind, or a bare .urdf file) on its own and builds a Pinocchio model of
the same serial chain, following the conventions of docs/conventions.md:

* q in chain order base -> tip; revolute in rad, prismatic in m; continuous joints
  are plain angles (the oracle maps them to Pinocchio's (cos, sin) internally).
* Everything (fk, J, Jdot, gravity) is expressed in the BASE frame of the chain.
* J rows are [v; w] (LOCAL_WORLD_ALIGNED for the tip frame, base-frame axes).
* M from CRBA (symmetrised), C = Pinocchio's Coriolis matrix (Christoffel-consistent),
  G = generalized gravity, rnea = rigid-body inverse dynamics (no friction/armature).
* URDF: links hanging off the chain are merged rigidly at their joints' zero
  (neutral) position into the chain link they hang from (pin.buildReducedModel);
  links fixed to the base do not enter the dynamics.

Usage::

    from oracle import oracle_from_file
    o = oracle_from_file("robots/puma560.yaml")
    o.M(q), o.C(q, qd), o.G(q), o.J(q), o.Jdot(q, qd), o.fk(q), o.rnea(q, qd, qdd)
"""
from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

__all__ = ["PinocchioOracle", "oracle_from_file", "dh_oracle", "urdf_oracle",
           "rpy_matrix"]

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
_MOVING_URDF_TYPES = ("revolute", "continuous", "prismatic")
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


# --------------------------------------------------------------------------- helpers
def rpy_matrix(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), as in URDF."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _se3_xyz_rpy(spec) -> pin.SE3:
    if spec is None:
        return pin.SE3.Identity()
    xyz = np.asarray(spec.get("xyz", [0.0, 0.0, 0.0]), dtype=float).reshape(3)
    rpy = spec.get("rpy", [0.0, 0.0, 0.0])
    return pin.SE3(rpy_matrix(rpy), xyz)


def _rotz(t) -> pin.SE3:
    c, s = np.cos(t), np.sin(t)
    return pin.SE3(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]), np.zeros(3))


def _rotx(t) -> pin.SE3:
    c, s = np.cos(t), np.sin(t)
    return pin.SE3(np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]]), np.zeros(3))


def _trans(x=0.0, y=0.0, z=0.0) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z], dtype=float))


def _inertia_from_yaml(spec) -> pin.Inertia:
    """`inertial` block (mass, com, inertia{ixx..}) -> pin.Inertia in the link frame."""
    if not spec:
        return pin.Inertia.Zero()
    m = float(spec.get("mass", 0.0))
    com = np.asarray(spec.get("com", [0.0, 0.0, 0.0]), dtype=float).reshape(3)
    I = spec.get("inertia") or {}
    unknown = set(I) - {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}
    if unknown:
        raise ValueError(f"unknown inertia keys {sorted(unknown)}")
    g = lambda k: float(I.get(k, 0.0))  # noqa: E731
    Ic = np.array([[g("ixx"), g("ixy"), g("ixz")],
                   [g("ixy"), g("iyy"), g("iyz")],
                   [g("ixz"), g("iyz"), g("izz")]])
    return pin.Inertia(m, com, Ic)


def _gravity(spec) -> np.ndarray:
    g = np.asarray(spec if spec is not None else DEFAULT_GRAVITY, dtype=float).reshape(3)
    return g


# --------------------------------------------------------------------------- oracle
class PinocchioOracle:
    """Rigid-body quantities of one serial chain, computed with Pinocchio.

    Attributes: n (dof), joint_names (chain order), model, data, tip_frame_id,
    base_pose (4x4 pose of the base frame in Pinocchio's world; identity for DH).
    """

    def __init__(self, model: pin.Model, tip_frame_id: int, joint_names,
                 base_pose: pin.SE3 | None = None):
        self.model = model
        self.data = model.createData()
        self.tip_frame_id = int(tip_frame_id)
        self.joint_names = list(joint_names)
        self.n = int(model.nv)
        if len(self.joint_names) != self.n or model.njoints - 1 != self.n:
            raise ValueError("every Pinocchio joint must be a 1-dof chain joint")
        self._base = base_pose if base_pose is not None else pin.SE3.Identity()
        self._Rb = self._base.rotation.copy()   # base axes -> world axes
        # q (plain, one per joint) -> Pinocchio configuration
        self._qmap = []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nv != 1 or jm.nq not in (1, 2):
                raise ValueError(f"joint {model.names[j]}: unsupported (nq={jm.nq}, nv={jm.nv})")
            self._qmap.append((jm.idx_q, jm.nq))
        self._continuous = any(nq == 2 for _, nq in self._qmap)

    # -- conversions
    @property
    def base_pose(self) -> np.ndarray:
        return self._base.homogeneous.copy()

    def q_pin(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(self.n)
        if not self._continuous:
            return q.copy()
        out = np.zeros(self.model.nq)
        for i, (iq, nq) in enumerate(self._qmap):
            if nq == 1:
                out[iq] = q[i]
            else:
                out[iq], out[iq + 1] = np.cos(q[i]), np.sin(q[i])
        return out

    def _v(self, qd) -> np.ndarray:
        return np.asarray(qd, dtype=float).reshape(self.n).copy()

    def _to_base(self, J6: np.ndarray) -> np.ndarray:
        if np.allclose(self._Rb, np.eye(3), atol=0, rtol=0):
            return J6
        out = np.empty_like(J6)
        out[:3] = self._Rb.T @ J6[:3]
        out[3:] = self._Rb.T @ J6[3:]
        return out

    # -- kinematics
    def fk(self, q) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, self.q_pin(q))
        T = self._base.actInv(self.data.oMf[self.tip_frame_id])
        return T.homogeneous.copy()

    def J(self, q) -> np.ndarray:
        J = pin.computeFrameJacobian(self.model, self.data, self.q_pin(q),
                                     self.tip_frame_id, _LWA)
        return self._to_base(np.array(J).reshape(6, self.n))   # eigenpy returns (6,) for n = 1

    def Jdot(self, q, qd) -> np.ndarray:
        pin.computeJointJacobiansTimeVariation(self.model, self.data, self.q_pin(q), self._v(qd))
        pin.updateFramePlacements(self.model, self.data)
        Jd = pin.getFrameJacobianTimeVariation(self.model, self.data, self.tip_frame_id, _LWA)
        return self._to_base(np.array(Jd).reshape(6, self.n))

    # -- dynamics
    def M(self, q) -> np.ndarray:
        M = np.array(pin.crba(self.model, self.data, self.q_pin(q))).reshape(self.n, self.n)
        M = np.triu(M) + np.triu(M, 1).T
        return M

    def C(self, q, qd) -> np.ndarray:
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, self.q_pin(q),
                                                  self._v(qd))).reshape(self.n, self.n)

    def G(self, q) -> np.ndarray:
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, self.q_pin(q)))

    def rnea(self, q, qd, qdd) -> np.ndarray:
        return np.array(pin.rnea(self.model, self.data, self.q_pin(q), self._v(qd), self._v(qdd)))

    def total_mass(self) -> float:
        """Mass of everything that moves (sum over the chain bodies, merged subtrees included)."""
        return float(sum(self.model.inertias[j].mass for j in range(1, self.model.njoints)))

    def __repr__(self):
        return f"PinocchioOracle(n={self.n}, joints={self.joint_names})"


# --------------------------------------------------------------------------- DH
def _snapped_dh(desc: dict, tol: float) -> dict:
    """``desc`` with its fixed rotations within ``tol`` of a quarter turn made exact: alpha,
    the revolute rows' offset, the prismatic rows' theta and the base's and tool's rpy."""
    desc = copy.deepcopy(desc)
    for row in desc.get("joints") or []:
        revolute = row.get("type", "revolute") == "revolute"
        for key in ("alpha", "offset" if revolute else "theta"):
            if key in row:
                row[key] = _snap(float(row[key]), tol)
    for key in ("base", "tool"):
        if isinstance(desc.get(key), dict) and "rpy" in desc[key]:
            desc[key]["rpy"] = [_snap(float(v), tol) for v in desc[key]["rpy"]]
    return desc


def dh_oracle(desc: dict) -> PinocchioOracle:
    """Build the oracle for a DH-table description (already parsed YAML dict); a
    ``snap_angles:`` key is applied as the generator applies it."""
    if desc.get("snap_angles") is not None:
        desc = _snapped_dh(desc, float(desc["snap_angles"]))
    conv = desc.get("convention")
    if conv not in ("standard", "modified"):
        raise ValueError(f"convention must be 'standard' or 'modified', got {conv!r}")
    rows = desc.get("joints") or []
    if not rows:
        raise ValueError("DH description without joints")

    model = pin.Model()
    model.name = str(desc.get("name", "dh_robot"))
    model.gravity = pin.Motion(_gravity(desc.get("gravity")), np.zeros(3))
    base = _se3_xyz_rpy(desc.get("base"))
    tool = _se3_xyz_rpy(desc.get("tool"))

    # Each DH row is split as T_{i-1,i} = pre_i * Z-motion(q_i) * post_i.
    # Pinocchio joint i sits at frame (DH frame i-1) * pre_i, its parent being the
    # previous Pinocchio joint frame, which is DH frame i-1 composed with post_{i-1}^-1:
    #   placement_i = post_{i-1} * pre_i  (post_0 := base).
    # Body i (link i, inertial given in DH frame i) has placement post_i in joint i.
    names = []
    parent = 0
    prev_post = base
    for k, row in enumerate(rows):
        row = row or {}
        jtype = row.get("type", "revolute")
        name = str(row.get("name", f"q{k + 1}"))
        a = float(row.get("a", 0.0))
        alpha = float(row.get("alpha", 0.0))
        off = float(row.get("offset", 0.0))
        if jtype == "revolute":
            if float(row.get("theta", 0.0)) != 0.0:
                raise ValueError(f"{name}: revolute row with a fixed theta (use offset)")
            d = float(row.get("d", 0.0))
            theta_fix = 0.0
            jmodel = pin.JointModelRZ()
        elif jtype == "prismatic":
            if float(row.get("d", 0.0)) != 0.0:
                raise ValueError(f"{name}: prismatic row with a fixed d (use offset)")
            theta_fix = float(row.get("theta", 0.0))
            d = 0.0
            jmodel = pin.JointModelPZ()
        else:
            raise ValueError(f"{name}: unknown joint type {jtype!r}")

        if jtype == "revolute":
            zpre = _rotz(off)                      # Rz(offset); motion Rz(q); Tz(d) commutes
            zpost = _trans(z=d)
        else:
            zpre = _rotz(theta_fix) * _trans(z=off)  # Rz(theta) Tz(offset); motion Tz(q)
            zpost = pin.SE3.Identity()
        if conv == "standard":                     # Rz(theta) Tz(d) Tx(a) Rx(alpha)
            pre = zpre
            post = zpost * _trans(x=a) * _rotx(alpha)
        else:                                      # Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta) Tz(d)
            pre = _rotx(alpha) * _trans(x=a) * zpre
            post = zpost

        jid = model.addJoint(parent, jmodel, prev_post * pre, name)
        body_inertia = post.act(_inertia_from_yaml(row.get("inertial")))
        model.appendBodyToJoint(jid, body_inertia, pin.SE3.Identity())
        model.addFrame(pin.Frame(f"link{k + 1}", jid, post, pin.FrameType.BODY))
        names.append(name)
        parent = jid
        prev_post = post

    tip_id = model.addFrame(pin.Frame("tip", parent, prev_post * tool, pin.FrameType.OP_FRAME))
    return PinocchioOracle(model, tip_id, names)


# --------------------------------------------------------------------------- URDF
def _urdf_tree(urdf_path: Path):
    root = ET.parse(str(urdf_path)).getroot()
    links = [l.get("name") for l in root.findall("link")]
    joints = {}
    child_joints = {l: [] for l in links}
    parent_joint = {}
    for j in root.findall("joint"):
        name = j.get("name")
        p = j.find("parent").get("link")
        c = j.find("child").get("link")
        joints[name] = {"type": j.get("type"), "parent": p, "child": c}
        child_joints.setdefault(p, []).append(name)
        parent_joint[c] = name
    roots = [l for l in links if l not in parent_joint]
    if len(roots) != 1:
        raise ValueError(f"{urdf_path}: expected one root link, found {roots}")
    return roots[0], links, joints, child_joints, parent_joint


def _snap(angle: float, tol: float) -> float:
    """``angle`` made the nearest multiple of pi/2 when it is within ``tol`` of it."""
    k = round(angle / (np.pi / 2))
    return k * (np.pi / 2) if abs(angle - k * (np.pi / 2)) <= tol else angle


def _snapped_urdf(urdf_path: Path, joint_names: list[str], tol: float) -> str:
    """The URDF's text with the rpy of the named joints' origins snapped (snap_angles:)."""
    tree = ET.parse(urdf_path)
    for joint in tree.getroot().iter("joint"):
        origin = joint.find("origin")
        if joint.get("name") in joint_names and origin is not None and origin.get("rpy"):
            rpy = [_snap(float(v), tol) for v in origin.get("rpy").split()]
            origin.set("rpy", " ".join(repr(v) for v in rpy))
    return ET.tostring(tree.getroot(), encoding="unicode")


def urdf_oracle(urdf_path, base: str | None = None, tip: str | None = None,
                gravity=None, snap_angles: float | None = None) -> PinocchioOracle:
    """Oracle for the serial chain base -> tip of a URDF.

    All joints not on the path base -> tip are locked at their neutral (zero)
    position; Pinocchio merges their subtrees' inertia into the chain body they
    hang from, or into the universe for everything upstream of / fixed to the base.
    snap_angles: the rotations of the joints on that path within this many radians of a
    quarter turn are made exact first (a description's ``snap_angles:`` key).
    """
    urdf_path = Path(urdf_path)
    root, links, joints, child_joints, parent_joint = _urdf_tree(urdf_path)
    base = base or root
    if base not in child_joints:
        raise ValueError(f"base link {base!r} not in {urdf_path}")

    if tip is None:
        leaves, stack = [], [base]
        while stack:
            l = stack.pop()
            kids = child_joints.get(l, [])
            if not kids:
                leaves.append(l)
            stack.extend(joints[j]["child"] for j in kids)
        if len(leaves) != 1:
            raise ValueError(f"tip not given and the links below {base!r} have "
                             f"{len(leaves)} leaves: {sorted(leaves)}")
        tip = leaves[0]
    if tip not in child_joints:
        raise ValueError(f"tip link {tip!r} not in {urdf_path}")

    # path of URDF joints from base down to tip
    path, l = [], tip
    while l != base:
        if l not in parent_joint:
            raise ValueError(f"tip {tip!r} is not below base {base!r}")
        jn = parent_joint[l]
        path.append(jn)
        l = joints[jn]["parent"]
    path.reverse()
    chain = []
    for jn in path:
        jt = joints[jn]["type"]
        if jt in _MOVING_URDF_TYPES:
            chain.append(jn)
        elif jt != "fixed":
            raise ValueError(f"joint {jn!r} of type {jt!r} on the chain is not supported")
    if not chain:
        raise ValueError(f"no moving joint between {base!r} and {tip!r}")

    if snap_angles is None:
        full = pin.buildModelFromUrdf(str(urdf_path))  # mimic=False: mimics are plain joints
    else:
        full = pin.buildModelFromXML(_snapped_urdf(urdf_path, path, snap_angles))
    lock = [full.getJointId(nm) for nm in full.names[1:] if nm not in chain]
    q_ref = pin.neutral(full)   # angle 0 also for continuous joints ([cos, sin] = [1, 0])
    model = pin.buildReducedModel(full, lock, q_ref) if lock else full.copy()
    got = list(model.names[1:])
    if got != chain:
        raise AssertionError(f"reduced model joints {got} != chain {chain}")

    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    # link frames are BODY frames (a joint may carry the same name as a link)
    if not model.existFrame(base, pin.FrameType.BODY):
        raise ValueError(f"no frame for base link {base!r}")
    bid = model.getFrameId(base, pin.FrameType.BODY)
    if model.frames[bid].parentJoint != 0:
        raise AssertionError("base link moves in the reduced model")
    T_wb = pin.SE3(data.oMf[bid])
    g_base = _gravity(gravity)
    model.gravity = pin.Motion(T_wb.rotation @ g_base, np.zeros(3))
    tip_id = model.getFrameId(tip, pin.FrameType.BODY)
    return PinocchioOracle(model, tip_id, chain, base_pose=T_wb)


# --------------------------------------------------------------------------- entry
def oracle_from_file(path, base: str | None = None, tip: str | None = None) -> PinocchioOracle:
    """Oracle for a robot YAML (DH or URDF kind) or a bare .urdf file.

    `base`/`tip` override the YAML's (or, for a .urdf, the defaults).
    URDF-kind YAML `joints:` extras (armature, friction) are ignored: they are not
    rigid-body terms.
    """
    path = Path(path)
    if path.suffix.lower() == ".urdf":
        return urdf_oracle(path, base=base, tip=tip)
    if path.suffix.lower() in (".xacro",):
        raise NotImplementedError("xacro input: expand it to URDF first")
    with open(path) as f:
        desc = yaml.safe_load(f)
    if not isinstance(desc, dict):
        raise ValueError(f"{path}: not a mapping")
    if "urdf" in desc:
        upath = Path(desc["urdf"])
        if not upath.is_absolute():
            upath = path.parent / upath
        if upath.suffix.lower() == ".xacro":
            raise NotImplementedError("xacro input: expand it to URDF first")
        return urdf_oracle(upath, base=base or desc.get("base"), tip=tip or desc.get("tip"),
                           gravity=desc.get("gravity"), snap_angles=desc.get("snap_angles"))
    if "convention" in desc:
        if base is not None or tip is not None:
            raise ValueError("base/tip overrides apply to URDF chains only")
        return dh_oracle(desc)
    raise ValueError(f"{path}: neither a DH table (convention:) nor a URDF chain (urdf:)")

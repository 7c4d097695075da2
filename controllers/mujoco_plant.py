"""An independent plant: the arm simulated by MuJoCo from its URDF (optional extra ``mujoco``).

The generated dynamics are not used: MuJoCo builds its own model from the robot's URDF (a
.urdf file, or a YAML with ``urdf:``) and integrates it with its own RK4 (``mjINT_RK4``) under
the applied joint torques. The URDF is read with its <visual> and <collision> elements removed
(no meshes are read), every joint that is not one of the chain's made fixed (the generator
merges such links at their joints' zero position, and so does this), fixed-joint bodies kept
as bodies (``fusestatic="false"``) and inertias taken from <inertial> only
(``inertiafromgeom="false"``). Other descriptions (DH tables, MJCF, xacro) are refused with the
way out: ``python cli.py export ROBOT --urdf --out DIR`` writes the chain as a URDF, which is
then the robot (the controllers package uses only the generator's public API, which has no
URDF writer; the gravity of a DH YAML is not a URDF field and becomes the default -z).

MuJoCo's world is the URDF's root frame; gravity is the description's, rotated from the base
link's frame into the world. Joint armature, viscous damping and Coulomb friction come from the
model (MuJoCo's ``dof_armature``, ``dof_damping``, ``dof_frictionloss``; MuJoCo's Coulomb
friction is a constraint force, not the sign law of generator.joint_law, so the two plants
agree exactly only without Coulomb friction). Joint limits are disabled, as in the built-in
plant. A payload is a body of that mass on a fixed joint at the tip frame's origin.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from .base import ControllerError, RobotModel, require_model

__all__ = ["MujocoPlantError", "MujocoPlant", "plant_urdf", "EXTRA_HINT"]

EXTRA_HINT = "pip install robot-dyngen[mujoco]"
PAYLOAD_BODY = "dyngen_payload"
# A point payload's inertia about its centre [kg m^2]: MuJoCo needs a positive inertia on a
# body with mass; 1e-12 kg m^2 is far below anything an arm link has.
PAYLOAD_INERTIA = 1e-12


class MujocoPlantError(ControllerError, RuntimeError):
    """The MuJoCo plant cannot be built (mujoco missing, no description, a URDF MuJoCo rejects)."""


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:
        raise MujocoPlantError(f"--plant mujoco needs the optional 'mujoco' package: {EXTRA_HINT}") from None
    return mujoco


def _description(robot: RobotModel) -> tuple[Any, Path]:
    """The chain of the generated ``robot`` (from its build's manifest) and its URDF file."""
    import generator
    import yaml

    folder = getattr(robot, "folder", None)
    manifest = Path(folder) / "manifest.json" if folder is not None else None
    if manifest is None or not manifest.is_file():
        raise MujocoPlantError(f"{robot.name}: the MuJoCo plant needs a model from generator.load (its build's "
                               "manifest names the description file)")
    data = json.loads(manifest.read_text())
    request, source = data.get("request", {}), Path(data.get("source", ""))
    if not source.is_file():
        raise MujocoPlantError(f"{robot.name}: the description {source} of this build is gone; regenerate it")
    chain = generator.read(source, base=request.get("base"), tip=request.get("tip"),
                           inertia_check=request.get("inertia_check"),
                           package_paths=request.get("package_paths") or None, xacro=bool(request.get("xacro")))
    urdf = None
    if chain.kind == "urdf":
        if source.suffix.lower() == ".urdf":
            urdf = source
        elif source.suffix.lower() in (".yaml", ".yml"):
            entry = (yaml.safe_load(source.read_text()) or {}).get("urdf")   # read by generator.read already
            if isinstance(entry, str) and entry.lower().endswith(".urdf"):
                urdf = (source.parent / entry).resolve()
    if urdf is None or not urdf.is_file():
        raise MujocoPlantError(f"{robot.name}: --plant mujoco runs MuJoCo on the robot's URDF, and {source.name} is "
                               f"not a URDF description ({chain.kind}); write one with `python cli.py export "
                               f"{source} --urdf --out DIR` and use DIR/{chain.name}.urdf as the robot")
    return chain, urdf


def plant_urdf(robot: RobotModel, payload: float = 0.0) -> tuple[str, str, str, str]:
    """The URDF text MuJoCo loads, the file it came from, and the base and tip link names in it."""
    chain, path = _description(robot)
    try:
        root = ET.fromstring(path.read_text())
    except ET.ParseError as exc:
        raise MujocoPlantError(f"{path}: not XML MuJoCo can read: {exc}") from None
    origin, base, tip = str(path), chain.base_link, chain.tip_link
    moving = set(chain.joint_names)
    for joint in root.iter("joint"):
        if joint.get("name") not in moving and joint.get("type") != "fixed":
            joint.set("type", "fixed")
    for parent in list(root.iter()):
        for child in list(parent):
            if child.tag in ("visual", "collision", "mujoco"):
                parent.remove(child)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", discardvisual="true", fusestatic="false",
                  inertiafromgeom="false", balanceinertia="false", angle="radian")
    if payload > 0.0:
        link = ET.SubElement(root, "link", name=PAYLOAD_BODY)
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=repr(float(payload)))
        i = repr(PAYLOAD_INERTIA)
        ET.SubElement(inertial, "inertia", ixx=i, iyy=i, izz=i, ixy="0", ixz="0", iyz="0")
        joint = ET.SubElement(root, "joint", name=PAYLOAD_BODY + "_mount", type="fixed")
        ET.SubElement(joint, "parent", link=tip)
        ET.SubElement(joint, "child", link=PAYLOAD_BODY)
        ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    return ET.tostring(root, encoding="unicode"), origin, base, tip


class MujocoPlant:
    """The arm in MuJoCo, stepped like :class:`controllers.simulation.TorquePlant`.

    timestep [s]: MuJoCo's step, the length every :meth:`step` must be called with.
    scale: the rigid-body dynamics times ``scale`` (every body mass and inertia, centres
    unchanged: the built-in plant's model_error). extra_viscous [N m s/rad], extra_coulomb
    [N m]: joint friction added on every joint.
    """

    def __init__(self, robot: RobotModel, timestep: float, payload: float = 0.0, scale: float = 1.0,
                 extra_viscous: float = 0.0, extra_coulomb: float = 0.0):
        mujoco = _mujoco()
        self.robot = require_model(robot)
        text, self.origin, self.base, self.tip = plant_urdf(robot, payload)
        try:
            m = mujoco.MjModel.from_xml_string(text)
        except ValueError as exc:
            why = (" (a link inertia breaks the triangle inequality A + B >= C of its principal moments, which "
                   "no rigid body has; MuJoCo's balanceinertia would change the physics, so fix the description)"
                   if "A + B >= C" in str(exc) else "")
            raise MujocoPlantError(f"{robot.name}: MuJoCo rejects the plant's URDF ({self.origin}): "
                                   f"{str(exc).strip()}{why}") from None
        self.model, self.data, self._mj = m, mujoco.MjData(m), mujoco
        m.opt.timestep = float(timestep)
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        m.body_mass[:] *= scale
        m.body_inertia[:] *= scale
        if payload > 0.0:
            b = m.body(PAYLOAD_BODY).id
            m.body_mass[b], m.body_inertia[b] = payload, PAYLOAD_INERTIA
        self._qadr, self._dadr = self._addresses(m, robot)
        m.jnt_limited[:] = 0
        n = int(robot.n)
        m.dof_armature[self._dadr] = np.asarray(robot.armature, dtype=float)
        m.dof_damping[self._dadr] = np.asarray(robot.viscous, dtype=float) + extra_viscous * np.ones(n)
        m.dof_frictionloss[self._dadr] = np.asarray(robot.coulomb, dtype=float) + extra_coulomb * np.ones(n)
        mujoco.mj_kinematics(m, self.data)
        R_wb = self.data.body(self.base).xmat.reshape(3, 3).copy()
        m.opt.gravity[:] = R_wb @ np.asarray(robot.gravity, dtype=float)
        self.timestep = float(timestep)

    @staticmethod
    def _addresses(m: Any, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        if m.nv != robot.n:
            raise MujocoPlantError(f"{robot.name}: MuJoCo's model has {m.nv} degrees of freedom, the chain {robot.n} "
                                   f"({', '.join(robot.joint_names)})")
        try:
            joints = [m.joint(name) for name in robot.joint_names]
        except KeyError as exc:
            raise MujocoPlantError(f"{robot.name}: MuJoCo's model lacks joint {exc}") from None
        return np.array([int(j.qposadr[0]) for j in joints]), np.array([int(j.dofadr[0]) for j in joints])

    def tip_pose(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo's pose of the tip link in the base link's frame at q, (4, 4) [m]."""
        d = self.data
        d.qpos[self._qadr] = q
        self._mj.mj_kinematics(self.model, d)

        def pose(name: str) -> np.ndarray:
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = d.body(name).xmat.reshape(3, 3), d.body(name).xpos
            return T

        return np.linalg.solve(pose(self.base), pose(self.tip))

    def accel(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """MuJoCo's joint accelerations (mj_forward) [rad/s^2] under torques tau [N m]."""
        d = self.data
        d.qpos[self._qadr], d.qvel[self._dadr], d.qfrc_applied[self._dadr] = q, qd, tau
        self._mj.mj_forward(self.model, d)
        return d.qacc[self._dadr].copy()

    def step(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One MuJoCo step (RK4) of length h = ``timestep`` [s] with tau held."""
        if abs(h - self.timestep) > 1e-12 * self.timestep:
            raise MujocoPlantError(f"MujocoPlant.step: h = {h} s, but the plant was built for {self.timestep} s")
        d = self.data
        d.qpos[self._qadr], d.qvel[self._dadr], d.qfrc_applied[self._dadr] = q, qd, tau
        d.time = 0.0
        self._mj.mj_step(self.model, d)
        return d.qpos[self._qadr].copy(), d.qvel[self._dadr].copy()

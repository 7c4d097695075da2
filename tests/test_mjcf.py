"""MJCF chains against MuJoCo itself: M (mj_fullM), bias forces (qfrc_bias), J (mj_jac).

The models under tests/data/formats/ were written for these tests. Our side is the derivation's
CasADi functions evaluated directly (no compile); MuJoCo's side is the compiled model with every
joint off the chain at qpos0 and at rest. Armature sits on MuJoCo's M diagonal and damping in its
passive forces: both compared with the chain's joint parameters separately.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import DATA
from generator.errors import DescriptionError

mujoco = pytest.importorskip("mujoco")

from generator.casadi_functions import build_functions  # noqa: E402
from generator.derive import derive  # noqa: E402
from generator.mjcf import chain_from_mjcf  # noqa: E402

FORMATS = DATA / "formats"
TOL = 1e-10
# (file, base, tip): a 3-link arm with diaginertia+quat, a 7-dof arm with fullinertia, slide
# joints and a two-joint body, and a branch (hand, fingers, ball-jointed bob) merged into l3.
CASES = [("arm3.xml", None, None), ("arm7.xml", None, None), ("slider.xml", None, None),
         ("gripper.xml", None, "hand")]


def close(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


class MujocoChain:
    """MuJoCo's M, bias, J of the chain dofs, other joints at qpos0 and at rest."""

    def __init__(self, path, chain):
        self.m = mujoco.MjModel.from_xml_path(str(path))
        self.d = mujoco.MjData(self.m)
        ids = [self.m.joint(name).id for name in chain.joint_names]
        self.qadr = [int(self.m.jnt_qposadr[j]) for j in ids]
        self.dadr = [int(self.m.jnt_dofadr[j]) for j in ids]
        self.tip = self.m.body(chain.tip_link).id
        self.base = self.m.body(chain.base_link).id

    def at(self, q, qd):
        self.d.qpos[:] = self.m.qpos0
        self.d.qvel[:] = 0
        self.d.qpos[self.qadr] = q
        self.d.qvel[self.dadr] = qd
        mujoco.mj_forward(self.m, self.d)
        full = np.zeros((self.m.nv, self.m.nv))
        mujoco.mj_fullM(self.m, self.d, full)
        M = full[np.ix_(self.dadr, self.dadr)]
        jacp, jacr = np.zeros((3, self.m.nv)), np.zeros((3, self.m.nv))
        mujoco.mj_jac(self.m, self.d, jacp, jacr, self.d.xpos[self.tip], self.tip)
        R = self.d.xmat[self.base].reshape(3, 3)        # base axes (world for base = world)
        J = np.vstack([R.T @ jacp, R.T @ jacr])[:, self.dadr]
        return M, self.d.qfrc_bias[self.dadr].copy(), J, self.d.qfrc_passive[self.dadr].copy()


@pytest.fixture(scope="module", params=CASES, ids=[c[0] for c in CASES])
def case(request):
    fname, base, tip = request.param
    chain = chain_from_mjcf(FORMATS / fname, fname.split(".")[0], base, tip)
    return chain, build_functions(derive(chain)), MujocoChain(FORMATS / fname, chain)


def test_matches_mujoco(case):
    chain, f, mj = case
    armature = np.array([j.armature for j in chain.joints])
    viscous = np.array([j.viscous for j in chain.joints])
    rng = np.random.default_rng(2024)
    worst = {"M": 0.0, "bias": 0.0, "J": 0.0, "damping": 0.0}
    for _ in range(20):
        q = rng.uniform(-1.5, 1.5, chain.n)
        qd = rng.uniform(-2, 2, chain.n)
        M_mj, bias_mj, J_mj, passive_mj = mj.at(q, qd)
        M = np.array(f["M"].function(q))
        bias = np.array(f["C"].function(q, qd)) @ qd + np.array(f["G"].function(q)).ravel()
        worst["M"] = max(worst["M"], close(M + np.diag(armature), M_mj))
        worst["bias"] = max(worst["bias"], close(bias, bias_mj))
        worst["J"] = max(worst["J"], close(np.array(f["J"].function(q)), J_mj))
        worst["damping"] = max(worst["damping"], close(-viscous * qd, passive_mj))
    assert max(worst.values()) < TOL, worst


def test_joint_parameters_read():
    chain = chain_from_mjcf(FORMATS / "arm3.xml", "arm3")
    yaw, pitch, elbow = chain.joints
    assert (yaw.armature, yaw.viscous, yaw.coulomb) == (0.1, 0.5, 0.2)
    assert yaw.lower == pytest.approx(-np.radians(170), abs=1e-12)
    assert (pitch.lower, pitch.upper) == (-np.inf, np.inf)
    assert yaw.effort == 80.0            # |gear| * max|forcerange| = 2 * 40
    assert elbow.effort == 6.0           # motor: |gear| * gain * max|ctrlrange| = 3 * 1 * 2
    assert pitch.effort == np.inf
    assert dict(chain.info)["source"].startswith("MJCF arm3.xml")


def test_branch_merged_and_base_body_dropped():
    chain = chain_from_mjcf(FORMATS / "gripper.xml", "gripper", tip="hand")
    assert chain.joint_names == ("a1", "a2", "a3")
    # l3 (1 kg) + hand (0.6) + two fingers (0.1 each) + ball-jointed bob (0.05); pedestal dropped
    assert chain.links[-1].mass == pytest.approx(1.85, abs=1e-15)
    assert [link.mass for link in chain.links[:2]] == [2.0, 1.5]
    assert chain.gravity == (0.0, 0.0, -9.81)


def test_tip_and_base_selection_errors():
    path = FORMATS / "gripper.xml"
    with pytest.raises(DescriptionError, match="several leaf bodies below 'world'.*finger_left"):
        chain_from_mjcf(path, "g")
    with pytest.raises(DescriptionError, match="unknown tip body 'nope'; bodies are: .*hand"):
        chain_from_mjcf(path, "g", tip="nope")
    with pytest.raises(DescriptionError, match="unknown base body"):
        chain_from_mjcf(path, "g", base="nope", tip="hand")
    with pytest.raises(DescriptionError, match="no path from base body 'l3' down to tip body 'l1'"):
        chain_from_mjcf(path, "g", base="l3", tip="l1")
    with pytest.raises(DescriptionError, match="no hinge or slide joint"):
        chain_from_mjcf(path, "g", base="world", tip="pedestal")
    with pytest.raises(DescriptionError, match=r"joint\[bob_ball\]@type: ball joints on the chain"):
        chain_from_mjcf(path, "g", tip="bob")


def test_base_below_the_world():
    """A base body other than the world: gravity in its axes, chain below it only."""
    path = FORMATS / "arm7.xml"
    chain = chain_from_mjcf(path, "arm7", base="b2")
    assert chain.joint_names == ("j3", "j4", "j5", "j6", "j7")
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    R = d.xmat[m.body("b2").id].reshape(3, 3)
    assert np.allclose(R @ np.array(chain.gravity), m.opt.gravity, atol=1e-14)


def test_free_joint_and_bad_files(tmp_path):
    with pytest.raises(DescriptionError, match=r"joint\[root\]@type: free joints on the chain"):
        chain_from_mjcf(FORMATS / "floating.xml", "floating")
    chain = chain_from_mjcf(FORMATS / "floating.xml", "floating", base="torso")
    assert chain.joint_names == ("hip",)
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><joint type='spiral'/></body></worldbody></mujoco>")
    with pytest.raises(DescriptionError, match="bad.xml: MuJoCo cannot compile this MJCF file: .*spiral"):
        chain_from_mjcf(bad, "bad")
    with pytest.raises(DescriptionError, match="no such MJCF file"):
        chain_from_mjcf(tmp_path / "missing.xml", "missing")


def _one_joint(tmp_path, joint: str = "", body: str = 'pos="0 0 0.1"', option: str = "",
               name: str = "j1") -> object:
    path = tmp_path / "one.xml"
    path.write_text(f'<mujoco>{option}<worldbody><body name="l1" {body}><joint name="{name}" '
                    f'type="hinge" axis="0 0 1" {joint}/><inertial pos="0.5 0 0" mass="1" '
                    'diaginertia="0.01 0.1 0.1"/></body></worldbody></mujoco>')
    return path


@pytest.mark.parametrize("kwargs, field, message", [
    ({"joint": 'damping="-5"'}, r"joint\[j1\]@damping", ">= 0"),
    ({"joint": 'armature="1e300"'}, r"joint\[j1\]@armature", "out of range"),
    ({"joint": 'frictionloss="-1"'}, r"joint\[j1\]@frictionloss", ">= 0"),
    ({"joint": 'range="-1e300 1e300" limited="true"'}, r"joint\[j1\]@range", "out of range"),
    ({"option": '<option gravity="0 0 -1e300"/>'}, r"option@gravity", "out of range"),
    ({"body": 'pos="1e300 0 0"'}, r"joint\[0\]: a body's pos", "out of range"),
    ({"name": "a&#10;b"}, r"joint\[0\]@name", "printable"),
    ({"name": "a&#x1b;[31mb"}, r"joint\[0\]@name", "printable"),
    ({"name": "x" * 300}, r"joint\[0\]@name", "at most 128")])
def test_mjcf_values_held_to_the_urdf_bounds(kwargs, field, message, tmp_path):
    """What MuJoCo compiles is checked like a URDF (robots/README.md, Bounds): names printable
    and at most 128 characters, joint parameters finite, in range and >= 0 where they must be."""
    path = _one_joint(tmp_path, **kwargs)
    with pytest.raises(DescriptionError, match=f"one.xml: {field}.*{message}"):
        chain_from_mjcf(path, "one")
    assert chain_from_mjcf(_one_joint(tmp_path), "one").joints[0].name == "j1"


UNNAMED = """<mujoco>
  <worldbody>
    <body name="body2" pos="0 0 0.1">
      <joint name="a" type="hinge" axis="0 0 1"/>
      <geom type="capsule" size="0.02" fromto="0 0 0 0.2 0 0" mass="1"/>
      <body pos="0.2 0 0">
        <joint type="hinge" axis="0 1 0"/>
        <geom type="capsule" size="0.02" fromto="0 0 0 0.2 0 0" mass="1"/>
        <body name="joint1_unnamed" pos="0.2 0 0">
          <joint name="joint1" type="hinge" axis="0 1 0"/>
          <geom type="sphere" size="0.02" mass="0.5"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_unnamed_bodies_and_joints_get_unique_fallback_names(tmp_path):
    """The unnamed body 2 was called body2 like the file's own body2 (id 1), and --tip body2 cut
    the chain at the unnamed one (two joints instead of one); the unnamed joint 1 was called
    joint1 like the file's joint1. Fallback names now avoid every name the file uses, and are
    the same on every read."""
    from generator.mjcf import body_names, compile_model, joint_names
    path = tmp_path / "unnamed.xml"
    path.write_text(UNNAMED)
    model = compile_model(path)
    assert body_names(model) == ["world", "body2", "body2_unnamed", "joint1_unnamed"]
    assert joint_names(model) == ["a", "joint1_unnamed", "joint1"]   # own namespace
    assert joint_names(compile_model(path)) == joint_names(model)          # deterministic
    first = chain_from_mjcf(path, "unnamed", tip="body2")
    assert first.joint_names == ("a",) and first.tip_link == "body2"
    whole = chain_from_mjcf(path, "unnamed")
    assert whole.joint_names == ("a", "joint1_unnamed", "joint1")
    assert whole.link_names == ("body2", "body2_unnamed", "joint1_unnamed")

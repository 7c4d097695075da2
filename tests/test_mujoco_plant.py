"""--plant mujoco: MuJoCo's own model of the URDF against the generated dynamics, and the closed
loop on both plants. Skipped without the optional mujoco package (except the missing-package
message)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from conftest import DATA
from controllers.experiments import run_tracking
from controllers.mujoco_plant import MujocoPlantError
from controllers.simulation import PlantOptions, TorquePlant

try:
    import mujoco  # noqa: F401
    HAVE_MUJOCO = True
except ImportError:
    HAVE_MUJOCO = False
needs_mujoco = pytest.mark.skipif(not HAVE_MUJOCO, reason="the optional mujoco package is not installed")


@needs_mujoco
@pytest.mark.parametrize("robot", ["sawyer", "panda_urdf"])
@pytest.mark.parametrize("payload", [0.0, 0.7])
def test_accelerations_agree_with_generated_dynamics(models, robot, payload):
    """MuJoCo's forward dynamics of the robot's URDF (meshes stripped, joints off the chain fixed,
    fixed links kept: Sawyer's head, Panda's fingers; Panda's URDF damping) equal the generated ones at random states, and MuJoCo's tip pose equals the
    generated fk. The payload's 1e-12 kg m^2 inertia (MuJoCo needs one) is the only difference
    from the built-in point mass (2.6e-9 relative on Sawyer)."""
    from controllers.mujoco_plant import MujocoPlant

    r = models(robot)
    mj, builtin = MujocoPlant(r, 1e-3, payload=payload), TorquePlant(r, payload=payload)
    assert mj.origin.endswith(".urdf")
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd, tau = rng.uniform(-0.5, 0.5, r.n), rng.uniform(-1, 1, r.n), rng.uniform(-10, 10, r.n)
        a_mj, a_gen = mj.accel(q, qd, tau), builtin.accel(q, qd, tau)
        np.testing.assert_allclose(a_mj, a_gen, rtol=0, atol=1e-8 * np.max(np.abs(a_gen)))
        np.testing.assert_allclose(mj.tip_pose(q), r.fk(q), atol=1e-12)


@needs_mujoco
def test_model_error_and_friction_reach_mujoco(models):
    """--model-error scales MuJoCo's masses and inertias like the built-in plant's dynamics, and
    extra viscous friction becomes MuJoCo's joint damping."""
    from controllers.mujoco_plant import MujocoPlant

    r = models("sawyer")
    mj, builtin = MujocoPlant(r, 1e-3, scale=1.15, extra_viscous=0.3), TorquePlant(r, scale=1.15, extra_viscous=0.3)
    q, qd, tau = np.linspace(-0.5, 0.7, 7), np.linspace(0.4, -0.3, 7), np.linspace(3.0, -2.0, 7)
    np.testing.assert_allclose(mj.accel(q, qd, tau), builtin.accel(q, qd, tau), rtol=1e-9, atol=1e-9)


@needs_mujoco
@pytest.mark.parametrize("payload", [0.0, 1.0])
def test_closed_loop_agrees_with_builtin_plant(models, payload):
    """computed_torque on Sawyer's circle (sped up to 2 s, plus 1 s hold, 1 kHz) on both plants:
    the same joint trajectories and tip errors (the 1 kg payload case has a 6 mm error)."""
    r = models("sawyer")
    runs = {p: run_tracking(r, "computed_torque", "circle", PlantOptions(payload=payload, plant=p), time_scale=0.2)
            for p in ("builtin", "mujoco")}
    a, b = runs["builtin"].result, runs["mujoco"].result
    np.testing.assert_allclose(b.q, a.q, atol=1e-9)
    err = {p: np.linalg.norm(x.result.pose[:, :3, 3] - x.result.pose_desired[:, :3, 3], axis=1) for p, x in runs.items()}
    np.testing.assert_allclose(err["mujoco"], err["builtin"], rtol=0, atol=1e-8)
    if payload:
        assert err["builtin"].max() > 1e-3    # a real error to agree on
    assert runs["mujoco"].summary()["plant"]["plant"] == "mujoco"
    assert "MuJoCo plant" in runs["mujoco"].title()


@needs_mujoco
def test_velocity_controller_on_mujoco(models):
    """The inner velocity loop drives MuJoCo too (payload felt, then removed by the feedback)."""
    r = models("panda_urdf")
    opts = {p: PlantOptions(rate=200.0, payload=0.3, plant=p) for p in ("builtin", "mujoco")}
    runs = {p: run_tracking(r, "joint_velocity_pd", "quintic", o) for p, o in opts.items()}
    np.testing.assert_allclose(runs["mujoco"].result.q, runs["builtin"].result.q, atol=1e-7)


@needs_mujoco
def test_cli_plant_mujoco(tmp_path):
    import cli

    out = tmp_path / "t"
    assert cli.main(["track", str(DATA / "odd_chain.yaml"), "--controller", "computed_torque", "--trajectory", "quintic",
                     "--rate", "200",
                     "--plant", "mujoco", "--out", str(out)]) == 0
    assert json.loads((out / "metrics.json").read_text())["plant"]["plant"] == "mujoco"


def test_missing_mujoco_is_a_clear_error(models, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)   # import mujoco now raises ImportError
    with pytest.raises(MujocoPlantError, match=r"pip install robot-dyngen\[mujoco\]"):
        run_tracking(models("planar2"), "computed_torque", "quintic", PlantOptions(rate=100.0, plant="mujoco"))


def test_unknown_plant():
    from controllers.simulation import SimulationError

    with pytest.raises(SimulationError, match="plant: expected one of builtin, mujoco"):
        PlantOptions(plant="bullet")


@needs_mujoco
def test_armature_and_damping_reach_mujoco(models):
    """tests/data/odd_chain.yaml: a URDF with prismatic, continuous and fixed joints, damping and
    Coulomb friction in its <dynamics>, and armature from the YAML. With MuJoCo's frictionloss (a constraint force, not the sign law)
    removed and the Coulomb torque added to tau on the built-in side, the two agree: armature
    and damping reach MuJoCo."""
    from controllers.mujoco_plant import MujocoPlant

    r = models(DATA / "odd_chain.yaml")
    assert np.any(r.armature)
    mj, builtin = MujocoPlant(r, 1e-3), TorquePlant(r)
    mj.model.dof_frictionloss[:] = 0.0
    rng = np.random.default_rng(2)
    for _ in range(3):
        q, qd, tau = rng.uniform(-0.5, 0.5, r.n), rng.uniform(-1, 1, r.n), rng.uniform(-20, 20, r.n)
        expected = builtin.accel(q, qd, tau + r.coulomb * np.sign(qd))
        np.testing.assert_allclose(mj.accel(q, qd, tau), expected, rtol=0, atol=1e-8 * np.max(np.abs(expected)))


ONE_LINK = """<robot name="flat_link">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
</robot>
"""


@needs_mujoco
def test_unphysical_inertia_is_a_clear_error(models, tmp_path):
    """A link inertia that breaks the triangle inequality (izz > ixx + iyy; PUMA 560's published
    ones do too), which MuJoCo refuses (balancing it would change the physics): the error says so."""
    import generator
    from controllers.mujoco_plant import MujocoPlant

    path = tmp_path / "flat_link.urdf"
    path.write_text(ONE_LINK)
    with pytest.raises(MujocoPlantError, match=r"(?s)flat_link: .*triangle inequality"):
        MujocoPlant(generator.load(path, inertia_check="semidefinite", out=tmp_path / "build"), 1e-3)


@needs_mujoco
def test_dh_robot_is_refused_with_the_export_command(models):
    from controllers.mujoco_plant import MujocoPlant

    with pytest.raises(MujocoPlantError, match=r"not a URDF description \(dh-standard\).*cli.py export"):
        MujocoPlant(models("planar2"), 1e-3)

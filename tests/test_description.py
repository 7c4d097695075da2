"""Description details that reach the model: friction, armature, limits, merged masses."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

import generator

ROOT = Path(__file__).resolve().parent.parent


def _urdf_joint_attrs(urdf: Path, names: list[str], tag: str, attr: str) -> list[float]:
    root = ET.parse(urdf).getroot()   # our own test file from the repository
    out = []
    for name in names:
        el = root.find(f"joint[@name='{name}']/{tag}")
        out.append(float(el.get(attr, 0.0)) if el is not None else 0.0)
    return out


@pytest.mark.parametrize("robot", ["baxter_left", "panda_urdf", "sawyer"])
def test_urdf_friction_and_limits_reach_the_model(robot, models):
    model = models(robot)
    spec = yaml.safe_load((ROOT / "robots" / f"{robot}.yaml").read_text())
    urdf = ROOT / "robots" / spec["urdf"]
    names = list(model.joint_names)
    np.testing.assert_array_equal(model.viscous, _urdf_joint_attrs(urdf, names, "dynamics", "damping"))
    np.testing.assert_array_equal(model.coulomb, _urdf_joint_attrs(urdf, names, "dynamics", "friction"))
    np.testing.assert_array_equal(model.lower, _urdf_joint_attrs(urdf, names, "limit", "lower"))
    np.testing.assert_array_equal(model.upper, _urdf_joint_attrs(urdf, names, "limit", "upper"))
    np.testing.assert_array_equal(model.effort_limit, _urdf_joint_attrs(urdf, names, "limit", "effort"))
    np.testing.assert_array_equal(model.armature, np.zeros(model.n))


def test_dh_armature_friction_and_limits_reach_the_model(models):
    model = models("puma560")
    rows = yaml.safe_load((ROOT / "robots" / "puma560.yaml").read_text())["joints"]
    np.testing.assert_array_equal(model.armature, [r.get("armature", 0.0) for r in rows])
    np.testing.assert_array_equal(model.viscous, [r.get("friction", {}).get("viscous", 0.0) for r in rows])
    np.testing.assert_array_equal(model.coulomb, [r.get("friction", {}).get("coulomb", 0.0) for r in rows])
    np.testing.assert_array_equal(model.lower, [r["limits"]["lower"] for r in rows])
    # and they enter the inverse dynamics: tau - rigid-body terms = armature qdd + friction
    rng = np.random.default_rng(2)
    q, qd, qdd = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    extra = model.inverse_dynamics(q, qd, qdd) - (model.M(q) @ qdd + model.C(q, qd) @ qd + model.G(q))
    np.testing.assert_allclose(extra, model.armature * qdd + model.viscous * qd + model.coulomb * np.sign(qd),
                               rtol=0, atol=1e-12)


def test_yaml_extras_override_urdf_friction(tmp_path: Path):
    (tmp_path / "arm.yaml").write_text(
        "urdf: {}\nbase: base\ntip: left_gripper\njoints:\n  left_s0: {{armature: 0.25, friction: {{viscous: 0.0}}}}\n"
        .format(ROOT / "robots" / "baxter" / "baxter.urdf"))
    chain = generator.read(tmp_path / "arm.yaml")
    assert chain.joints[0].armature == 0.25 and chain.joints[0].viscous == 0.0
    assert chain.joints[1].viscous == 0.7


def test_merged_masses_of_hanging_links():
    """Baxter's left arm: every link below left_s0 except the chain's own ends up in some link."""
    chain = generator.read("baxter_left")
    root = ET.parse(ROOT / "robots" / "baxter" / "baxter.urdf").getroot()
    children: dict[str, list[str]] = {}
    for j in root.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j.find("child").get("link"))
    mass = {l.get("name"): float(l.find("inertial/mass").get("value")) if l.find("inertial") is not None else 0.0
            for l in root.findall("link")}
    below, stack = 0.0, ["left_upper_shoulder"]      # child link of left_s0
    while stack:
        link = stack.pop()
        below += mass[link]
        stack.extend(children.get(link, []))
    assert sum(link.mass for link in chain.links) == pytest.approx(below, rel=1e-12)

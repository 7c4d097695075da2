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


# --- Issue 10: arithmetic in YAML numbers ------------------------------------------------------

import math
import warnings

import cli
from generator.errors import DescriptionError

ROW = "{{a: {a}, alpha: {alpha}, d: {d}, inertial: {{mass: 1.0, com: [0.1, 0, 0], inertia: {{ixx: 0.01, iyy: 0.01, izz: 0.01}}}}}}"


def _dh(tmp_path: Path, a="0.5", alpha="0.0", d="0.0", head="convention: standard") -> Path:
    path = tmp_path / "arm.yaml"
    path.write_text(f"{head}\njoints:\n  - " + ROW.format(a=a, alpha=alpha, d=d) + "\n")
    return path


@pytest.mark.parametrize("text, value", [
    ("-pi/2", -math.pi / 2), ("0.5*0.3", 0.5 * 0.3), ("(pi/4)", math.pi / 4), ("1e-3", 1e-3),
    ("pi", math.pi), ("-(pi - 1) * 2 + 3/4", -(math.pi - 1) * 2 + 3 / 4), ("--1", 1.0),
    ("2*-pi", -2 * math.pi), (".5e1", 5.0), ("  pi / 2  ", math.pi / 2)])
def test_dh_numbers_accept_safe_arithmetic(text, value, tmp_path: Path):
    chain = generator.read(_dh(tmp_path, alpha=f"'{text}'" if text.strip().startswith(("-", ".")) else text))
    got = [s.value for s in chain.joints[0].post if s.kind == "rx"]
    assert got == ([value] if value != 0 else [])


def test_arithmetic_reaches_every_yaml_number(tmp_path: Path):
    path = tmp_path / "arm.yaml"
    path.write_text("convention: standard\ngravity: [0, 0, -9.81*1]\nbase: {rpy: [0, 0, pi/2]}\n"
                    "joints:\n  - {a: 1/2, d: 0.1+0.2, limits: {lower: -pi, upper: pi}, "
                    "inertial: {mass: 2*1.5, com: [1/10, 0, 0], inertia: {ixx: 1e-2, iyy: 1/100, izz: 0.01}}}\n")
    chain = generator.read(path)
    assert chain.gravity == (0.0, 0.0, -9.81) and chain.links[0].mass == 3.0
    assert chain.joints[0].lower == -math.pi and chain.links[0].com[0] == 0.1
    assert chain.joints[0].origin[0].value == math.pi / 2


@pytest.mark.parametrize("text, value", [("010", 10.0), ("0.50", 0.5), ("+2", 2.0), ("0x10", 16.0),
                                         ("0o17", 15.0), ("1E-1", 0.1)])
def test_yaml_numbers_are_yaml_1_2(text, value, tmp_path: Path):
    """PyYAML reads YAML 1.1, where 010 is octal 8 and 1:30 is sexagesimal 90: the description
    loader reads numbers by YAML 1.2's core schema instead."""
    chain = generator.read(_dh(tmp_path, a=text))
    assert [s.value for s in chain.joints[0].post if s.kind == "tx"] == [value]


@pytest.mark.parametrize("text", ["1:30", "1_000", "0b11", "190:20:30.15", "1_0.5"])
def test_yaml_1_1_only_numbers_are_refused_naming_the_field(text, tmp_path: Path):
    with pytest.raises(DescriptionError) as info:
        generator.read(_dh(tmp_path, a=text))
    assert info.value.field == "joints[0].a" and repr(text) in str(info.value)


@pytest.mark.parametrize("text, reason", [
    ("__import__('os')", "unknown name"), ("e", "unknown name"), ("pi.real", "unexpected character"),
    ("abs(1)", "unknown name"), ("pi()", "unexpected"), ("2**3", "powers"), ("1e9999", "exponent"),
    ("1/0", "division by zero"), ("1/(pi-pi)", "division by zero"), ("1" + "+1" * 150, "at most 200"),
    ("(" * 30 + "1" + ")" * 30, "nested deeper"), ("1 +", "end of the expression"), ("(1", "expected ')'"),
    ("1 2", "unexpected '2'"), ("1e300*1e300", "not finite"), ("", "expected a number"),
    ("'x'", "unexpected character"), ("1;2", "unexpected character")])
def test_bad_arithmetic_is_refused_naming_the_field(text, reason, tmp_path: Path):
    path = _dh(tmp_path, alpha=repr(text) if text else "''")
    with pytest.raises(DescriptionError) as info:
        generator.read(path)
    assert info.value.field == "joints[0].alpha" and "arm.yaml" in str(info.value)
    assert reason in str(info.value), str(info.value)


def test_arithmetic_result_is_still_bounded(tmp_path: Path):
    with pytest.raises(DescriptionError, match="out of range") as info:
        generator.read(_dh(tmp_path, a="1e3*10"))
    assert info.value.field == "joints[0].a"


# --- Issue 8: inertia tensors of real URDFs ------------------------------------------------------

BASE_URDF = """<?xml version="1.0"?>
<robot name="t">
<link name="b"/>
<link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia {i1}/></inertial></link>
<link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="{m2}"/><inertia {i2}/></inertial></link>
<joint name="j1" type="revolute"><parent link="b"/><child link="l1"/><axis xyz="0 0 1"/>
  <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/>
  <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""
GOOD_I = 'ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"'
ROD_I = 'ixx="0" iyy="0.0133" izz="0.0133" ixy="0" ixz="0" iyz="0"'          # thin rod along x
RANK1_I = 'ixx="0" iyy="0" izz="1e-9" ixy="0" ixz="0" iyz="0"'               # a tiny link
TRIANGLE_I = 'ixx="0.01" iyy="0.01" izz="0.03" ixy="0" ixz="0" iyz="0"'
NEGATIVE_I = 'ixx="-0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"'


def _urdf(tmp_path: Path, i2: str, m2: str = "1", name: str = "arm.urdf") -> Path:
    path = tmp_path / name
    path.write_text(BASE_URDF.format(i1=GOOD_I, i2=i2, m2=m2))
    return path


@pytest.mark.parametrize("tensor, mass", [(ROD_I, "1"), (RANK1_I, "0.01")])
def test_semidefinite_tensors_of_real_urdfs_are_accepted_with_a_warning(tensor, mass, tmp_path: Path):
    with pytest.warns(UserWarning, match="singular"):
        chain = generator.read(_urdf(tmp_path, tensor, mass))
    assert chain.n == 2


def test_triangle_violation_names_the_option_of_the_file_at_hand(tmp_path: Path):
    path = _urdf(tmp_path, TRIANGLE_I)
    with pytest.raises(DescriptionError, match="triangle") as info:
        generator.read(path)
    assert "--inertia-check" in str(info.value) and "inertia_check=" in str(info.value)
    assert "at the top" not in str(info.value) and info.value.field == "link[l2]/inertial/inertia"
    wrapper = tmp_path / "wrap.yaml"
    wrapper.write_text("urdf: arm.urdf\n")
    with pytest.raises(DescriptionError, match="inertia_check: semidefinite' at the top level of wrap.yaml"):
        generator.read(wrapper)


def test_inertia_check_override_for_a_urdf(tmp_path: Path, capsys):
    path = _urdf(tmp_path, TRIANGLE_I)
    assert generator.read(path, inertia_check="semidefinite").n == 2
    with pytest.raises(DescriptionError, match="triangle"):
        generator.read(path, inertia_check="strict")
    with pytest.raises(DescriptionError, match="valid: strict, semidefinite"):
        generator.read(path, inertia_check="loose")
    # the explicit argument wins over the YAML key, both ways
    wrapper = tmp_path / "wrap.yaml"
    wrapper.write_text("urdf: arm.urdf\ninertia_check: semidefinite\n")
    assert generator.read(wrapper).n == 2
    with pytest.raises(DescriptionError, match="triangle"):
        generator.read(wrapper, inertia_check="strict")
    # the CLI option (and a negative moment stays refused in both modes)
    assert cli.main(["latex", str(path), "--inertia-check", "strict", "--out", str(tmp_path / "g")]) == 2
    assert "--inertia-check" in capsys.readouterr().err
    with pytest.raises(DescriptionError, match="not positive semidefinite"):
        generator.read(_urdf(tmp_path, NEGATIVE_I, name="neg.urdf"), inertia_check="semidefinite")


def test_inertia_check_reaches_generate_and_load(tmp_path: Path):
    path = _urdf(tmp_path, TRIANGLE_I)
    out = tmp_path / "gen"
    with pytest.raises(DescriptionError):
        generator.generate(path, out=out, verbose=False)
    model = generator.load(path, out=out, verbose=False, inertia_check="semidefinite")
    assert model.n == 2
    assert cli.main(["check", str(path), "--out", str(out), "--samples", "2",
                     "--inertia-check", "semidefinite"]) == 0


# --- Issue 9: the description stage's own M and G ------------------------------------------------

@pytest.mark.parametrize("robot", ["puma560", "baxter_left", "panda_urdf"])
def test_validator_mass_matrix_and_gravity_match_the_reference(robot):
    """validate.py's Jacobian M and G against the check's energy-differencing reference."""
    from generator.finite_diff import jacobian
    from generator.reference import ReferenceModel
    from generator.validate import mass_matrix_and_gravity
    chain = generator.read(robot)
    ref = ReferenceModel(chain)
    rng = np.random.default_rng(7)
    armature = np.diag([j.armature for j in chain.joints])
    for _ in range(3):
        q = rng.uniform(-np.pi, np.pi, chain.n)
        M, G = mass_matrix_and_gravity(chain, q)
        np.testing.assert_allclose(M, ref.mass_matrix_from_energy(q) + armature, rtol=0, atol=1e-9)
        np.testing.assert_allclose(G, jacobian(ref.potential_energy, q), rtol=0, atol=1e-9)


@pytest.mark.parametrize("argv, message", [
    (["check", "planar2", "--samples", "99999999999999999999"], "--samples: must be a whole number >= 1 and <= 100,000"),
    (["excite", "planar2", "--samples", "100000000000000"], "--samples: must be a whole number >= 1 and <= 10,000,000"),
    (["excite", "planar2", "--harmonics", "100000000"], "--harmonics: must be a whole number >= 1 and <= 1,000"),
    (["check", "planar2", "--samples", "x"], "--samples: expected a whole number"),
    (["excite", "planar2", "--iterations", "1000000000"], "--iterations: must be a whole number >= 0 and <= 100,000"),
    (["check", "planar2", "--seed", "x"], "--seed: expected a whole number"),
    (["mpc", "planar2", "--dt", "nan"], "--dt: must be > 0 and <= 1"),
    (["trajopt", "planar2", "--intervals", "0"], "--intervals: must be a whole number >= 1 and <= 1,000"),
    (["trajopt", "planar2", "--intervals", "1000000"], "--intervals: must be a whole number >= 1 and <= 1,000"),
    (["trajopt", "planar2", "--duration", "1e9"], "--duration: must be > 0 and <= 1000"),
    (["mpc", "planar2", "--horizon", "1000000"], "--horizon: must be a whole number >= 1 and <= 1,000"),
    (["mpc", "planar2", "--steps", "1000000"], "--steps: must be a whole number >= 1 and <= 100,000"),
    (["mpc", "planar2", "--dt", "10"], "--dt: must be > 0 and <= 1"),
    (["mpc", "planar2", "--tol", "5"], "--tol: must be > 0 and <= 1")])
def test_cli_counts_are_bounded(argv, message, capsys):
    """Counts that size a run (random states, samples, harmonics) have an upper bound: 10^20
    states ran without end and 10^14 samples asked for hundreds of TiB."""
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2 and message in capsys.readouterr().err

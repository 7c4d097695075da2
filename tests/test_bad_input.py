"""Bad input gets a clear error naming the file and the field, and nothing is written."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

import cli
import generator
from generator.errors import DescriptionError, UnknownRobotError

GOOD_ROW = "{a: 0.5, alpha: 0.0, d: 0.0, inertial: {mass: 1.0, com: [0.1, 0, 0], inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}}}"


def dh(*rows: str, head: str = "convention: standard") -> str:
    return head + "\njoints:\n" + "".join(f"  - {r}\n" for r in rows)


URDF_HEAD = '<?xml version="1.0"?>\n<robot name="t">\n'
LINK = '<link name="{0}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>\n'
JOINT = ('<joint name="{0}" type="{3}"><parent link="{1}"/><child link="{2}"/>'
         '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n')


def urdf(links: list[str], joints: list[tuple[str, str, str, str]]) -> str:
    return (URDF_HEAD + "".join(LINK.format(n) for n in links)
            + "".join(JOINT.format(*j) for j in joints) + "</robot>\n")


CHAIN = urdf(["b", "l1", "l2"], [("j1", "b", "l1", "revolute"), ("j2", "l1", "l2", "revolute")])

CASES = {
    "malformed_yaml": ("arm.yaml", "convention: standard\njoints: [ {a: 1, alpha: [\n",
                       None, "not valid YAML"),
    "not_a_mapping": ("arm.yaml", "- 1\n- 2\n", None, "mapping at the top level"),
    "unknown_convention": ("arm.yaml", dh(GOOD_ROW, head="convention: denavit"), "convention",
                           "valid: standard, modified"),
    "missing_convention": ("arm.yaml", "joints: []\n", "convention", "missing"),
    "no_joints": ("arm.yaml", "convention: standard\njoints: []\n", "joints", "non-empty list"),
    "missing_mass": ("arm.yaml", dh("{a: 0.5, inertial: {com: [0, 0, 0]}}"), "joints[0].inertial.mass",
                     "missing"),
    "negative_mass": ("arm.yaml", dh(GOOD_ROW, "{a: 0.5, inertial: {mass: -2.0}}"),
                      "joints[1].inertial.mass", ">= 0"),
    "not_positive_definite": ("arm.yaml", dh("{a: 0.5, inertial: {mass: 1.0, inertia: {ixx: -0.1, iyy: 0.2, izz: 0.2}}}"),
                              "joints[0].inertial.inertia", "not positive definite"),
    "triangle_inequality": ("arm.yaml", dh("{a: 0.5, inertial: {mass: 1.0, inertia: {ixx: 0.1, iyy: 0.1, izz: 0.3}}}"),
                            "joints[0].inertial.inertia", "triangle inequality"),
    "wrong_length_com": ("arm.yaml", dh("{a: 0.5, inertial: {mass: 1.0, com: [0.1, 0.2]}}"),
                         "joints[0].inertial.com", "3 numbers"),
    "wrong_length_gravity": ("arm.yaml", dh(GOOD_ROW, head="convention: standard\ngravity: [0, -9.81]"),
                             "gravity", "3 numbers"),
    "wrong_length_base_xyz": ("arm.yaml", dh(GOOD_ROW, head="convention: standard\nbase: {xyz: [0, 0, 0, 1]}"),
                              "base.xyz", "3 numbers"),
    "typo_key": ("arm.yaml", dh("{a: 0.5, alpah: 1.0}"), "joints[0].alpah", "valid keys"),
    "not_a_number": ("arm.yaml", dh("{a: yes}"), "joints[0].a", "expected a number"),
    "nan": ("arm.yaml", dh("{a: .nan}"), "joints[0].a", "finite"),
    "unknown_joint_type": ("arm.yaml", dh("{type: helical, a: 0.5}"), "joints[0].type",
                           "valid: revolute, prismatic"),
    "theta_on_revolute": ("arm.yaml", dh("{theta: 0.3, a: 0.5}"), "joints[0].theta", "offset"),
    "limits_reversed": ("arm.yaml", dh("{a: 0.5, limits: {lower: 1.0, upper: -1.0}}"), "joints[0].limits",
                        "lower"),
    "bad_name_digit": ("3arm.yaml", dh(GOOD_ROW), "name", "not a valid identifier"),
    "bad_name_dash": ("my-arm.yaml", dh(GOOD_ROW), "name", "not a valid identifier"),
    "bad_name_c_keyword": ("arm.yaml", "name: double\n" + dh(GOOD_ROW), "name", "reserved word"),
    "bad_name_python_keyword": ("lambda.yaml", dh(GOOD_ROW), "name", "reserved word"),
    "unknown_tip": ("arm.yaml", "urdf: arm.urdf\ntip: nope\n", "tip", "unknown tip link 'nope'"),
    "unknown_base": ("arm.yaml", "urdf: arm.urdf\nbase: nope\n", "base", "unknown base link 'nope'"),
    "no_path": ("arm.yaml", "urdf: arm.urdf\nbase: l2\ntip: l1\n", "tip", "no path"),
    "urdf_missing": ("arm.yaml", "urdf: missing.urdf\n", "urdf", "not found"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_description(case, tmp_path: Path):
    filename, text, field, message = CASES[case]
    path = tmp_path / filename
    path.write_text(text)
    (tmp_path / "arm.urdf").write_text(CHAIN)
    out = tmp_path / "generated"
    with pytest.raises(DescriptionError) as info:
        generator.generate(path, out=out, verbose=False)
    err = info.value
    assert str(path.name) in str(err), str(err)
    if field:
        assert err.field == field, str(err)
    assert message in str(err), str(err)
    assert not out.exists() or not any(out.iterdir())


URDF_CASES = {
    "two_parents": (urdf(["b", "l1", "l2"], [("j1", "b", "l1", "revolute"), ("j2", "l1", "l2", "revolute"),
                                              ("j3", "b", "l2", "revolute")]), "joint[j3]/child", "must be a tree"),
    "cycle": (urdf(["b", "l1", "l2"], [("j1", "l2", "l1", "revolute"), ("j2", "l1", "l2", "revolute"),
                                       ("j0", "l2", "b", "fixed")]), "joint", "cycle"),
    "undefined_link": (urdf(["b", "l1"], [("j1", "b", "l9", "revolute")]), "joint[j1]/child", "not defined"),
    "several_leaves": (urdf(["b", "l1", "l2", "l3"], [("j1", "b", "l1", "revolute"), ("j2", "l1", "l2", "revolute"),
                                                      ("j3", "l1", "l3", "revolute")]), "tip", "l2, l3"),
    "floating_on_chain": (urdf(["b", "l1"], [("j1", "b", "l1", "floating")]), "joint[j1]@type", "not supported"),
    "planar_on_chain": (urdf(["b", "l1"], [("j1", "b", "l1", "planar")]), "joint[j1]@type", "not supported"),
    "unknown_type": (urdf(["b", "l1"], [("j1", "b", "l1", "spherical")]), "joint[j1]@type", "unknown joint type"),
    "only_fixed": (urdf(["b", "l1"], [("j1", "b", "l1", "fixed")]), "tip", "no revolute"),
    "not_xml": ("<robot><link name='a'>", None, "not well-formed XML"),
    "billion_laughs": ('<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
                       ' <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">\n'
                       ' <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">\n]>\n'
                       '<robot name="&lol3;"><link name="a"/></robot>\n', None, "refused unsafe XML"),
    "external_entity": ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
                        '<robot name="r"><link name="&x;"/></robot>\n', None, "refused unsafe XML"),
    "bad_number": (CHAIN.replace('<mass value="1"/>', '<mass value="heavy"/>', 1), "link[b]/inertial/mass@value",
                   "expected 1 numbers"),
    "negative_urdf_mass": (CHAIN.replace('<mass value="1"/>', '<mass value="-1"/>', 1),
                           "link[b]/inertial/mass@value", ">= 0"),
}


@pytest.mark.parametrize("case", list(URDF_CASES))
def test_bad_urdf(case, tmp_path: Path):
    text, field, message = URDF_CASES[case]
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    out = tmp_path / "generated"
    with pytest.raises(DescriptionError) as info:
        generator.generate(path, out=out, verbose=False)
    assert "arm.urdf" in str(info.value)
    if field:
        assert info.value.field == field, str(info.value)
    assert message in str(info.value), str(info.value)
    assert not out.exists() or not any(out.iterdir())


def test_mimic_joint_on_chain(tmp_path: Path):
    text = CHAIN.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><mimic joint="j1"/>', 2).replace(
        '<mimic joint="j1"/>', '', 1)
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    with pytest.raises(DescriptionError, match="mimic"):
        generator.read(path)


def test_unknown_robot_lists_the_available_ones():
    with pytest.raises(UnknownRobotError) as info:
        generator.read("no_such_robot")
    assert "planar2" in str(info.value) and "panda" in str(info.value)


def test_cli_reports_errors_without_traceback(tmp_path: Path, capsys):
    path = tmp_path / "arm.yaml"
    path.write_text(dh("{a: 0.5, inertial: {mass: -1.0}}"))
    status = cli.main(["generate", str(path), "--out", str(tmp_path / "gen")])
    captured = capsys.readouterr()
    assert status == 2
    assert "error:" in captured.err and "arm.yaml" in captured.err and "joints[0].inertial.mass" in captured.err
    assert "Traceback" not in captured.err
    assert not (tmp_path / "gen").exists() or not any((tmp_path / "gen").iterdir())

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
    "negative_moment": ("arm.yaml", dh("{a: 0.5, inertial: {mass: 1.0, inertia: {ixx: -0.1, iyy: 0.2, izz: 0.2}}}"),
                        "joints[0].inertial.inertia", "not positive semidefinite"),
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
                   "expected 1 number"),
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


MORE_CASES = {
    "duplicate_key": ("arm.yaml", "convention: standard\nconvention: modified\njoints:\n  - " + GOOD_ROW + "\n",
                      None, "duplicate key 'convention'"),
    "duplicate_key_in_row": ("arm.yaml", dh("{a: 0.5, a: 0.7}"), None, "duplicate key 'a'"),
    "alias_bomb": ("arm.yaml", "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
                   "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nsource: [*c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
                   + dh(GOOD_ROW), None, "aliases"),
    "huge_integer": ("arm.yaml", dh("{a: " + "9" * 400 + "}"), "joints[0].a", "finite"),
    "base_not_a_string": ("arm.yaml", "urdf: arm.urdf\nbase: [b]\n", "base", "link name"),
    "tip_not_a_string": ("arm.yaml", "urdf: arm.urdf\ntip: {a: 1}\n", "tip", "link name"),
    "empty_tip": ("arm.yaml", "urdf: arm.urdf\ntip: ''\n", "tip", "link name"),
    "lower_is_inf": ("arm.yaml", dh("{a: 0.5, limits: {lower: .inf, upper: .inf}, inertial: {mass: 1.0, com: [0.1, 0, 0]}}"),
                     "joints[0].limits", "do not bound"),
    "massless_end": ("arm.yaml", dh(GOOD_ROW, "{a: 0.3}"), "joints[1] (q2)", "singular"),
    "name_too_long": ("a" * 70 + ".yaml", dh(GOOD_ROW), "name", "at most 64"),
    "joint_name_not_text": ("arm.yaml", dh("{name: [1, 2], a: 0.5, inertial: {mass: 1.0, com: [0.1, 0, 0]}}"),
                            "joints[0].name", "joint name"),
    "extras_on_fixed_joint": ("arm.yaml", "urdf: arm_fixed.urdf\njoints: {jf: {armature: 0.1}}\n", "joints.jf",
                              "moving joints of the chain"),
    "source_not_text": ("arm.yaml", "source: [a, b]\n" + dh(GOOD_ROW), "source", "string"),
}


@pytest.mark.parametrize("case", list(MORE_CASES))
def test_more_bad_descriptions(case, tmp_path: Path):
    filename, text, field, message = MORE_CASES[case]
    path = tmp_path / filename
    path.write_text(text)
    (tmp_path / "arm.urdf").write_text(CHAIN)
    (tmp_path / "arm_fixed.urdf").write_text(
        urdf(["b", "l1", "l2"], [("j1", "b", "l1", "revolute"), ("jf", "l1", "l2", "fixed")]))
    out = tmp_path / "generated"
    with pytest.raises(DescriptionError) as info:
        generator.generate(path, out=out, verbose=False)
    assert path.name in str(info.value), str(info.value)
    if field:
        assert info.value.field == field, str(info.value)
    assert message in str(info.value), str(info.value)
    assert not out.exists() or not any(out.iterdir())


def test_negative_urdf_velocity_limit(tmp_path: Path):
    path = tmp_path / "arm.urdf"
    path.write_text(CHAIN.replace('velocity="1"', 'velocity="-1"', 1))
    with pytest.raises(DescriptionError, match="must be >= 0") as info:
        generator.read(path)
    assert info.value.field == "joint[j1]/limit@velocity"


def test_scientific_notation_is_a_number(tmp_path: Path):
    path = tmp_path / "arm.yaml"
    path.write_text(dh("{a: 5e-1, inertial: {mass: 1e0, com: [1.0e-1, 0, 0], inertia: {ixx: 1e-2, iyy: 1E-2, izz: 1e-2}}}"))
    chain = generator.read(path)
    assert chain.links[0].mass == 1.0 and chain.links[0].inertia[0] == 0.01
    assert chain.joints[0].post[0].value == 0.5


def test_rounded_lamina_inertia_is_accepted(tmp_path: Path):
    """A thin disc written to 4 digits violates I1 + I2 >= I3 by rounding only (0.06 %)."""
    path = tmp_path / "arm.yaml"
    path.write_text(dh("{a: 0.5, inertial: {mass: 1.0, com: [0.1, 0, 0], inertia: {ixx: 0.000833, iyy: 0.000833, izz: 0.001667}}}"))
    assert generator.read(path).links[0].inertia[5] == 0.001667


def test_urdf_yaml_can_relax_the_inertia_check(tmp_path: Path):
    bad = CHAIN.replace('ixx="0.01" iyy="0.01" izz="0.01"', 'ixx="0.01" iyy="0.01" izz="0.03"')
    (tmp_path / "arm.urdf").write_text(bad)
    with pytest.raises(DescriptionError, match="triangle"):
        generator.read(tmp_path / "arm.urdf")
    path = tmp_path / "arm.yaml"
    path.write_text("urdf: arm.urdf\ninertia_check: semidefinite\n")
    assert generator.read(path).n == 2


def test_bad_inertia_on_a_link_fixed_to_the_base_is_ignored(tmp_path: Path):
    text = urdf(["w", "b", "l1"], [("jw", "w", "b", "fixed"), ("j1", "b", "l1", "revolute")])
    text = text.replace('<link name="w"><inertial><mass value="1"/><inertia ixx="0.01"',
                        '<link name="w"><inertial><mass value="1"/><inertia ixx="-5"')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    assert generator.read(path).n == 1


# --- Issue 8 / 10: hostile names, overflowing numbers, arithmetic, limits --------------------

def _write(tmp_path: Path, filename: str, text: str) -> Path:
    path = tmp_path / filename
    path.write_text(text)
    return path


@pytest.mark.parametrize("filename", ['arm.x"""\ngetattr(__import__(\'os\'),\'system\')(\'echo X > PWNED\')\n"""',
                                      "arm2.x\\N", "arm\nx.yaml"])
def test_hostile_file_names_are_refused(filename, tmp_path: Path):
    path = _write(tmp_path, filename, dh(GOOD_ROW))
    with pytest.raises(UnknownRobotError, match="description file must end in|printable"):
        generator.read(path)


@pytest.mark.parametrize("stem", ['arm"x', "arm\\N", "my-arm"])
def test_invalid_stem_without_name_says_how_to_fix_it(stem, tmp_path: Path):
    path = _write(tmp_path, stem + ".yaml", dh(GOOD_ROW))
    with pytest.raises(DescriptionError, match="not a valid identifier") as info:
        generator.read(path)
    assert "add 'name: " in str(info.value)
    fixed = str(info.value).split("add 'name: ")[1].split("'")[0]
    path.write_text(f"name: {fixed}\n" + dh(GOOD_ROW))
    assert generator.read(path).name == fixed


def test_name_key_wins_over_the_file_name(tmp_path: Path):
    """A copied file keeps working: `name:` names the robot and its build folder."""
    path = _write(tmp_path, "copy of-arm (2).yaml", "name: my_arm\n" + dh(GOOD_ROW))
    result = generator.generate(path, out=tmp_path / "gen", verbose=False)
    assert result.chain.name == "my_arm" and result.folder.name == "my_arm"


@pytest.mark.parametrize("name", ["__x", "_Bool2", "_X", "int"])
def test_robot_names_reserved_in_c(name, tmp_path: Path):
    path = _write(tmp_path, "arm.yaml", f"name: {name}\n" + dh(GOOD_ROW))
    with pytest.raises(DescriptionError, match="reserved") as info:
        generator.read(path)
    assert info.value.field == "name"


def test_urdf_with_invalid_stem_suggests_a_fix(tmp_path: Path):
    path = _write(tmp_path, "my-arm.urdf", CHAIN)
    with pytest.raises(DescriptionError, match="rename the file") as info:
        generator.read(path)
    assert "my_arm.urdf" in str(info.value)


OVERFLOW_CASES = {
    "a": (dh("{a: 1e308}"), "joints[0].a"),
    "d": (dh("{d: -2e3, a: 0.5}"), "joints[0].d"),
    "alpha": (dh("{a: 0.5, alpha: 1e200}"), "joints[0].alpha"),
    "offset": (dh("{a: 0.5, offset: 1e5}"), "joints[0].offset"),
    "mass": (dh("{a: 0.5, inertial: {mass: 1e308}}"), "joints[0].inertial.mass"),
    "com": (dh("{a: 0.5, inertial: {mass: 1.0, com: [1e308, 0, 0]}}"), "joints[0].inertial.com[0]"),
    "inertia": (dh("{a: 0.5, inertial: {mass: 1.0, inertia: {ixx: 1e300, iyy: 1e300, izz: 1e300}}}"),
                "joints[0].inertial.inertia.ixx"),
    "gravity": (dh(GOOD_ROW, head="convention: standard\ngravity: [0, 0, -1e308]"), "gravity[2]"),
    "gravity_norm": (dh(GOOD_ROW, head="convention: standard\ngravity: [900, 900, 0]"), "gravity"),
    "base_xyz": (dh(GOOD_ROW, head="convention: standard\nbase: {xyz: [0, 0, 1e308]}"), "base.xyz[2]"),
    "limit": (dh("{a: 0.5, limits: {lower: -1e300, upper: 1.0}}"), "joints[0].limits.lower"),
    "effort": (dh("{a: 0.5, limits: {effort: 1e300}}"), "joints[0].limits.effort"),
    "armature": (dh("{a: 0.5, armature: 1e308}"), "joints[0].armature"),
    "viscous": (dh("{a: 0.5, friction: {viscous: 1e300}}"), "joints[0].friction.viscous"),
}


@pytest.mark.parametrize("case", list(OVERFLOW_CASES))
def test_magnitudes_are_bounded(case, tmp_path: Path):
    text, field = OVERFLOW_CASES[case]
    path = _write(tmp_path, "arm.yaml", text)
    out = tmp_path / "gen"
    with pytest.raises(DescriptionError, match="out of range") as info:
        generator.generate(path, out=out, verbose=False)
    assert info.value.field == field and "arm.yaml" in str(info.value)
    assert not out.exists() or not any(out.iterdir())


URDF_OVERFLOW = {
    "origin": (CHAIN.replace('<axis xyz="0 0 1"/>', '<origin xyz="1e308 0 0"/><axis xyz="0 0 1"/>', 1),
               "joint[j1]/origin@xyz"),
    "mass": (CHAIN.replace('<mass value="1"/>', '<mass value="1e308"/>', 2), "link[b]/inertial/mass@value"),
    "com": (CHAIN.replace('<mass value="1"/>', '<origin xyz="0 1e308 0"/><mass value="1"/>', 2),
            "link[b]/inertial/origin@xyz"),
    "inertia": (CHAIN.replace('ixx="0.01"', 'ixx="1e300"', 2), "link[b]/inertial/inertia@ixx"),
    "axis": (CHAIN.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1e308"/>', 1), "joint[j1]/axis@xyz"),
    "limit": (CHAIN.replace('lower="-1"', 'lower="-1e300"', 1), "joint[j1]/limit@lower"),
}


@pytest.mark.parametrize("case", list(URDF_OVERFLOW))
def test_urdf_magnitudes_are_bounded(case, tmp_path: Path):
    text, field = URDF_OVERFLOW[case]
    path = _write(tmp_path, "arm.urdf", text)
    with pytest.raises(DescriptionError, match="out of range") as info:
        generator.read(path)
    assert info.value.field == field, str(info.value)


def test_urdf_errors_name_urdf_elements_not_dh_fields(tmp_path: Path):
    """An overflow that passes the per-number checks still names the URDF joint, not joints[i]."""
    # massless end: the singular-M message names the URDF joint element
    text = CHAIN.replace('<link name="l2"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" '
                         'izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>', '<link name="l2"/>')
    path = _write(tmp_path, "arm.urdf", text)
    with pytest.raises(DescriptionError, match="singular") as info:
        generator.read(path)
    assert info.value.field == "joint[j2]" and "joints[" not in str(info.value)
    # a non-unit axis reaching check_chain (a DH reader never produces one; build it directly)
    from dataclasses import replace
    from generator.description import check_chain
    chain = generator.read(_write(tmp_path, "arm2.urdf", CHAIN))
    bad = replace(chain, joints=(replace(chain.joints[0], axis=(0.0, 0.0, 2.0)),) + chain.joints[1:])
    with pytest.raises(DescriptionError) as info:
        check_chain(bad)
    assert info.value.field == "joint[j1]/axis@xyz" and "joints[" not in str(info.value)


def test_mass_matrix_check_refuses_non_finite_before_singular():
    """An overflow is reported as such, never as 'singular (smallest eigenvalue 3.37e+280)'."""
    from dataclasses import replace
    from generator.validate import check_mass_matrix
    chain = generator.read("planar2")
    huge = replace(chain, links=tuple(replace(l, mass=1e300, com=(1e300, 0.0, 0.0)) for l in chain.links))
    with pytest.raises(DescriptionError, match="not finite") as info:
        check_mass_matrix(huge)
    assert "singular" not in str(info.value)
    nan_g = replace(chain, gravity=(float("nan"), 0.0, 0.0))
    with pytest.raises(DescriptionError, match="not finite"):
        check_mass_matrix(nan_g)


def test_check_stage_is_not_imported_by_the_description_stage():
    import generator.reference as reference
    import generator.robots as robots_module
    assert not hasattr(reference, "check_mass_matrix")
    import ast
    for module in ("robots", "validate", "description", "dh", "urdf", "arith"):
        tree = ast.parse(Path(robots_module.__file__).with_name(f"{module}.py").read_text())
        imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert not imported & {"reference", "check", "derive", "emit", "build"}, (module, imported)


@pytest.mark.parametrize("bad_name", ["j&#10;1", "j&#9;1", "", "x" * 200])
def test_urdf_joint_names_are_validated(bad_name, tmp_path: Path):
    path = _write(tmp_path, "arm.urdf", CHAIN.replace('name="j1"', f'name="{bad_name}"'))
    with pytest.raises(DescriptionError, match="joint name|no name") as info:
        generator.read(path)
    assert "arm.urdf" in str(info.value)


def test_urdf_link_names_are_validated(tmp_path: Path):
    path = _write(tmp_path, "arm.urdf", CHAIN.replace('"l2"', '"l&#10;2"'))
    with pytest.raises(DescriptionError, match="link name"):
        generator.read(path)
    with pytest.raises(DescriptionError, match="link name") as info:
        generator.read(_write(tmp_path, "arm2.urdf", CHAIN), tip="l2\n")
    assert info.value.field == "--tip"


def test_joint_count_is_bounded(tmp_path: Path):
    from generator.description import MAX_JOINTS
    rows = [GOOD_ROW] * (MAX_JOINTS + 1)
    path = _write(tmp_path, "arm.yaml", dh(*rows))
    with pytest.raises(DescriptionError, match=f"at most {MAX_JOINTS}") as info:
        generator.read(path)
    assert info.value.field == "joints"
    links = ["b"] + [f"l{i}" for i in range(MAX_JOINTS + 1)]
    joints = [(f"j{i}", links[i], links[i + 1], "revolute") for i in range(MAX_JOINTS + 1)]
    with pytest.raises(DescriptionError, match=f"at most {MAX_JOINTS}"):
        generator.read(_write(tmp_path, "chain65.urdf", urdf(links, joints)))
    assert generator.read(_write(tmp_path, "ok.yaml", dh(*rows[:MAX_JOINTS]))).n == MAX_JOINTS


def test_typo_in_robot_name_suggests_close_names():
    with pytest.raises(UnknownRobotError, match="did you mean 'panda'"):
        generator.read("pnada")
    with pytest.raises(UnknownRobotError) as info:
        generator.read("zzzzqqq")
    assert "did you mean" not in str(info.value)

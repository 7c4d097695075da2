"""Hostile inputs, third round (a review of paths, encodings, MJCF numbers, number syntax, the
output folder and small arms).

Each test fails on the code before the fix (the docstrings say how); none builds a robot, and
none fetches anything.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import generator
from generator import arith, validate

from generator.errors import BuildError, DescriptionError, GeneratorError

URDF = """<robot name="t">
  <link name="base"/>
  <link name="l1"><inertial><mass value="{mass}"/><origin xyz="0.1 0 0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def yaml_naming(tmp_path: Path, urdf: str) -> Path:
    path = tmp_path / "arm.yaml"
    path.write_text(f"name: arm\nurdf: {urdf}\n")
    return path


# ------------------------------------------------------------------ 1. paths a YAML names
def test_a_nul_character_in_the_urdf_path_names_the_field(tmp_path):
    """Was ValueError('embedded null byte') from pathlib."""
    with pytest.raises(DescriptionError, match=r"arm\.yaml: urdf: .*NUL"):
        generator.read(yaml_naming(tmp_path, '"a\\0b.urdf"'))


def test_a_loop_of_symbolic_links_names_the_field(tmp_path):
    """Was RuntimeError('Symlink loop ...') from pathlib."""
    os.symlink("loop.urdf", tmp_path / "loop.urdf")
    with pytest.raises(DescriptionError, match=r"arm\.yaml: urdf: cannot use the path 'loop\.urdf'"):
        generator.read(yaml_naming(tmp_path, "loop.urdf"))


def test_a_file_name_too_long_names_the_field(tmp_path):
    """Was OSError(ENAMETOOLONG) from pathlib, naming neither the YAML nor the field."""
    with pytest.raises(DescriptionError, match=r"arm\.yaml: urdf: cannot use the path"):
        generator.read(yaml_naming(tmp_path, "a" * 300 + ".urdf"))


@pytest.mark.parametrize("name", ["loop.urdf", "b" * 300 + ".urdf"])
def test_a_robot_path_that_cannot_be_a_file_is_a_generator_error(tmp_path, name):
    """An over-long name was an OSError from pathlib (a symbolic link loop, which is_file()
    reports as absent, already gave the generator's error: kept as a guard)."""
    if name == "loop.urdf":
        os.symlink(name, tmp_path / name)
    with pytest.raises(GeneratorError):
        generator.read(tmp_path / name)


def test_an_unknown_xml_encoding_is_a_description_error(tmp_path):
    """Was LookupError('unknown encoding: x-bogus') from the XML parser."""
    path = tmp_path / "t.urdf"
    path.write_text('<?xml version="1.0" encoding="x-bogus"?><robot name="t"/>')
    with pytest.raises(DescriptionError, match=r"t\.urdf: cannot decode the XML .*x-bogus"):
        generator.read(path)


# ------------------------------------------------------------------ 2. number syntax
@pytest.mark.parametrize("mass", ["1_0", "\u0663", "\uff11", "infinity", "nan", "0x10"])
def test_urdf_numbers_are_decimal_ascii(tmp_path, mass):
    """Python's float() read '1_0' as 10 kg and the Arabic-Indic or full-width digits as 3 and 1."""
    path = tmp_path / "t.urdf"
    path.write_text(URDF.format(mass=mass))
    with pytest.raises(DescriptionError, match=r"link\[l1\]/inertial/mass@value: expected 1 "):
        generator.read(path)


@pytest.mark.parametrize("mass, value", [("+1.", 1.0), ("2.5e0", 2.5), (".5", 0.5)])
def test_urdf_numbers_in_every_decimal_form_still_read(tmp_path, mass, value):
    path = tmp_path / "t.urdf"
    path.write_text(URDF.format(mass=mass))
    assert generator.read(path).links[0].mass == value


@pytest.mark.parametrize("text", ["\uff11", "\u0661\u0662", "1\u00a0+ 1"])
def test_yaml_arithmetic_takes_ascii_digits_and_spaces_only(text):
    """The tokenizer's \\d and \\s matched Unicode digits and spaces ('１' was 1)."""
    with pytest.raises(arith.ArithmeticTextError):
        arith.evaluate(text)


# ------------------------------------------------------------------ 3. MJCF numbers
MJCF = ('<mujoco><worldbody><body name="l1" {body}><joint name="j1" type="hinge" axis="{axis}"/>'
        '<inertial pos="{ipos}" mass="1" diaginertia="0.01 0.1 0.1"/></body></worldbody></mujoco>')


@pytest.mark.parametrize("body, axis, ipos, message", [
    ('quat="nan 0 0 1"', "0 0 1", "0.5 0 0", "a number is NaN"),         # was a ValueError
    ("", "0 nan 1", "0.5 0 0", "a number is NaN"),                       # was 'not finite (overflow)'
    ("", "0 0 1", "nan 0 0", "a number is NaN"),           # was accepted: MuJoCo put 0 there
    ('quat="inf 0 0 1"', "0 0 1", "0.5 0 0", r"body\[l1\]@quat .*not finite"),
    ("", "0 inf 1", "0.5 0 0", r"joint\[j1\]@axis: not finite"),
])
def test_mjcf_nan_and_infinity_are_refused_by_name(tmp_path, capfd, body, axis, ipos, message):
    pytest.importorskip("mujoco")
    path = tmp_path / "arm.xml"
    path.write_text(MJCF.format(body=body, axis=axis, ipos=ipos))
    with pytest.raises(DescriptionError, match=message):
        generator.read(path)
    assert "WARNING" not in capfd.readouterr().out     # MuJoCo's warning is not printed


# ------------------------------------------------------------------ 4. the output folder
def test_generate_never_replaces_a_folder_that_is_not_a_build(tmp_path):
    """A folder of the robot's name without a manifest was deleted by the build's swap."""
    out = tmp_path / "out"
    (out / "planar2").mkdir(parents=True)
    (out / "planar2" / "important.txt").write_text("mine")
    with pytest.raises(BuildError, match=r"planar2: exists and is not a build folder"):
        generator.generate("planar2", out=out)
    assert (out / "planar2" / "important.txt").read_text() == "mine"
    assert sorted(p.name for p in out.iterdir()) == ["planar2"]     # nothing else written


def test_generate_never_replaces_a_file_or_a_link(tmp_path):
    """A plain file of the robot's name was renamed to .old-<name>-* and left there."""
    from generator.emit import check_replaceable
    out = tmp_path / "out"
    out.mkdir()
    (out / "planar2").write_text("mine")
    with pytest.raises(BuildError, match=r"planar2: exists and is a file"):
        generator.generate("planar2", out=out)
    assert (out / "planar2").read_text() == "mine"
    (out / "planar2").unlink()
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "manifest.json").write_text(
        '{"format_version": 1, "robot": "planar2", "description_hash": "", "artifacts": {}}')
    os.symlink(tmp_path / "elsewhere", out / "planar2")
    with pytest.raises(BuildError, match=r"planar2: exists and is a symbolic link"):
        check_replaceable(out / "planar2")


def test_a_build_folder_or_nothing_may_be_replaced(tmp_path, planar2):
    """A folder with someone else's manifest.json (a web app's) is not a build; an earlier
    build is, in any format version."""
    import json
    from generator.emit import check_replaceable
    check_replaceable(tmp_path / "absent")
    check_replaceable(Path(planar2.folder))
    (tmp_path / "app").mkdir()
    (tmp_path / "app" / "manifest.json").write_text('{"name": "my-app", "version": "1.0"}')
    with pytest.raises(BuildError, match=r"app: exists and is not a build folder"):
        check_replaceable(tmp_path / "app")
    (tmp_path / "app" / "manifest.json").write_text("[not json")
    with pytest.raises(BuildError, match=r"not a build folder"):
        check_replaceable(tmp_path / "app")
    (tmp_path / "old").mkdir()
    manifest = json.loads((Path(planar2.folder) / "manifest.json").read_text())
    old = {k: manifest[k] for k in ("robot", "description_hash", "artifacts")}
    (tmp_path / "old" / "manifest.json").write_text(json.dumps({**old, "format_version": 1}))
    check_replaceable(tmp_path / "old")


# ------------------------------------------------------------------ 5. small arms
SMALL = """name: micro
convention: standard
joints:
{rows}"""
ROW = ("  - {{a: 1.0e-3, alpha: 0, d: 0, inertial: {{mass: 1.0e-6, com: [-5.0e-4, 0, 0], "
       "inertia: {{ixx: 1.0e-14, iyy: 1.0e-13, izz: {izz}}}}}}}\n")


def test_a_millimetre_arm_is_judged_by_its_conditioning(tmp_path):
    """Milligram links 1 mm long (M's eigenvalues 2e-13 and 2e-12, well conditioned) were
    refused as singular by a threshold of 1e-9 kg m^2 absolute; a joint that moves nothing is
    still refused."""
    path = tmp_path / "micro.yaml"
    path.write_text(SMALL.format(rows=ROW.format(izz="1.0e-13") * 2))
    chain = generator.read(path)
    M, _ = validate.mass_matrix_and_gravity(chain, [0.3, -0.7])
    assert M[0, 0] < 1e-11                                   # the case the old floor refused
    path.write_text(SMALL.format(rows=ROW.format(izz="1.0e-13") + "  - {a: 1.0e-3, alpha: 0, d: 0}\n"))
    with pytest.raises(DescriptionError, match=r"joints\[1\] \(q2\): the mass matrix is singular"):
        generator.read(path)


# ------------------------------------------------------------------ 6. MJCF equality constraints
TWO_LINKS = (
    '<mujoco><worldbody><body name="l1"><joint name="j1" type="hinge" axis="0 0 1"/>'
    '<inertial pos="0.5 0 0" mass="1" diaginertia="0.01 0.1 0.1"/>'
    '<body name="l2" pos="1 0 0"><joint name="j2" type="hinge" axis="0 0 1"/>'
    '<inertial pos="0.5 0 0" mass="1" diaginertia="0.01 0.1 0.1"/>'
    '<body name="f1"><joint name="fj1" type="slide" axis="1 0 0"/>'
    '<inertial pos="0.1 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/></body>'
    '<body name="f2"><joint name="fj2" type="slide" axis="1 0 0"/>'
    '<inertial pos="0.1 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/></body>'
    '</body></body></worldbody><equality>{eq}</equality></mujoco>')


@pytest.mark.parametrize("eq, message", [
    ('<joint name="c" joint1="j1" joint2="j2"/>', r"equality/joint\[c\]: couples the chain's joint"),
    ('<connect body1="l2" body2="world" anchor="1 0 0"/>',
     r"equality/connect\[0\]: joins bodies 'l2' and 'world', .* a closed loop"),
    ('<weld body1="l1" body2="l2"/>', r"equality/weld\[0\]: .* a closed loop"),
])
def test_mjcf_constraints_on_the_chain_are_refused(tmp_path, eq, message):
    """They were ignored: the chain's M and G were those of another mechanism, silently."""
    pytest.importorskip("mujoco")
    path = tmp_path / "arm.xml"
    path.write_text(TWO_LINKS.format(eq=eq))
    with pytest.raises(DescriptionError, match=message):
        generator.read(path, tip="l2")


@pytest.mark.parametrize("eq, ignored", [
    ('<joint joint1="fj1" joint2="fj2"/>', "1 equality constraint(s) off the chain"),
    ('<weld body1="f1" body2="l2"/>', "1 equality constraint(s) off the chain"),
    ('<connect body1="l2" body2="world" anchor="1 0 0" active="false"/>', None),
])
def test_mjcf_constraints_off_the_chain_are_recorded_as_ignored(tmp_path, eq, ignored):
    pytest.importorskip("mujoco")
    path = tmp_path / "arm.xml"
    path.write_text(TWO_LINKS.format(eq=eq))
    info = dict(generator.read(path, tip="l2").info)
    assert info.get("ignored") == ignored


# ------------------------------------------------------------------ 7. message sizes
def test_a_tree_of_many_leaves_gets_a_one_line_message(tmp_path):
    """The 'several leaf links' message listed all of them (34 KB for 5000 leaves)."""
    leaves = "".join(f'<link name="leaf{i}"/><joint name="j{i}" type="fixed"><parent link="base"/>'
                     f'<child link="leaf{i}"/></joint>' for i in range(500))
    path = tmp_path / "t.urdf"
    path.write_text(f'<robot name="t"><link name="base"/>{leaves}</robot>')
    with pytest.raises(DescriptionError, match=r"several leaf links .*\(500 in all\)") as info:
        generator.read(path)
    assert len(str(info.value)) < 600


def test_list_of_a_yaml_naming_an_impossible_urdf_path_is_one_line(tmp_path, capsys):
    """`list` resolved the YAML's urdf: itself: a NUL character was a ValueError traceback."""
    import cli
    assert cli.main(["list", str(yaml_naming(tmp_path, '"a\\0b.urdf"'))]) != 0
    assert "urdf: expected a path" in capsys.readouterr().err


# ------------------------------------------------------------------ 8. repeated elements
@pytest.mark.parametrize("old, new, field", [
    ('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><axis xyz="1 0 0"/>', r"joint\[j1\]/axis: <axis> given 2"),
    ('<parent link="base"/>', '<parent link="base"/><parent link="l1"/>', r"joint\[j1\]/parent: "),
    ('<mass value="{mass}"/>', '<mass value="{mass}"/><mass value="5"/>',
     r"link\[l1\]/inertial/mass: <mass> given 2"),
])
def test_a_repeated_urdf_element_is_an_error(tmp_path, old, new, field):
    """The reader took the first of two <axis> (or <mass>, <parent>) elements, silently."""
    path = tmp_path / "t.urdf"
    path.write_text(URDF.replace(old, new).format(mass=1))
    with pytest.raises(DescriptionError, match=field):
        generator.read(path)


def test_a_yaml_merge_key_is_refused_by_name(tmp_path):
    """Was 'could not determine a constructor for the tag ...merge'."""
    path = tmp_path / "arm.yaml"
    path.write_text("name: x\n<<: {convention: standard}\njoints: []\n")
    with pytest.raises(DescriptionError, match=r"merge keys \(<<\) are not supported"):
        generator.read(path)


TENDON = ('<tendon><fixed name="t"><joint joint="{a}" coef="1"/><joint joint="{b}" coef="-1"/>'
          '</fixed></tendon>')


@pytest.mark.parametrize("a, b, refused", [("j1", "j2", True), ("fj1", "fj2", False)])
def test_mjcf_tendon_constraints_are_judged_by_their_joints(tmp_path, a, b, refused):
    """A tendon equality over the chain's joints was ignored like one over a gripper's fingers."""
    pytest.importorskip("mujoco")
    path = tmp_path / "arm.xml"
    text = TWO_LINKS.format(eq='<tendon tendon1="t"/>')
    path.write_text(text.replace("</mujoco>", TENDON.format(a=a, b=b) + "</mujoco>"))
    if refused:
        with pytest.raises(DescriptionError, match=r"equality/tendon\[0\]: couples the chain "
                           r"through a tendon over the chain's joint\(s\) j1, j2"):
            generator.read(path, tip="l2")
    else:
        info = dict(generator.read(path, tip="l2").info)
        assert info["ignored"] == "1 equality constraint(s) off the chain, 1 tendon(s)"


def test_mjcf_a_weld_between_bodies_no_joint_separates_is_no_loop(tmp_path):
    """A weld from a joint-less mount body to the world was refused as a closed loop (the test
    compared positions along the path, not the joints between them)."""
    pytest.importorskip("mujoco")
    path = tmp_path / "arm.xml"
    text = TWO_LINKS.format(eq='<weld body1="mount" body2="world"/>')
    text = text.replace('<worldbody><body name="l1">',
                        '<worldbody><body name="mount" pos="0 0 0.1"><body name="l1">')
    path.write_text(text.replace("</worldbody>", "</body></worldbody>"))
    assert generator.read(path, tip="l2").n == 2
    path.write_text(text.replace("</worldbody>", "</body></worldbody>").replace(
        'body1="mount"', 'body1="l1"'))
    with pytest.raises(DescriptionError, match=r"equality/weld\[0\]: .* a closed loop"):
        generator.read(path, tip="l2")


def test_urdf_numbers_are_separated_by_xml_white_space_only(tmp_path):
    """str.split() also split at a no-break space: '0\u00a00\u00a01' read as an axis."""
    path = tmp_path / "t.urdf"
    path.write_text(URDF.format(mass=1).replace('<axis xyz="0 0 1"/>', '<axis xyz="0\u00a00\u00a01"/>'))
    with pytest.raises(DescriptionError, match=r"joint\[j1\]/axis@xyz: expected 3 "):
        generator.read(path)
    path.write_text(URDF.format(mass=1).replace('<axis xyz="0 0 1"/>', '<axis xyz=" 0\t0\n 1 "/>'))
    assert generator.read(path).joints[0].axis == (0.0, 0.0, 1.0)


def _dh(tmp_path: Path, rows: str) -> Path:
    path = tmp_path / "arm.yaml"
    path.write_text(f"name: arm\nconvention: standard\njoints:\n{rows}")
    return path


def test_a_millimetre_gantry_mixing_kg_and_kg_m2_is_accepted(tmp_path):
    """A prismatic carriage of 11 g and a revolute tool of 5e-13 kg m^2: well conditioned, but
    M's eigenvalues are 4.5e-11 apart, which a threshold relative to the largest refused."""
    rows = ("  - {type: prismatic, a: 0, alpha: 0, theta: 0, inertial: {mass: 0.01, com: [0, 0, 0], "
            "inertia: {ixx: 1.0e-9, iyy: 1.0e-9, izz: 1.0e-9}}}\n"
            "  - {a: 1.0e-3, alpha: 0, d: 0, inertial: {mass: 1.0e-6, com: [-5.0e-4, 0, 0], "
            "inertia: {ixx: 1.0e-14, iyy: 1.0e-13, izz: 2.5e-13}}}\n")
    assert generator.read(_dh(tmp_path, rows)).n == 2


def test_a_point_mass_on_the_only_axis_is_singular(tmp_path):
    """One revolute joint moving a point mass on its axis: M = 0 to rounding. A threshold
    relative to M's own largest eigenvalue alone accepted it (the ratio is 1)."""
    rows = ("  - {a: 0, alpha: 0, d: 0, inertial: {mass: 1.0, com: [1.0e-17, 0, 0.3], "
            "inertia: {ixx: 0, iyy: 0, izz: 0}}}\n")
    with pytest.raises(DescriptionError, match=r"joints\[0\] \(q1\): the mass matrix is singular "
                       r"\(M_00 = .*nothing that this joint moves"):
        generator.read(_dh(tmp_path, rows), inertia_check="semidefinite")


def test_two_joints_on_one_axis_with_nothing_between_are_singular(tmp_path):
    """M = [[a, a], [a, a]]: each diagonal entry is fine, the scaled matrix is singular."""
    rows = ("  - {a: 0, alpha: 0, d: 0}\n"
            "  - {a: 0.5, alpha: 0, d: 0, inertial: {mass: 1.0, com: [-0.25, 0, 0], "
            "inertia: {ixx: 0.01, iyy: 0.02, izz: 0.02}}}\n")
    with pytest.raises(DescriptionError, match=r"the mass matrix is singular \(scaled to a unit "
                       r"diagonal.*a combination of the other joints'"):
        generator.read(_dh(tmp_path, rows))


def test_the_first_build_after_latex_keeps_its_documents(tmp_path):
    """`make demo` writes planar2's derivation (cli.py latex) before planar2 is built: the folder
    then holds only derivation.tex/.pdf, which the build must neither refuse as a user's folder
    nor delete (both happened: the refusal after the fix above, the deletion before it)."""
    from generator.emit import check_replaceable, only_documents
    out = tmp_path / "out"
    (out / "planar2").mkdir(parents=True)
    (out / "planar2" / "derivation.tex").write_text("% the derivation\n")
    (out / "planar2" / ".derivation.tex.abc123").write_text("")    # a write under way
    assert only_documents(out / "planar2")
    check_replaceable(out / "planar2")
    (out / "planar2" / ".derivation.tex.abc123").unlink()
    generator.generate("planar2", out=out)
    assert (out / "planar2" / "derivation.tex").read_text() == "% the derivation\n"
    assert (out / "planar2" / "manifest.json").is_file()
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "derivation.tex").write_text("x")
    (tmp_path / "mine" / "notes.txt").write_text("x")
    assert not only_documents(tmp_path / "mine")

"""xacro input: expansion through the PyPI xacro package, $(find)/package:// via package_paths.

tests/data/formats/xarm.urdf.xacro (macros, properties, an arg, includes through $(find) and
package://) must give the chain of xarm.urdf, its expansion written by hand.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from conftest import DATA
from generator.errors import ArgumentError, DescriptionError, GeneratorError
from generator.urdf import chain_from_urdf, parse_urdf

xacro = pytest.importorskip("xacro")

from generator import xacro_input  # noqa: E402

FORMATS = DATA / "formats"
XACRO = FORMATS / "xarm.urdf.xacro"
PACKAGES = {"xarm_pkg": FORMATS / "xarm_pkg"}


def assert_same_chain(a, b, tol=1e-15):
    assert a.joints == b.joints
    assert a.tool == b.tool and a.link_names == b.link_names
    for x, y in zip(a.links, b.links, strict=True):
        assert x.mass == y.mass
        np.testing.assert_allclose(x.com, y.com, rtol=0, atol=tol)
        np.testing.assert_allclose(x.inertia, y.inertia, rtol=0, atol=tol)


def test_expands_to_the_hand_written_urdf():
    chain = xacro_input.chain_from_xacro(XACRO, "xarm", package_paths=PACKAGES)
    plain = chain_from_urdf(parse_urdf(FORMATS / "xarm.urdf"), "xarm")
    assert_same_chain(chain, plain)
    assert chain.source == str(XACRO)
    text = xacro_input.expand(XACRO, PACKAGES)
    assert "package://xarm_pkg/meshes/link1.stl" in text       # mesh URIs left as written


def test_args_and_base_tip():
    chain = xacro_input.chain_from_xacro(XACRO, "xarm", "link1", "link3", PACKAGES,
                                         {"tool_length": "0.25"})
    assert chain.joint_names == ("joint2", "joint3")
    assert chain.tool == ()
    longer = xacro_input.chain_from_xacro(XACRO, "xarm", package_paths=PACKAGES,
                                          args={"tool_length": "0.25"})
    assert longer.tool[0].value == 0.25


def test_missing_package_names_it_and_the_file():
    with pytest.raises(DescriptionError, match=r"xarm.urdf.xacro: \$\(find xarm_pkg\): package "
                       r"'xarm_pkg' is not known; give its folder with --package-path xarm_pkg=DIR"):
        xacro_input.expand(XACRO, {"other": FORMATS})


def test_xacro_globals_restored():
    import xacro.substitution_args as subst
    before = (subst._eval_find, subst._eval_dict["find"], xacro.abs_filename_spec)
    xacro_input.expand(XACRO, PACKAGES)
    with pytest.raises(DescriptionError):
        xacro_input.expand(XACRO, {})
    assert (subst._eval_find, subst._eval_dict["find"], xacro.abs_filename_spec) == before


def test_bad_files(tmp_path):
    broken = tmp_path / "broken.xacro"
    broken.write_text("<robot><link name='a'></robot>")
    with pytest.raises(DescriptionError, match="broken.xacro: xacro: not well-formed XML"):
        xacro_input.expand(broken, {})
    bad_expr = tmp_path / "expr.xacro"
    bad_expr.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r">'
                        '<link name="${undefined_name}"/></robot>')
    with pytest.raises(DescriptionError, match="expr.xacro: xacro failed: .*undefined_name"):
        xacro_input.expand(bad_expr, {})
    not_urdf = tmp_path / "joint.xacro"
    not_urdf.write_text('<robot name="r"><link name="a"/><joint name="j" type="spiral">'
                        '<parent link="a"/><child link="a"/></joint></robot>')
    with pytest.raises(DescriptionError, match=r"joint.xacro: joint\[j\]@type: unknown joint type "
                       r"'spiral'.*\(in the URDF that xacro expanded\)"):
        xacro_input.chain_from_xacro(not_urdf, "r")
    with pytest.raises(DescriptionError, match="no such xacro file"):
        xacro_input.expand(tmp_path / "missing.xacro", {})


def test_package_path_option():
    assert xacro_input.parse_package_path("pkg=/a/b") == ("pkg", __import__("pathlib").Path("/a/b"))
    with pytest.raises(ArgumentError, match="^--package-path: expected NAME=DIR, got 'pkg'$"):
        xacro_input.parse_package_path("pkg")      # an option, not a description: no file named


def test_missing_extra_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "xacro", None)
    with pytest.raises(GeneratorError, match=r"pip install robot-dyngen\[xacro\]"):
        xacro_input.expand(XACRO, PACKAGES)

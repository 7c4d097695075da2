"""The other formats reach every entry point: generator.read/load, the CLI's --xacro and
--package-path, and `export --urdf` (the readers themselves are tested in test_mjcf.py,
test_xacro.py and test_urdf_writer.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cli
import generator
from generator import manifest as manifest_mod
from generator.model import Model
from generator.errors import DescriptionError

DATA = Path(__file__).resolve().parent / "data" / "formats"


def test_mjcf_files_are_read_by_suffix():
    pytest.importorskip("mujoco")
    from generator.mjcf import chain_from_mjcf
    chain = generator.read(DATA / "arm3.xml")
    assert chain == chain_from_mjcf(DATA / "arm3.xml", "arm3")


def test_xacro_needs_its_packages_and_then_equals_the_expanded_urdf():
    pytest.importorskip("xacro")
    with pytest.raises(DescriptionError, match="--package-path xarm_pkg=DIR"):
        generator.read(DATA / "xarm.urdf.xacro")
    chain = generator.read(DATA / "xarm.urdf.xacro", package_paths={"xarm_pkg": DATA / "xarm_pkg"})
    expanded = generator.read(DATA / "xarm.urdf")
    assert chain.joint_names == expanded.joint_names
    for a, b in zip(chain.links, expanded.links):
        np.testing.assert_allclose(a.inertia, b.inertia, rtol=1e-12, atol=1e-15)


def test_cli_builds_a_xacro_with_package_paths_and_records_them(tmp_path, capsys):
    pytest.importorskip("xacro")
    status = cli.main(["generate", str(DATA / "xarm.urdf.xacro"), "--out", str(tmp_path),
                       "--package-path", f"xarm_pkg={DATA / 'xarm_pkg'}"])
    assert status == 0, capsys.readouterr().err
    model = Model(tmp_path / "xarm")
    assert model.manifest.request["package_paths"] == {"xarm_pkg": str((DATA / "xarm_pkg").resolve())}
    assert "--package-path" in manifest_mod.regenerate_command(model.manifest)


def test_export_urdf_of_a_dh_robot_opens_in_pinocchio(tmp_path, models):
    pytest.importorskip("pinocchio")
    from oracle import oracle_from_file       # Pinocchio, reading the URDF on its own
    assert cli.main(["export", "planar2", "--urdf", "--out", str(tmp_path)]) == 0
    oracle = oracle_from_file(tmp_path / "planar2.urdf")
    robot = models("planar2")
    q, qd = np.array([0.4, -0.9]), np.array([0.3, 0.2])
    np.testing.assert_allclose(oracle.M(q), robot.M(q), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(oracle.C(q, qd), robot.C(q, qd), rtol=1e-10, atol=1e-10)

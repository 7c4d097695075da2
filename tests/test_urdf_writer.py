"""Writing a chain back as URDF: the written file, loaded by Pinocchio, has the dynamics of the
original description (Pinocchio oracle built from the original file, tests/oracle.py); and
chain -> URDF -> chain_from_urdf gives the same generated dynamics.
"""

from __future__ import annotations

import numpy as np
import pytest

import generator.robots
from conftest import DATA
from generator.urdf import chain_from_urdf, parse_urdf
from generator.urdf_writer import POSITION_UNBOUNDED, UNBOUNDED, rpy_from_matrix, tip_link_name, urdf_text, write_urdf

pin = pytest.importorskip("pinocchio")

from oracle import PinocchioOracle, oracle_from_file, rpy_matrix  # noqa: E402

DH_ROBOTS = ["planar2", "puma560", "panda", "ur5", str(DATA / "prismatic_arm.yaml"),
             str(DATA / "modified_prismatic.yaml")]
TOL = 1e-10


def close(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.mark.parametrize("robot", DH_ROBOTS)
def test_written_urdf_matches_pinocchio(robot, tmp_path):
    path = generator.robots.resolve(robot)
    chain = generator.robots.read(robot)
    written = write_urdf(chain, tmp_path / "arm.urdf")
    model = pin.buildModelFromUrdf(str(written))
    model.gravity = pin.Motion(np.array(chain.gravity), np.zeros(3))
    ours = PinocchioOracle(model, model.getFrameId(tip_link_name(chain)), chain.joint_names)
    ref = oracle_from_file(path)
    rng = np.random.default_rng(99)
    worst: dict[str, float] = {}
    for _ in range(15):
        q, qd = rng.uniform(-np.pi, np.pi, chain.n), rng.uniform(-2, 2, chain.n)
        for key, a, b in (("M", ours.M(q), ref.M(q)), ("C", ours.C(q, qd), ref.C(q, qd)),
                          ("G", ours.G(q), ref.G(q)), ("J", ours.J(q), ref.J(q)),
                          ("fk", ours.fk(q), ref.fk(q))):
            worst[key] = max(worst.get(key, 0.0), close(a, b))
    assert max(worst.values()) < TOL, worst
    # Limits and friction carried over (Pinocchio reads them too).
    finite = [j.effort for j in chain.joints if np.isfinite(j.effort)]
    if finite and len(finite) == chain.n:
        np.testing.assert_array_equal(model.effortLimit, finite)
    damping = np.array([j.viscous for j in chain.joints])
    np.testing.assert_array_equal(model.damping, damping)


@pytest.mark.parametrize("robot", ["puma560", "panda", str(DATA / "modified_prismatic.yaml")])
def test_round_trip_same_dynamics(robot, tmp_path):
    from generator.casadi_functions import build_functions
    from generator.derive import derive
    chain = generator.robots.read(robot)
    # URDF carries no gravity; puma560's published inertias need the semidefinite check.
    back = chain_from_urdf(parse_urdf(write_urdf(chain, tmp_path / "arm.urdf")), chain.name,
                           gravity=chain.gravity, inertia_check="semidefinite")
    assert back.joint_names == chain.joint_names
    for a, b in zip(back.joints, chain.joints):
        assert (a.kind, a.viscous, a.coulomb) == (b.kind, b.viscous, b.coulomb)
        for got, want in ((a.effort, b.effort), (a.velocity, b.velocity)):
            assert got == want or (want == np.inf and got == UNBOUNDED)
        for got, want, sign in ((a.lower, b.lower, -1), (a.upper, b.upper, 1)):
            # an unbounded prismatic range is written as +-POSITION_UNBOUNDED (urdfdom needs a number)
            assert got == (want if np.isfinite(want) or a.kind == "revolute"
                           else sign * POSITION_UNBOUNDED)
        assert a.armature == 0.0        # URDF has no armature (written as a comment)
    f, g = build_functions(derive(chain)), build_functions(derive(back))
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, qd = rng.uniform(-np.pi, np.pi, chain.n), rng.uniform(-2, 2, chain.n)
        for name, args in (("M", (q,)), ("C", (q, qd)), ("G", (q,)), ("J", (q,)), ("fk", (q,)),
                           ("Jdot", (q, qd))):
            assert close(g[name].function(*args), f[name].function(*args)) < TOL, name


def test_names_escaped_and_armature_noted(tmp_path):
    import dataclasses
    chain = generator.robots.read("planar2")
    odd = dataclasses.replace(chain, joints=(dataclasses.replace(chain.joints[0], name='a"<&>b',
                                                                  armature=0.5),) + chain.joints[1:])
    text = urdf_text(odd)
    assert '<&>' not in text.split("<robot")[1]
    header = text.split("<robot")[0]
    assert "not representable in URDF" in header and "b=0.5" in header
    back = chain_from_urdf(parse_urdf(write_urdf(odd, tmp_path / "odd.urdf")), "planar2")
    assert back.joint_names[0] == 'a"<&>b'


@pytest.mark.parametrize("name, source", [("a---b", "arm--x.yaml"), ("a-", "arm-.yaml"),
                                          ("a--", "x---.yaml")])
def test_comments_stay_well_formed_xml(name, source, tmp_path):
    """XML forbids -- inside a comment and a - before its end: names and file names with
    dashes still give a URDF that parses, and the names survive the round trip."""
    import dataclasses
    import xml.etree.ElementTree as ET
    chain = generator.robots.read("planar2")
    odd = dataclasses.replace(chain, source=str(tmp_path / source),
                              joints=(dataclasses.replace(chain.joints[0], name=name, armature=0.1),)
                              + chain.joints[1:])
    path = write_urdf(odd, tmp_path / "odd.urdf")
    ET.parse(path)
    header = path.read_text().split("<robot")[0]
    assert header.count("<!--") == 2 and all("--" not in c.split("-->")[0] for c in header.split("<!--")[1:])
    assert chain_from_urdf(parse_urdf(path), "planar2").joint_names[0] == name


def test_rpy_from_matrix_everywhere():
    rng = np.random.default_rng(3)
    angles = list(rng.uniform(-np.pi, np.pi, (200, 3)))
    angles += [np.array([r, s * np.pi / 2, y]) for r in (0.0, 0.4) for s in (-1, 1) for y in (0.0, -1.2)]
    for rpy in angles:
        R = rpy_matrix(rpy)
        assert np.max(np.abs(rpy_matrix(rpy_from_matrix(R)) - R)) < 1e-15 * 10

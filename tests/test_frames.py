"""The modified DH frames of frames.reframed: the same robot in other link frames.

The reference is independent of the derivation: reference.ReferenceModel (numeric 4x4 products,
energies summed link by link, velocities by differencing poses) of the chain as given and of
the reframed chain must give the same tip pose, centres of mass and energies at random states.
The whole pipeline, which derives in the reframed frames, is compared with Pinocchio on the
files as given in test_against_pinocchio.py; here the structure the derivation relies on is
checked too, and random chains (odd axes, prismatic joints, arbitrary origins) go through both.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import generator
from generator.casadi_functions import build_functions
from generator.derive import dynamics, kinematics
from generator.description import Chain, Inertial, Joint
from generator.frames import derivation_chain, frames_are_minimal, reframed
from generator.reference import ReferenceModel
from generator.transforms import EXACT_ANGLE_TOL, Step, steps_matrix, xyz_rpy_steps

DATA = Path(__file__).resolve().parent / "data"
ROBOTS = ["sawyer", "baxter_left", "panda_urdf", "panda", "ur5", "puma560", "planar2"]
FILES = ["odd_chain.yaml", "prismatic_arm.yaml", "modified_prismatic.yaml", "pendulum.yaml"]


def _chains():
    for name in ROBOTS:
        yield name, generator.read(name)
    for name in FILES:
        yield name, generator.read(DATA / name)


def _agree(a: ReferenceModel, b: ReferenceModel, rng: np.random.Generator, n: int) -> None:
    for _ in range(4):
        q, qd = rng.uniform(-2.0, 2.0, n), rng.uniform(-2.0, 2.0, n)
        np.testing.assert_allclose(b.fk(q), a.fk(q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(b.com_positions(q), a.com_positions(q), rtol=0, atol=1e-13)
        assert b.potential_energy(q) == pytest.approx(a.potential_energy(q), rel=1e-12, abs=1e-12)
        assert b.kinetic_energy(q, qd) == pytest.approx(a.kinetic_energy(q, qd), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("name,chain", list(_chains()), ids=[n for n, _ in _chains()])
def test_reframed_chain_is_the_same_robot(name: str, chain: Chain) -> None:
    new = reframed(chain)
    assert new.joint_names == chain.joint_names
    assert [j.kind for j in new.joints] == [j.kind for j in chain.joints]
    assert [(j.lower, j.upper, j.armature, j.viscous, j.coulomb) for j in new.joints] == \
        [(j.lower, j.upper, j.armature, j.viscous, j.coulomb) for j in chain.joints]
    assert [l.mass for l in new.links] == [l.mass for l in chain.links]
    _agree(ReferenceModel(chain), ReferenceModel(new), np.random.default_rng(3), chain.n)


@pytest.mark.parametrize("name,chain", list(_chains()), ids=[n for n, _ in _chains()])
def test_reframed_structure(name: str, chain: Chain) -> None:
    """Every axis +z, posts along it, origins a translation then Rz Rx Rz, the first Rz absent
    from the second joint on (the previous x axis lies on the common normal)."""
    new = reframed(chain)
    for i, joint in enumerate(new.joints):
        assert joint.axis == (0.0, 0.0, 1.0)
        assert all(s.kind == "tz" for s in joint.post), joint.post
        kinds = [s.kind for s in joint.origin]
        t = [k for k in kinds if k[0] == "t"]
        assert kinds[:len(t)] == t, f"{name} {joint.name}: translations first, not {kinds}"
        rotations = kinds[len(t):]
        allowed = ["rz", "rx", "rz"] if i == 0 else ["rx", "rz"]
        it = iter(allowed)
        assert all(k in it for k in rotations), f"{name} {joint.name}: {kinds}"


def test_inexact_quarter_turns_leave_only_the_twist() -> None:
    """Sawyer's URDF writes quarter turns 4.9e-12 rad short; between two joint frames the
    reframed rotation (without the part about the joint's axis, which its angle absorbs) has at
    most two entries that are neither 0 nor +-1: those of the twist. As given, rotations made of
    two such turns have five."""
    chain = generator.read("sawyer")

    def inexact(R: np.ndarray) -> int:
        return int(np.sum((R != 0.0) & (np.abs(np.abs(R) - 1.0) > 0.0)))

    before: tuple[Step, ...] = ()
    given = []
    for joint in chain.joints:
        given.append(inexact(steps_matrix(before + joint.origin)[:3, :3]))
        before = joint.post
    assert max(given) >= 5
    for joint in reframed(chain).joints[1:]:
        rest = tuple(s for s in joint.origin if s.kind != "rz")
        R = steps_matrix(rest)[:3, :3]
        assert inexact(R) <= 2, (joint.name, R)
    # the twists between joints whose URDF rotations were two inexact turns are exact
    twists = [next((s.value for s in j.origin if s.kind == "rx"), 0.0) for j in reframed(chain).joints]
    assert any(abs(abs(t) - math.pi / 2) <= EXACT_ANGLE_TOL for t in twists)


def test_derivation_uses_fewer_operations_and_agrees() -> None:
    """Sawyer's functions derived in the reframed frames (the default) against the frames as
    given: the same values, and M, C, J and the inverse dynamics at most 0.9 of the operations."""
    chain = generator.read("sawyer")
    given = build_functions(dynamics(kinematics(chain, reframe=False)))
    new = build_functions(dynamics(kinematics(chain)))
    for name in ("M", "C", "J", "inverse_dynamics"):
        assert new[name].operations <= 0.9 * given[name].operations, (name, new[name].operations,
                                                                      given[name].operations)
    rng = np.random.default_rng(5)
    for name, spec in given.items():
        f, g = spec.function, new[name].function
        for _ in range(3):
            args = [rng.uniform(-2, 2, f.size_in(i)) for i in range(f.n_in())]
            for a, b in zip(f.call(args), g.call(args)):
                a, b = np.array(a), np.array(b)
                np.testing.assert_allclose(b, a, rtol=0, atol=1e-13 * max(1.0, np.abs(a).max()))


def test_standard_parameters_need_the_frames_as_given() -> None:
    kin = kinematics(generator.read("sawyer"))
    assert kin.reframed
    with pytest.raises(ValueError, match="reframe=False"):
        dynamics(kin, standard_parameters=True)


hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402

from random_chains import random_chains  # noqa: E402

# quarter turns exact and as URDFs write them (1.57079632679, xarm7's 1.5708), and a half turn
_random_chain = random_chains(4, (0.0, math.pi / 2, -math.pi / 2, math.pi, 1.57079632679, 1.5708), True)


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(_random_chain)
def test_random_chains_reframed_agree(chain: Chain) -> None:
    """The reference model and the derived M, C, G, J of random chains agree in both frames."""
    _agree(ReferenceModel(chain), ReferenceModel(reframed(chain)), np.random.default_rng(7), chain.n)
    names = ("fk", "J", "M", "C", "G", "inverse_dynamics")
    given_ = build_functions(dynamics(kinematics(chain, reframe=False)), names)
    new = build_functions(dynamics(kinematics(chain)), names)
    rng = np.random.default_rng(11)
    for name in names:
        f, g = given_[name].function, new[name].function
        args = [rng.uniform(-2, 2, f.size_in(i)) for i in range(f.n_in())]
        for a, b in zip(f.call(args), g.call(args)):
            a, b = np.array(a), np.array(b)
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * max(1.0, np.abs(a).max()))


@pytest.mark.parametrize("name,minimal", [("sawyer", False), ("baxter_left", False), ("panda", True),
                                          ("panda_urdf", True), ("ur5", True), ("puma560", True)])
def test_derivation_reframes_only_frames_that_are_not_minimal(name: str, minimal: bool) -> None:
    """Sawyer's and Baxter's URDFs combine inexact turns about two axes in one rotation; the
    others' rotations are about one axis each, and their derivations keep the frames given."""
    chain = generator.read(name)
    assert frames_are_minimal(chain) is minimal
    assert kinematics(chain).reframed is not minimal


_I = Inertial(1.0, (0.1, 0.0, 0.0), (0.1, 0.0, 0.0, 0.1, 0.0, 0.1))


def test_axes_parallel_to_within_1e_8_rad() -> None:
    """Joint 2's axis 3.2e-9 rad from parallel to joint 1's (a quarter turn written 1.57079633):
    a common normal's foot from 1 - (a.u)^2 divided by zero there; the derivation goes through
    and agrees with the chain's own frames."""
    chain = Chain("near", "urdf", (
        Joint("j1", "revolute", xyz_rpy_steps([0, 0, 0.1], [0, 0, 0]), (0.0, 0.0, 1.0)),
        Joint("j2", "revolute", xyz_rpy_steps([0.2, 0, 0.1], [-1.57079633, 0, 0.3]), (0.0, 1.0, 0.0)),
        Joint("j3", "revolute", xyz_rpy_steps([0.3, 0, 0], [1.57079632679, 0, 1.57079632679]),
              (0.0, 0.0, 1.0)),
    ), (_I, _I, _I), xyz_rpy_steps([0.1, 0, 0], [0, 0, 0]))
    _agree(ReferenceModel(chain), ReferenceModel(reframed(chain)), np.random.default_rng(2), 3)
    assert kinematics(chain).reframed
    names = ("fk", "J", "M", "C")
    a = build_functions(dynamics(kinematics(chain, reframe=False)), names)
    b = build_functions(dynamics(kinematics(chain)), names)
    q, qd = np.array([0.3, -0.4, 1.1]), np.array([0.5, 0.2, -0.7])
    for name in names:
        args = [q, qd][:a[name].function.n_in()]
        np.testing.assert_allclose(np.array(b[name].function(*args)), np.array(a[name].function(*args)),
                                   rtol=0, atol=1e-13)


def test_reframed_angles_the_derivation_would_round_keep_the_frames() -> None:
    """The derivation takes angles within EXACT_ANGLE_TOL of a quarter turn as exact. A reframed
    angle 6e-13 rad from -pi/2 (not rounding residue) would move a 1000 m tool by 6e-10 m, so
    this chain keeps its own frames."""
    chain = Chain("band", "urdf", (Joint("j1", "prismatic", (Step("ry", 0.4), Step("rz", 0.2 + 6e-13),
                                                              Step("rz", -0.2)), (0.0, 0.0, 1.0)),),
                  (_I,), tool=(Step("tx", 1000.0),))
    assert not frames_are_minimal(chain)
    theta = [s.value for s in reframed(chain).joints[0].origin if s.kind == "rz"][-1]
    assert 1e-14 < abs(abs(theta) - math.pi / 2) <= EXACT_ANGLE_TOL
    assert derivation_chain(chain) is chain
    assert not kinematics(chain).reframed


def test_dh_offsets_about_the_joint_axis_are_minimal() -> None:
    """A modified DH table's origin Rx(alpha) Tx(a) Rz(theta) Tz(d) with generic alpha and theta:
    the joint's angle absorbs theta, so the frames are minimal and kept."""
    steps = (Step("rx", 0.7), Step("tx", 0.2), Step("rz", 0.3), Step("tz", 0.1))
    chain = Chain("dh", "dh-modified", (Joint("j1", "revolute", (), (0.0, 0.0, 1.0)),
                                        Joint("j2", "revolute", steps, (0.0, 0.0, 1.0))), (_I, _I))
    assert frames_are_minimal(chain)


def test_latex_document_shows_the_chain_s_own_frames() -> None:
    """The numeric document prints link transforms beside the description's steps."""
    from generator.latex.context import build_context
    chain = generator.read("sawyer")
    assert kinematics(chain).reframed
    assert not build_context(chain, symbolic=False).kin.reframed

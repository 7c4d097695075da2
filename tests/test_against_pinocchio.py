"""Every shipped robot (and the test robots) against Pinocchio at random states.

Pinocchio is the independent oracle (tests/oracle.py builds its model from the description file
without using the generator). Agreement is required to 1e-10, relative to the size of the
quantity (absolute below 1).
"""

from __future__ import annotations

import numpy as np
import pytest

import generator
import generator.robots
from conftest import DATA
from oracle import oracle_from_file

pin = pytest.importorskip("pinocchio")

ROBOTS = generator.available()
TEST_ROBOTS = [str(DATA / "prismatic_arm.yaml"), str(DATA / "modified_prismatic.yaml"), str(DATA / "pendulum.yaml"),
               str(DATA / "odd_chain.yaml")]
TOL = 1e-10
STATES = 25


def close(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def test_all_shipped_robots_listed():
    expected = {"planar2", "puma560", "panda", "panda_urdf", "ur5", "sawyer", "baxter_left",
                "baxter_right"}
    assert expected <= set(ROBOTS)


@pytest.mark.parametrize("robot", ROBOTS + TEST_ROBOTS)
def test_matches_pinocchio(robot, models):
    model = models(robot)
    path = generator.robots.resolve(robot)
    oracle = oracle_from_file(path)
    assert model.n == oracle.n
    assert list(model.joint_names) == list(oracle.joint_names)
    rng = np.random.default_rng(1234)
    worst: dict[str, float] = {}
    for _ in range(STATES):
        q = rng.uniform(-np.pi, np.pi, model.n)
        qd = rng.uniform(-2, 2, model.n)
        qdd = rng.uniform(-3, 3, model.n)
        pairs = {
            "fk": (model.fk(q), oracle.fk(q)),
            "J": (model.J(q), oracle.J(q)),
            "Jdot": (model.Jdot(q, qd), oracle.Jdot(q, qd)),
            "M": (model.M(q), oracle.M(q)),
            "C": (model.C(q, qd), oracle.C(q, qd)),
            "G": (model.G(q), oracle.G(q)),
            # rigid-body part of the inverse dynamics (armature and friction removed)
            "rnea": (model.inverse_dynamics(q, qd, qdd) - model.armature * qdd
                     - model.viscous * qd - model.coulomb * np.sign(qd), oracle.rnea(q, qd, qdd)),
        }
        for key, (ours, ref) in pairs.items():
            assert np.shape(ours) == np.shape(ref), key
            worst[key] = max(worst.get(key, 0.0), close(ours, ref))
    bad = {k: v for k, v in worst.items() if v > TOL}
    assert not bad, f"{robot}: disagreement with Pinocchio above {TOL}: {bad}"


@pytest.mark.parametrize("robot", ["panda", "sawyer"])
def test_forward_dynamics_inverts_pinocchio_aba(robot, models):
    model = models(robot)
    oracle = oracle_from_file(generator.robots.resolve(robot))
    rng = np.random.default_rng(7)
    for _ in range(10):
        q, qd, tau = rng.uniform(-2, 2, model.n), rng.uniform(-1, 1, model.n), rng.uniform(-5, 5, model.n)
        if np.any(model.armature) or np.any(model.viscous) or np.any(model.coulomb):
            pytest.skip("rigid-body comparison only")
        qdd_ref = pin.aba(oracle.model, oracle.data, oracle.q_pin(q), qd, tau)
        assert close(model.forward_dynamics(q, qd, tau), qdd_ref) < 1e-9

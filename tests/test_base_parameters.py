"""Base parameters (generator/base_parameters.py) against Pinocchio's rank and known values."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

import generator
import generator.robots
from conftest import DATA
from generator.base_parameters import base_parameters, base_regressor_function, random_states
from generator.parameters import ParameterError, standard_parameters
from generator.regressor import regressor_functions, stacked

ROBOTS = generator.available()
TEST_ROBOTS = [str(DATA / f) for f in ("prismatic_arm.yaml", "modified_prismatic.yaml",
                                        "pendulum.yaml", "odd_chain.yaml")]


@lru_cache(maxsize=None)
def setup(robot: str):
    chain = generator.read(robot)
    F = regressor_functions(chain)
    return (chain, F, base_parameters(chain, regressor=F["regressor"]),
            base_parameters(chain, friction=True, regressor=F["regressor_friction"]))


@pytest.mark.parametrize("robot", ROBOTS + TEST_ROBOTS)
def test_count_equals_rank_of_stacked_pinocchio_regressors(robot):
    pin = pytest.importorskip("pinocchio")
    from oracle import oracle_from_file
    chain, _, base, _ = setup(robot)
    o = oracle_from_file(generator.robots.resolve(robot))
    rng = np.random.default_rng(77)
    rows = []
    for q, qd, qdd in zip(*random_states(chain, 60, rng)):
        rows.append(np.array(pin.computeJointTorqueRegressor(o.model, o.data, o.q_pin(q), qd, qdd))
                    .reshape(chain.n, 10 * chain.n))
    assert base.count == np.linalg.matrix_rank(np.vstack(rows))   # SVD rank, numpy's tolerance


@pytest.mark.parametrize("robot", ROBOTS + TEST_ROBOTS)
@pytest.mark.parametrize("friction", [False, True])
def test_base_regressor_reproduces_the_regressor(robot, friction):
    """Y_b (K pi) = Y pi at states other than those the base parameters were computed from,
    for the description's parameters and for random ones; Y_b has full column rank."""
    chain, F, base0, basef = setup(robot)
    base = basef if friction else base0
    Y = F["regressor_friction" if friction else "regressor"]
    Yb = base_regressor_function(Y, base)
    states = random_states(chain, 30, np.random.default_rng(123))
    W, Wb = stacked(Y, *states), stacked(Yb, *states)
    rng = np.random.default_rng(4)
    for pi in (standard_parameters(chain, joints=friction), rng.normal(size=W.shape[1])):
        ref = W @ pi
        assert np.max(np.abs(Wb @ base.from_standard(pi) - ref)) <= 1e-10 * max(1.0, np.abs(ref).max())
    assert np.allclose(base.values, base.K @ standard_parameters(chain, joints=friction), rtol=0, atol=0)
    s = np.linalg.svd(Wb / np.linalg.norm(Wb, axis=0), compute_uv=False)
    assert s[-1] > 1e-6 * s[0]
    assert len(set(base.names)) == base.count


def test_known_counts():
    """Closed forms. The planar 2R arm with gravity in its plane (robots/planar2.yaml): its
    closed form depends on the parameters through I2 + m2 lc2^2, I1 + m1 lc1^2 + m2 l1^2,
    m1 lc1 + m2 l1 and m2 lc2 (the Coriolis term m2 l1 lc2 is l1 times the last); a centre of mass
    off the link axis adds one more first moment per link: 6. A pendulum in a vertical plane: 3
    (Izz about the axis, two in-plane first moments). With joint parameters: the armature of
    joint 1 merges into Izz_1 (its axis is fixed in the base), Ia_2 does not; viscous and Coulomb
    friction add 2 per joint: 6 + 1 + 4 = 11 and 3 + 2 = 5."""
    assert (setup("planar2")[2].count, setup("planar2")[3].count) == (6, 11)
    pend = str(DATA / "pendulum.yaml")
    assert (setup(pend)[2].count, setup(pend)[3].count) == (3, 5)


def test_expressions_are_readable_and_match_K():
    chain, _, base, basef = setup("planar2")
    # Frame 1 of the standard DH table sits at the distal end of link 1 (a_1 = 1 m): the masses
    # of both links regroup into the first moment of link 1 with coefficient a_1.
    i = base.names.index("mx_1R")
    assert base.expressions[i] == "mx_1 + m_1 + m_2"
    assert "Ia_1" in basef.expressions[basef.names.index("Izz_1R")]
    for name, expr, row in zip(basef.names, basef.expressions, basef.K):
        assert expr.split(" ")[0] == name.rstrip("R")
        assert sum(1 for c in row if c != 0) == len(expr.split(" ")) // 2 + 1


def test_wrong_regressor_is_rejected():
    chain, F, base, _ = setup("planar2")
    with pytest.raises(ParameterError, match="expected 26"):
        base_parameters(chain, friction=True, regressor=F["regressor"])
    with pytest.raises(ParameterError, match="columns"):
        base_regressor_function(F["regressor_friction"], base)

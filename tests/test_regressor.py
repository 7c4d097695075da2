"""The regressors and parameter-dependent Functions (generator/regressor.py).

References, independent of the regressor path: the numeric derivation's CasADi Functions
(casadi_functions.build_functions, the project's inverse dynamics; evaluated directly, nothing
compiled), a numeric derivation of a chain with other parameters (chain_with_parameters), and
Pinocchio's computeJointTorqueRegressor on the oracle's model (tests/oracle.py).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

import generator
import generator.robots
from conftest import DATA
from generator.casadi_functions import build_functions
from generator.derive import derive
from generator.parameters import (ParameterError, chain_with_parameters, parameter_names,
                                  parameter_units, standard_parameters)
from generator.regressor import evaluate, regressor_functions

ROBOTS = generator.available()
TEST_ROBOTS = [str(DATA / f) for f in ("prismatic_arm.yaml", "modified_prismatic.yaml",
                                        "pendulum.yaml", "odd_chain.yaml")]
TOL = 1e-10
STATES = 8


def close(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@lru_cache(maxsize=None)
def chain(robot: str):
    return generator.read(robot)


@lru_cache(maxsize=None)
def param_functions(robot: str):
    return regressor_functions(chain(robot))


@lru_cache(maxsize=None)
def numeric_functions(robot: str):
    return {k: s.function for k, s in build_functions(derive(chain(robot))).items()}


def states(n: int, seed: int = 3):
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        yield rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)


def test_names_units_and_round_trip():
    c = chain("puma560")
    names = parameter_names(c, joints=True)
    assert names[:10] == ("m_1", "mx_1", "my_1", "mz_1", "Ixx_1", "Ixy_1", "Iyy_1", "Ixz_1",
                          "Iyz_1", "Izz_1")
    assert names[60:63] == ("Ia_1", "fv_1", "fc_1") and len(names) == 78
    assert parameter_units(c)[:5] == ("kg", "kg m", "kg m", "kg m", "kg m^2")
    pi = standard_parameters(c, joints=True)
    back = chain_with_parameters(c, pi)
    for a, b in zip(back.links, c.links):
        assert a.mass == pytest.approx(b.mass, abs=1e-14)
        assert np.allclose(a.com, b.com, atol=1e-14) and np.allclose(a.inertia, b.inertia, atol=1e-14)
    assert np.allclose(standard_parameters(back, joints=True), pi, atol=1e-14, rtol=0)


def test_link_parameters_closed_form():
    """A link with mass 2 kg, com (0.1, 0.2, 0.3), diagonal inertia: parallel-axis theorem."""
    from generator.description import Inertial
    from generator.parameters import link_parameters
    p = link_parameters(Inertial(2.0, (0.1, 0.2, 0.3), (1.0, 0.0, 0.0, 2.0, 0.0, 3.0)))
    # Ixx = 1 + 2 (0.2^2 + 0.3^2), Ixy = -2 * 0.1 * 0.2, Iyy = 2 + 2 (0.1^2 + 0.3^2), ...
    expected = [2.0, 0.2, 0.4, 0.6, 1.26, -0.04, 2.2, -0.06, -0.12, 3.1]
    assert np.allclose(p, expected, atol=1e-15, rtol=0)


def test_bad_parameter_vectors():
    c = chain("planar2")
    with pytest.raises(ParameterError, match=r"shape \(20,\) or \(26,\)"):
        chain_with_parameters(c, np.zeros(7))
    pi = standard_parameters(c)
    pi[0] = -1.0
    with pytest.raises(ParameterError, match="link 1"):
        chain_with_parameters(c, pi)
    pi = standard_parameters(c)
    pi[3] = np.nan
    with pytest.raises(ParameterError, match="mz_1"):
        chain_with_parameters(c, pi)


@pytest.mark.parametrize("robot", ROBOTS + TEST_ROBOTS)
def test_regressor_times_parameters_is_inverse_dynamics(robot):
    """Y pi = the project's inverse dynamics (rigid, and with armature and friction)."""
    c, F, ref = chain(robot), param_functions(robot), numeric_functions(robot)
    pi_f = standard_parameters(c, joints=True)
    arm = np.array([j.armature for j in c.joints])
    fv = np.array([j.viscous for j in c.joints])
    fc = np.array([j.coulomb for j in c.joints])
    for q, qd, qdd in states(c.n):
        tau = evaluate(ref["inverse_dynamics"], q, qd, qdd).ravel()
        rigid = tau - arm * qdd - fv * qd - fc * np.sign(qd)
        Y = evaluate(F["regressor"], q, qd, qdd)
        assert Y.shape == (c.n, 10 * c.n)
        assert close(Y @ pi_f[:10 * c.n], rigid) < TOL
        assert close(evaluate(F["regressor_friction"], q, qd, qdd) @ pi_f, tau) < TOL
        # The parameter-dependent Functions at the description's parameters.
        assert close(evaluate(F["inverse_dynamics"], q, qd, qdd, pi_f).ravel(), tau) < TOL
        for name, args in (("M", (q,)), ("C", (q, qd)), ("G", (q,))):
            assert close(evaluate(F[name], *args, pi_f), evaluate(ref[name], *args)) < TOL, name
        qdd_ref = evaluate(ref["forward_dynamics"], q, qd, tau).ravel()
        assert close(evaluate(F["forward_dynamics"], q, qd, tau, pi_f).ravel(), qdd_ref) < 1e-9


def _perturbed(c, seed=5):
    """Another physically valid parameter set: masses, com and inertias changed."""
    rng = np.random.default_rng(seed)
    links = []
    from generator.description import Inertial
    for link in c.links:
        m = link.mass * rng.uniform(0.7, 1.3) + 0.1
        com = np.array(link.com) + rng.uniform(-0.02, 0.02, 3)
        A = rng.normal(size=(3, 3)) * 0.01
        I = link.tensor() + A @ A.T + 1e-3 * np.eye(3)
        links.append(Inertial(m, tuple(com), (I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2])))
    from dataclasses import replace
    return replace(c, links=tuple(links))


@pytest.mark.parametrize("robot", ["planar2", "puma560", "sawyer", str(DATA / "prismatic_arm.yaml")])
def test_other_parameters_and_slotine_li(robot):
    """With other parameters: Y pi2, M(q, pi2), ... equal a numeric derivation of the perturbed
    chain; the Slotine-Li regressor gives M a + C v + G of that chain."""
    c, F = chain(robot), param_functions(robot)
    c2 = _perturbed(c)
    ref2 = {k: s.function for k, s in build_functions(derive(c2)).items()}
    pi2 = standard_parameters(c2, joints=True)
    rng = np.random.default_rng(11)
    for q, qd, qdd in states(c.n, seed=9):
        v, a = rng.uniform(-2, 2, c.n), rng.uniform(-3, 3, c.n)
        M, C, G = (evaluate(ref2["M"], q), evaluate(ref2["C"], q, qd), evaluate(ref2["G"], q).ravel())
        Ysl = evaluate(F["regressor_slotine_li"], q, qd, v, a)
        assert close(Ysl @ pi2[:10 * c.n], M @ a + C @ v + G) < TOL
        assert close(evaluate(F["regressor_friction"], q, qd, qdd) @ pi2,
                     evaluate(ref2["inverse_dynamics"], q, qd, qdd).ravel()) < TOL
        assert close(evaluate(F["M"], q, pi2), M) < TOL
        assert close(evaluate(F["C"], q, qd, pi2), C) < TOL


def _pinocchio_parameter_map(oracle, n: int) -> np.ndarray:
    """T with pi_pinocchio = T pi_ours: Pinocchio's body inertia of a DH link is the link-frame
    inertia moved by the DH row's fixed post-transform (oracle frame 'link<k>'); for URDF chains
    the frames coincide and T = 1 (then checked to be the identity)."""
    import pinocchio as pin
    T = np.zeros((10 * n, 10 * n))
    for k in range(n):
        name = f"link{k + 1}"
        if oracle.model.existFrame(name) and oracle.model.frames[oracle.model.getFrameId(name)].parentJoint == k + 1:
            X = oracle.model.frames[oracle.model.getFrameId(name)].placement
        else:
            X = pin.SE3.Identity()
        moved = lambda p: X.act(pin.Inertia.FromDynamicParameters(p)).toDynamicParameters()  # noqa: E731
        unit = np.eye(10)
        T[10 * k:10 * k + 10, 10 * k] = moved(unit[0])   # (massless bodies have no com: use m = 1)
        for col in range(1, 10):
            T[10 * k:10 * k + 10, 10 * k + col] = moved(unit[0] + unit[col]) - moved(unit[0])
    return T


@pytest.mark.parametrize("robot", ROBOTS + TEST_ROBOTS)
def test_against_pinocchio_regressor(robot):
    pin = pytest.importorskip("pinocchio")
    from oracle import oracle_from_file
    c, F = chain(robot), param_functions(robot)
    o = oracle_from_file(generator.robots.resolve(robot))
    T = _pinocchio_parameter_map(o, c.n)
    pin_params = np.concatenate([o.model.inertias[j].toDynamicParameters() for j in range(1, c.n + 1)])
    assert close(T @ standard_parameters(c), pin_params) < TOL
    if c.kind == "urdf":       # frames coincide: the parameters and Y themselves agree
        assert np.allclose(T, np.eye(10 * c.n), atol=1e-15, rtol=0)
    for q, qd, qdd in states(c.n, seed=21):
        Yp = np.array(pin.computeJointTorqueRegressor(o.model, o.data, o.q_pin(q), qd, qdd))
        assert close(evaluate(F["regressor"], q, qd, qdd), Yp.reshape(c.n, 10 * c.n) @ T) < TOL

"""The on-demand groups of compiled functions: parameters (regressors, parameter-dependent
dynamics, payload) and derivatives (analytic derivatives, discrete-time steps), through the
Model's call path, against Pinocchio and finite differences."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from generator import joint_law  # noqa: E402
from generator.finite_diff import jacobian  # noqa: E402
from generator.model import Model  # noqa: E402
from oracle import oracle_from_file  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = ["planar2", "puma560", "sawyer"]


def _states(model, count: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (rng.uniform(-1.5, 1.5, model.n), rng.uniform(-1, 1, model.n),
               rng.uniform(-1, 1, model.n))


@pytest.mark.parametrize("name", ROBOTS)
def test_regressors_reproduce_the_dynamics(models, name):
    robot = models(name)
    pi, pj = robot.parameters, robot.joint_parameters
    assert pi.shape == (10 * robot.n,) and len(robot.parameter_names) == 13 * robot.n
    for q, qd, qdd in _states(robot, 6, 1):
        tau = robot.inverse_dynamics(q, qd, qdd)
        joints = joint_law.joint_torque(qdd, qd, robot.armature, robot.viscous, robot.coulomb, np.sign)
        Y = robot.regressor(q, qd, qdd)
        assert Y.shape == (robot.n, 10 * robot.n)
        np.testing.assert_allclose(Y @ pi, tau - joints, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(robot.regressor_friction(q, qd, qdd) @ np.concatenate([pi, pj]),
                                   tau, rtol=1e-10, atol=1e-10)
        v, a = qdd[::-1].copy(), qd * 0.5
        Ysl = robot.regressor_slotine_li(q, qd, v, a)
        np.testing.assert_allclose(Ysl @ pi, robot.M(q) @ a + robot.C(q, qd) @ v + robot.G(q),
                                   rtol=1e-10, atol=1e-10)
        base = robot.base_parameters
        np.testing.assert_allclose(robot.base_regressor(q, qd, qdd) @ base.values, Y @ pi,
                                   rtol=1e-9, atol=1e-9)


def test_base_regressor_has_full_column_rank_and_the_count_of_pinocchio(models):
    robot = models("puma560")
    oracle = oracle_from_file(ROOT / "robots" / "puma560.yaml")
    rows_ours, rows_pin = [], []
    for q, qd, qdd in _states(robot, 40, 2):
        rows_ours.append(robot.base_regressor(q, qd, qdd))
        rows_pin.append(pin.computeJointTorqueRegressor(oracle.model, oracle.data, q, qd, qdd))
    Wb, Wp = np.vstack(rows_ours), np.vstack(rows_pin)
    assert np.linalg.matrix_rank(Wb) == Wb.shape[1] == robot.base_parameters.count
    assert np.linalg.matrix_rank(Wp) == robot.base_parameters.count


def _pin_with_parameters(oracle, pi: np.ndarray):
    model = oracle.model.copy()
    for k in range(model.nv):
        model.inertias[k + 1] = pin.Inertia.FromDynamicParameters(pi[10 * k: 10 * k + 10])
    return model, model.createData()


def test_with_parameters_matches_pinocchio_with_those_inertias(models):
    """Frames coincide for a URDF chain, so Pinocchio's inertias are our link parameters."""
    robot = models("sawyer")
    oracle = oracle_from_file(ROOT / "robots" / "sawyer.yaml")
    rng = np.random.default_rng(3)
    pi = robot.parameters * rng.uniform(0.8, 1.2, robot.parameters.shape)
    other = robot.with_parameters(pi)
    model, data = _pin_with_parameters(oracle, pi)
    for q, qd, qdd in _states(robot, 5, 4):
        M = np.array(pin.crba(model, data, q))
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(other.M(q), M, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(other.C(q, qd), pin.computeCoriolisMatrix(model, data, q, qd),
                                   rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(other.G(q), pin.computeGeneralizedGravity(model, data, q),
                                   rtol=1e-10, atol=1e-10)
        joints = joint_law.joint_torque(qdd, qd, robot.armature, robot.viscous, robot.coulomb, np.sign)
        tau = other.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(tau, pin.rnea(model, data, q, qd, qdd) + joints,
                                   rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(other.forward_dynamics(q, qd, tau), qdd, rtol=1e-8, atol=1e-8)
    same = robot.with_parameters(robot.parameters)
    q = np.linspace(-0.5, 0.5, robot.n)
    np.testing.assert_allclose(same.M(q), robot.M(q), rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="70 or 91"):
        robot.with_parameters(np.ones(3))


def test_with_payload_matches_pinocchio_with_the_payload_on_the_tip(models):
    robot = models("sawyer")
    oracle = oracle_from_file(ROOT / "robots" / "sawyer.yaml")
    mass, com = 1.5, np.array([0.02, -0.01, 0.05])
    inertia = np.diag([0.003, 0.004, 0.002])
    loaded = robot.with_payload(mass, com, inertia)
    model = oracle.model.copy()
    tip = model.frames[oracle.tip_frame_id]
    payload = pin.Inertia(mass, com, inertia)
    model.inertias[tip.parentJoint] = model.inertias[tip.parentJoint] + tip.placement.act(payload)
    data = model.createData()
    for q, qd, qdd in _states(robot, 4, 5):
        np.testing.assert_allclose(loaded.G(q), pin.computeGeneralizedGravity(model, data, q),
                                   rtol=1e-10, atol=1e-10)
        M = np.array(pin.crba(model, data, q))
        np.testing.assert_allclose(loaded.M(q), np.triu(M) + np.triu(M, 1).T, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("name", ["panda", "sawyer"])
def test_derivatives_match_pinocchio(models, name):
    robot = models(name)
    oracle = oracle_from_file(ROOT / "robots" / f"{name}.yaml")
    model = oracle.model.copy()
    model.armature = robot.armature.copy()
    data = model.createData()
    for q, qd, qdd in _states(robot, 5, 6):
        dq, dqd = robot.inverse_dynamics_derivatives(q, qd, qdd)
        pin.computeRNEADerivatives(model, data, q, qd, qdd)
        np.testing.assert_allclose(dq, data.dtau_dq, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(dqd, data.dtau_dv + np.diag(robot.viscous), rtol=1e-9, atol=1e-9)
        tau = robot.inverse_dynamics(q, qd, qdd)
        friction = joint_law.friction(qd, robot.viscous, robot.coulomb, np.sign)
        fdq, fdqd, minv = robot.forward_dynamics_derivatives(q, qd, tau)
        pin.computeABADerivatives(model, data, q, qd, tau - friction)
        Minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        np.testing.assert_allclose(minv, Minv, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(fdq, data.ddq_dq, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(fdqd, data.ddq_dv - Minv @ np.diag(robot.viscous),
                                   rtol=1e-8, atol=1e-8)


def _rk4(robot, q, qd, tau, dt):
    def f(x):
        return np.concatenate([x[robot.n:], robot.forward_dynamics(x[:robot.n], x[robot.n:], tau)])
    x = np.concatenate([q, qd])
    k1 = f(x)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.parametrize("name", ["planar2", "puma560"])
def test_steps_and_their_jacobians(models, name):
    robot = models(name)
    dt = 0.01
    for q, qd, tau in _states(robot, 4, 7):
        tau = tau * 5
        x_next = np.concatenate(robot.step(q, qd, tau, dt))
        np.testing.assert_allclose(x_next, _rk4(robot, q, qd, tau, dt), rtol=1e-11, atol=1e-11)
        qdd = robot.forward_dynamics(q, qd, tau)
        sie = np.concatenate(robot.step(q, qd, tau, dt, method="semi_implicit_euler"))
        np.testing.assert_allclose(sie, np.concatenate([q + dt * (qd + dt * qdd), qd + dt * qdd]),
                                   rtol=1e-12, atol=1e-12)
        for method in ("rk4", "semi_implicit_euler"):
            A, B = robot.step_jacobians(q, qd, tau, dt, method=method)
            n = robot.n

            def state(x, u=tau):
                return np.concatenate(robot.step(x[:n], x[n:], u, dt, method=method))

            x = np.concatenate([q, qd])
            np.testing.assert_allclose(A, jacobian(state, x), rtol=1e-6, atol=1e-7)
            np.testing.assert_allclose(B, jacobian(lambda u: state(x, u), tau), rtol=1e-6, atol=1e-7)
    with pytest.raises(ValueError, match="rk4"):
        robot.step(q, qd, tau, dt, method="euler")


def test_groups_share_the_call_path_batch_and_numpy_forms(models):
    robot = models("planar2")
    rng = np.random.default_rng(8)
    Q, QD, QDD = (rng.uniform(-1, 1, (5, 2)) for _ in range(3))
    Y = robot.regressor.batch(Q, QD, QDD)
    assert Y.shape == (5, 2, 20)
    np.testing.assert_allclose(Y[3], robot.regressor(Q[3], QD[3], QDD[3]), rtol=1e-14, atol=1e-14)
    group = robot.group("derivatives")
    npm = group.numpy_module()
    out = npm.inverse_dynamics_derivatives(Q[0], QD[0], QDD[0])
    for a, b in zip(out, robot.inverse_dynamics_derivatives(Q[0], QD[0], QDD[0])):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    f = robot.casadi("step_rk4_jacobians")
    A = np.array(f(Q[0], QD[0], QDD[0], 0.01)[0])
    np.testing.assert_allclose(A, robot.step_jacobians(Q[0], QD[0], QDD[0], 0.01)[0], rtol=1e-12,
                               atol=1e-12)
    ctypes_path = Model(robot.folder, call_path="ctypes")
    np.testing.assert_allclose(ctypes_path.regressor(Q[0], QD[0], QDD[0]),
                               robot.regressor(Q[0], QD[0], QDD[0]), rtol=1e-14, atol=1e-14)

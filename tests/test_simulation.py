"""The simulated arm: integrator order, limits, noise, payload, velocity-controlled arm.

The speed of the closed loop is measured by bench/controllers.py, not asserted here."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import ComputedTorque, Reference
from controllers.base import Controller
from controllers.experiments import home_configuration
from controllers.references import ConstantReference, JointReference
from controllers.simulation import PlantOptions, SimulationError, TorquePlant, simulate
from controllers.trajectories import JointSample, Quintic


class _Constant(Controller):
    """Sends the same command every tick (torque or velocity); for testing the plant only."""

    space = "joint"

    def __init__(self, robot, value, output="torque"):
        super().__init__(robot)
        self.value = np.asarray(value, dtype=float)
        self.output = output

    def command(self, q, qd, ref):
        return self.value


def _hold(n: int, duration: float) -> ConstantReference:
    return ConstantReference(Reference(joint=JointSample(np.zeros(n), np.zeros(n), np.zeros(n))), duration)


def test_rk4_converges_at_fourth_order(planar2):
    """A passive swing of planar2 (released 0.37 rad from hanging) for 1 s at 100 Hz:
    halving the RK4 step divides the end error by ~16 (measured ratios 16.2 and 16.1;
    bound 14). (A violent swing from q = (0.3, 0.5) is still pre-asymptotic at these steps.)"""
    q0 = np.array([-1.2, 0.3])
    zero = _Constant(planar2, np.zeros(2))

    def end(substeps: int) -> np.ndarray:
        opts = PlantOptions(rate=100.0, substeps=substeps, torque_limits=False)
        res = simulate(planar2, zero, _hold(2, 1.0), q0, options=opts)
        return np.concatenate((res.q[-1], res.qd[-1]))

    exact = end(64)
    errors = [np.linalg.norm(end(s) - exact) for s in (2, 4, 8)]
    assert errors[0] / errors[1] > 14 and errors[1] / errors[2] > 14
    assert errors[2] < 1e-9


def test_torque_limits_clip_and_are_counted(sawyer):
    q0 = home_configuration(sawyer)
    ref = JointReference(sawyer, Quintic(q0, q0 + 0.5, 0.5))
    ctrl = ComputedTorque(sawyer, Kp=2500.0, Kv=100.0)
    limited = simulate(sawyer, ctrl, ref, q0 - 0.1, duration=0.3, options=PlantOptions(rate=500.0))
    free = simulate(sawyer, ctrl, ref, q0 - 0.1, duration=0.3, options=PlantOptions(rate=500.0, torque_limits=False))
    assert np.all(np.abs(limited.command) <= sawyer.effort_limit + 1e-12)
    assert limited.saturated > 0 and free.saturated == 0
    assert np.any(np.abs(free.command) > sawyer.effort_limit)


def test_sensor_noise_is_seeded(sawyer):
    q0 = home_configuration(sawyer)
    ref = JointReference(sawyer, Quintic(q0, q0 + 0.2, 0.5))
    ctrl = ComputedTorque(sawyer, Kp=100.0, Kv=20.0)

    def run(**kw):
        return simulate(sawyer, ctrl, ref, q0, duration=0.5, options=PlantOptions(rate=500.0, **kw))

    a, b, c = run(q_noise=1e-3, qd_noise=1e-2, seed=1), run(q_noise=1e-3, qd_noise=1e-2, seed=1), run(q_noise=1e-3, qd_noise=1e-2, seed=2)
    np.testing.assert_array_equal(a.q, b.q)
    assert np.abs(a.q - c.q).max() > 1e-6
    clean = run()
    assert np.abs(a.command - clean.command).max() > 0.1  # the controller did see the noise


def test_payload_dynamics_match_the_augmented_equation_of_motion(sawyer):
    """The Woodbury solve on forward_dynamics equals (M + m Jv^T Jv) qdd = tau - C qd - G
    - m Jv^T (Jdot_v qd - g), built here from the generated M, C, G, J, Jdot (sawyer declares
    no armature or friction); holding the arm and payload still takes G - m Jv^T g."""
    rng = np.random.default_rng(3)
    m = 1.5
    plant = TorquePlant(sawyer, payload=m)
    g = sawyer.gravity
    for _ in range(3):
        q, qd, tau = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7), rng.uniform(-10, 10, 7)
        Jv, Jdv = sawyer.J(q)[:3], sawyer.Jdot(q, qd)[:3]
        A = sawyer.M(q) + m * Jv.T @ Jv
        b = tau - sawyer.C(q, qd) @ qd - sawyer.G(q) - m * Jv.T @ (Jdv @ qd - g)
        np.testing.assert_allclose(plant.accel(q, qd, tau), np.linalg.solve(A, b), rtol=1e-9, atol=1e-9)
        hold = sawyer.G(q) - m * Jv.T @ g
        np.testing.assert_allclose(plant.accel(q, np.zeros(7), hold), 0.0, atol=1e-9)
    np.testing.assert_array_equal(TorquePlant(sawyer).accel(q, qd, tau), sawyer.forward_dynamics(q, qd, tau))


def test_unmodelled_payload_makes_the_arm_sag(sawyer):
    """A controller with the nominal model holds position exactly without payload and sags
    under an unknown 2 kg (measured 15.4 mm at the tip for computed torque at w = 20 rad/s)."""
    q0 = home_configuration(sawyer)
    ctrl = ComputedTorque(sawyer, Kp=400.0, Kv=40.0)
    ref = ConstantReference(Reference(joint=JointSample(q0, np.zeros(7), np.zeros(7))), 2.0)
    sag = []
    for m in (0.0, 2.0):
        res = simulate(sawyer, ctrl, ref, q0, options=PlantOptions(rate=500.0, payload=m))
        sag.append(np.linalg.norm(res.pose[-1, :3, 3] - res.pose[0, :3, 3]))
    assert sag[0] < 1e-9
    assert 1e-3 < sag[1] < 5e-2


def test_velocity_controlled_arm_ideal_lagged_and_limited(sawyer):
    q0 = home_configuration(sawyer)
    v = np.linspace(-0.5, 0.5, 7)
    T, lag = 0.5, 0.05
    ideal = simulate(sawyer, _Constant(sawyer, v, "velocity"), _hold(7, T), q0,
                     options=PlantOptions(rate=200.0, velocity_loop="ideal"))
    np.testing.assert_allclose(ideal.q, q0 + np.outer(ideal.t, v), atol=1e-12)
    lagged = simulate(sawyer, _Constant(sawyer, v, "velocity"), _hold(7, T), q0,
                      options=PlantOptions(rate=200.0, velocity_loop="ideal", velocity_lag=lag))
    decay = np.exp(-lagged.t / lag)[:, None]
    np.testing.assert_allclose(lagged.qd, v * (1 - decay), atol=1e-12)
    np.testing.assert_allclose(lagged.q, q0 + v * (lagged.t[:, None] - lag * (1 - decay)), atol=1e-12)
    fast = simulate(sawyer, _Constant(sawyer, np.full(7, 10.0), "velocity"), _hold(7, 0.1), q0,
                    options=PlantOptions(rate=100.0, velocity_loop="ideal"))
    np.testing.assert_allclose(fast.command[0], sawyer.velocity_limit)
    assert fast.saturated == len(fast.t)


def test_divergence_is_reported_with_the_time(sawyer):
    bad = _Constant(sawyer, np.full(7, np.nan))
    with pytest.raises(SimulationError, match=r"non-finite at t = 0.0100 s"):
        simulate(sawyer, bad, _hold(7, 0.1), home_configuration(sawyer), options=PlantOptions(rate=100.0, torque_limits=False))


def test_bad_setup_is_rejected(sawyer):
    with pytest.raises(SimulationError, match="rate"):
        PlantOptions(rate=0.0)
    with pytest.raises(SimulationError, match="substeps"):
        PlantOptions(substeps=0)
    with pytest.raises(SimulationError, match="payload"):
        PlantOptions(payload=-1.0)
    with pytest.raises(SimulationError, match=r"expected shape \(7,\)"):
        simulate(sawyer, _Constant(sawyer, np.zeros(7)), _hold(7, 0.1), np.zeros(6))

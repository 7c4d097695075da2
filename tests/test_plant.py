"""The plant's options against independent references: model error against a second
description, extra friction against the generated forward dynamics, delays tick by tick,
and the velocity-controlled arm's inner loop (payload, drift of the open-loop baseline)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from controllers import JointVelocityPD, Reference
from controllers.base import Controller
from controllers.joint_velocity_feedforward import FeedforwardJointVelocity
from controllers.references import ConstantReference
from controllers.simulation import PlantOptions, SimulationError, TorquePlant, simulate
from controllers.trajectories import JointSample

ROBOTS = Path(__file__).resolve().parent.parent / "robots"


def _scaled_planar2(folder: Path, scale: float) -> Path:
    """planar2.yaml with every link mass and inertia multiplied by ``scale`` (coms unchanged)."""
    text = (ROBOTS / "planar2.yaml").read_text()
    text = text.replace("name: planar2", "name: planar2_scaled")
    text = re.sub(r"mass: ([0-9.]+)", lambda m: f"mass: {float(m.group(1)) * scale!r}", text)
    text = re.sub(r"(i[xyz]{2}): ([0-9.e-]+)", lambda m: f"{m.group(1)}: {float(m.group(2)) * scale!r}", text)
    path = folder / "planar2_scaled.yaml"
    path.write_text(text)
    return path


def test_model_error_equals_a_robot_with_scaled_inertia(planar2, models, tmp_path):
    """The plant's model error (rigid-body dynamics x s) is the robot whose link masses and
    inertias are all x s: a second description, generated on its own."""
    options = PlantOptions(model_error=0.2, seed=4)
    s = options.model_scale()
    assert 0.8 <= s <= 1.2 and s != 1.0
    assert PlantOptions(model_error=0.2, seed=4).model_scale() == s            # seeded
    assert PlantOptions(model_error=0.2, seed=5).model_scale() != s
    heavy = models(_scaled_planar2(tmp_path, s))
    plant = TorquePlant(planar2, scale=s)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q, qd, tau = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(plant.accel(q, qd, tau), heavy.forward_dynamics(q, qd, tau), rtol=1e-10, atol=1e-10)


def test_a_plant_model_from_a_second_description(planar2, models, tmp_path):
    """--plant-model FILE: the plant integrates another generated model. With the scaled
    description it is the same closed loop as the model error that draws that scale."""
    from controllers import ComputedTorque

    options = PlantOptions(rate=200.0, model_error=0.2, seed=4)
    path = _scaled_planar2(tmp_path, options.model_scale())
    models(path)
    q0 = np.array([-0.4, 1.6])
    hold = ConstantReference(Reference(joint=JointSample(q0 + 0.1, np.zeros(2), np.zeros(2))), 0.5)
    ctrl = ComputedTorque(planar2, Kp=100.0, Kv=20.0)
    by_error = simulate(planar2, ctrl, hold, q0, options=options)
    by_model = simulate(planar2, ctrl, hold, q0, options=PlantOptions(rate=200.0, plant_model=str(path)))
    np.testing.assert_allclose(by_model.q, by_error.q, atol=1e-10)
    assert np.abs(by_model.q[-1] - (q0 + 0.1)).max() > 1e-3      # the mismatch is felt
    assert f"plant model {path}" in by_model.options.describe("torque")
    with pytest.raises(SimulationError, match="same joints"):
        simulate(planar2, ctrl, hold, q0, options=PlantOptions(plant_model="puma560"))


def test_extra_friction_is_the_generated_dynamics_under_the_friction_torque(planar2):
    plant = TorquePlant(planar2, extra_viscous=0.7, extra_coulomb=0.3)
    rng = np.random.default_rng(1)
    for _ in range(3):
        q, qd, tau = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-20, 20, 2)
        friction = 0.7 * qd + 0.3 * np.sign(qd)
        np.testing.assert_allclose(plant.accel(q, qd, tau), planar2.forward_dynamics(q, qd, tau - friction),
                                   rtol=1e-10, atol=1e-10)


class _Recorder(Controller):
    """Sends tick number k as the command on every joint and records the state it was given."""

    space = "joint"

    def __init__(self, robot, output: str):
        super().__init__(robot)
        self.output = output
        self.seen: list[np.ndarray] = []

    def command(self, q, qd, ref):
        self.seen.append(q.copy())
        return np.full(self.n, 1e-3 * (len(self.seen) - 1))


def _hold(n: int, duration: float) -> ConstantReference:
    return ConstantReference(Reference(joint=JointSample(np.zeros(n), np.zeros(n), np.zeros(n))), duration)


@pytest.mark.parametrize("delay", [0, 3])
def test_command_and_measurement_delays(planar2, delay):
    q0 = np.array([-1.2, 0.3])
    ctrl = _Recorder(planar2, "torque")
    res = simulate(planar2, ctrl, _hold(2, 0.1), q0, options=PlantOptions(rate=100.0, command_delay=delay,
                                                                           measurement_delay=delay, torque_limits=False))
    # The torque applied at tick k is the command of tick k - delay (the first one before that).
    expected = 1e-3 * np.maximum(np.arange(len(res.t)) - delay, 0)
    np.testing.assert_array_equal(res.torque[:, 0], expected)
    seen = np.array(ctrl.seen)
    for k in range(len(res.t)):
        np.testing.assert_array_equal(seen[k], res.q[max(k - delay, 0)])


def test_options_are_validated_and_described():
    with pytest.raises(SimulationError, match="command_delay"):
        PlantOptions(command_delay=-1)
    with pytest.raises(SimulationError, match="model_error"):
        PlantOptions(model_error=1.5)
    with pytest.raises(SimulationError, match="velocity_loop"):
        PlantOptions(velocity_loop="magic")
    with pytest.raises(SimulationError, match="ideal"):
        PlantOptions(velocity_lag=0.1)
    text = PlantOptions(payload=1.0, command_delay=2).describe("velocity")
    assert "payload 1 kg" in text and "velocity loop 10 Hz" in text and "delays 2/0" in text
    assert "model_scale" in PlantOptions(model_error=0.1).as_dict()


def test_the_velocity_controlled_arm_feels_a_payload(planar2):
    """Holding still under an unknown 0.5 kg: the ideal velocity loop does not feel it; the
    inner PI loop sags until its integral carries the load, and that offset stays for the
    open-loop controller, while joint velocity PD brings it back."""
    q0 = np.array([-0.4, 1.6])
    hold = ConstantReference(Reference(joint=JointSample(q0, np.zeros(2), np.zeros(2))), 3.0)
    ff, pd = FeedforwardJointVelocity(planar2), JointVelocityPD(planar2, Kp=10.0)

    def final_offset(ctrl, **kw) -> float:
        res = simulate(planar2, ctrl, hold, q0, options=PlantOptions(rate=500.0, **kw))
        return float(np.abs(res.q[-1] - q0).max())

    assert final_offset(ff, velocity_loop="ideal", payload=0.5) == 0.0
    assert final_offset(ff) < 1e-9                     # exact gravity compensation, no payload
    sag = final_offset(ff, payload=0.5)
    assert sag > 1e-3
    assert final_offset(pd, payload=0.5) < sag / 100.0


def test_the_inner_loop_has_the_documented_bandwidth(planar2):
    """A small velocity step on planar2's elbow at the pose where M12 = 0 (cos q2 =
    -(lc2^2 + I2/m2)/(l1 lc2), so the joints are decoupled to first order): it follows the
    decoupled loop (2 w s + w^2)/(s + w)^2, step response 1 - exp(-w t)(1 - w t) (partial
    fractions), within 2 % of the step (the coupling left by the 0.004 rad the elbow moves)."""
    q2 = np.arccos(-(0.25 + 0.08343333333333335) / 0.5)
    q0 = np.array([-np.pi / 2, q2])
    assert abs(planar2.M(q0)[0, 1]) < 1e-12
    v = np.array([0.0, 0.02])

    class _Step(FeedforwardJointVelocity):
        def command(self, q, qd, ref):
            return v

    bw = 5.0
    w = 2 * np.pi * bw
    res = simulate(planar2, _Step(planar2), _hold(2, 0.2), q0, options=PlantOptions(rate=1000.0, velocity_bandwidth=bw))
    closed_form = v[1] * (1.0 - np.exp(-w * res.t) * (1.0 - w * res.t))
    assert np.abs(res.qd[:, 1] - closed_form).max() < 0.02 * v[1]

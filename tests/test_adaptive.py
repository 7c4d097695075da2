"""Adaptive computed torque (Slotine-Li): the law against M, C, G, the Lyapunov function along a
run, tracking under an unmodelled payload, the mass projection, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.adaptive import AdaptiveComputedTorque
from controllers.base import ControllerError, GainError, Reference
from controllers.experiments import Gains, home_configuration, make_controller, make_reference, make_trajectory
from controllers.experiments.adaptation import error_summary, main as adaptation_main, run_adaptation
from controllers.simulation import PlantOptions, simulate
from controllers.trajectories.base import JointSample

RATE = 500.0


def _controller(robot, adaptation=2.0, **kw):
    return AdaptiveComputedTorque(robot, Lambda=15.0, K_D=np.diag([3.0, 1.5]), adaptation=adaptation,
                                  period=1.0 / RATE, **kw)


def test_torque_is_slotine_li_law_on_m_c_g(planar2):
    """tau = M a + C v + G + K_D r with M, C, G from the model's own functions (not the regressor)."""
    rng = np.random.default_rng(3)
    c = _controller(planar2)
    for _ in range(5):
        q, qd = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        d = JointSample(rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2))
        c.reset()
        tau = c.command(q, qd, Reference(joint=d))
        v = d.qd + 15.0 * (d.q - q)
        a = d.qdd + 15.0 * (d.qd - qd)
        expected = planar2.M(q) @ a + planar2.C(q, qd) @ v + planar2.G(q) + np.diag([3.0, 1.5]) @ (v - qd)
        np.testing.assert_allclose(tau, expected, rtol=1e-10, atol=1e-10)


def test_lyapunov_function_does_not_grow(planar2):
    """V = 1/2 r^T M_true r + 1/2 (pi_hat - pi)^T Gamma (pi_hat - pi) along a run with a 0.5 kg
    unmodelled payload: Vdot = -r^T K_D r in continuous time (the skew-symmetry of Mdot - 2C),
    so V may rise only by the discretisation (measured: +0.8 % at 500 Hz, +0.08 % at 2 kHz,
    +0.009 % at 8 kHz) and falls by the integral of r^T K_D r (the parameters in directions the
    circle does not excite keep their error). A wrong sign in the update makes V grow."""
    rate = 2000.0
    q0 = home_configuration(planar2)
    ref = make_reference(planar2, make_trajectory("circle", planar2, q0, time_scale=0.3), q0, rate)
    c = AdaptiveComputedTorque(planar2, Lambda=15.0, K_D=np.diag([3.0, 1.5]), adaptation=2.0, period=1.0 / rate)
    res = simulate(planar2, c, ref, q0, options=PlantOptions(rate=rate, payload=0.5))
    true = planar2.with_payload(0.5, np.zeros(3))
    pi = np.asarray(true.pi)[:20]
    used = np.vstack([c.initial[None, :], c.history[:-1]])
    V = []
    for k in range(len(res.t)):
        r = res.qd_desired[k] + 15.0 * (res.q_desired[k] - res.q[k]) - res.qd[k]
        p = used[k] - pi
        V.append(0.5 * r @ (true.M(res.q[k]) + np.diag(planar2.armature)) @ r + 0.5 * p @ (p / 2.0))
    V = np.array(V)
    assert V[0] > 0
    assert np.max(V) <= V[0] * (1 + 2e-3), np.max(V) / V[0]
    assert V[-1] < 0.9 * V[0]


def test_beats_computed_torque_under_payload(planar2):
    """planar2 on its circle with an unmodelled 1 kg payload: plain computed torque keeps a
    steady error of centimetres, the adaptive controller tracks to well under a millimetre
    after its transient."""
    run = run_adaptation(planar2, "circle", payload=1.0, options=PlantOptions(rate=RATE))
    plain, adaptive = error_summary(run.plain.result), error_summary(run.adaptive.result)
    assert plain["rms_position_error_last_half"] > 0.01                       # measured 3.2 cm
    assert adaptive["rms_position_error_last_half"] < 1e-3 * 0.1              # measured ~0.02 mm
    assert adaptive["rms_position_error_all"] < 0.1 * plain["rms_position_error_all"]
    g = np.linalg.norm(run.gravity_error, axis=1)
    assert g[-1] < 0.01 * g[0]                                                # the gravity torque is learnt
    assert run.estimates.shape == (len(run.adaptive.result.t), 20)


def test_sawyer_circle_payload_below_one_millimetre(sawyer):
    """The experiment of the README: Sawyer's circle, 1 kg unmodelled payload, 1 kHz, default gains."""
    q0 = home_configuration(sawyer)
    ref = make_reference(sawyer, make_trajectory("circle", sawyer, q0), q0, 1000.0)
    c = make_controller("adaptive_computed_torque", sawyer, q0, rate=1000.0)
    res = simulate(sawyer, c, ref, q0, duration=ref.duration + 1.0, options=PlantOptions(rate=1000.0, payload=1.0))
    e = error_summary(res)
    assert e["rms_position_error_all"] < 1e-3          # measured 0.077 mm
    assert e["rms_position_error_last_half"] < 1e-4    # measured 0.010 mm


def test_mass_projection(planar2):
    """Starting from masses of 0.01 kg with a floor of 0.05 kg, no mass estimate goes below it."""
    init = np.array(planar2.parameters, dtype=float)
    init[0::10] = 0.01
    c = _controller(planar2, adaptation=50.0, initial=init, mass_floor=0.05)
    q0 = home_configuration(planar2)
    ref = make_reference(planar2, make_trajectory("circle", planar2, q0, time_scale=0.2), q0, RATE)
    simulate(planar2, c, ref, q0, options=PlantOptions(rate=RATE))
    assert np.min(c.history[:, 0::10]) >= 0.05
    free = _controller(planar2, adaptation=50.0, initial=init, mass_floor=None)
    simulate(planar2, free, ref, q0, options=PlantOptions(rate=RATE))
    assert np.min(free.history[:, 0::10]) < 0.05      # without it the estimate does go there


def test_reset_and_history(planar2):
    c = _controller(planar2)
    d = JointSample(np.array([0.3, 0.2]), np.zeros(2), np.zeros(2))
    c.command(np.zeros(2), np.zeros(2), Reference(joint=d))
    assert c.history.shape == (1, 20) and not np.allclose(c.pi_hat, c.initial)
    c.reset()
    assert c.history.shape == (0, 20) and np.array_equal(c.pi_hat, c.initial)


def test_bad_input(planar2):
    with pytest.raises(GainError, match="adaptation"):
        _controller(planar2, adaptation=np.ones(7))
    with pytest.raises(GainError, match="adaptation"):
        _controller(planar2, adaptation=-1.0)
    with pytest.raises(ControllerError, match="initial"):
        _controller(planar2, initial=np.ones(3))
    with pytest.raises(ControllerError, match="period"):
        AdaptiveComputedTorque(planar2, 1.0, 1.0, 1.0, period=0.0)
    with pytest.raises(ControllerError, match="adaptation gain applies"):
        make_controller("computed_torque", planar2, gains=Gains(adaptation=1.0))
    with pytest.raises(ControllerError, match="--kv is a rate"):
        make_controller("adaptive_computed_torque", planar2, gains=Gains(Kv=[1.0, 2.0, 3.0]))


def test_track_and_experiment_commands(tmp_path):
    import cli

    assert cli.main(["track", "planar2", "--controller", "adaptive_computed_torque", "--trajectory", "circle",
                     "--rate", "200", "--payload", "0.5", "--kp", "10", "--out", str(tmp_path / "t")]) == 0
    assert (tmp_path / "t" / "metrics.json").is_file()
    assert adaptation_main(["planar2", "--rate", "200", "--payload", "0.5", "--out", str(tmp_path / "a")]) == 0
    for name in ("adaptation.png", "metrics.json", "series.npz"):
        assert (tmp_path / "a" / name).is_file()
    assert adaptation_main(["planar2", "--adaptation", "1,2", "--out", str(tmp_path / "b")]) == 2


@pytest.mark.parametrize("argv, message", [
    (["--rate", "1e9"], "--rate: must be > 0 and <= 10000, got 1e9"),
    (["--rate", "0"], "--rate: must be > 0"),
    (["--rate", "nan"], "--rate: must be > 0"),
    (["--payload", "-1"], "--payload: must be >= 0 and <= 10000"),
    (["--payload", "1e300"], "--payload: must be >= 0 and <= 10000"),
    (["--payload", "heavy"], "--payload: expected a number")])
def test_adaptation_options_are_bounded(argv, message, capsys):
    """--rate 1e9 asked for 149 GiB of per-tick arrays (a NumPy MemoryError traceback), --payload
    was unbounded: both are bounded numbers now, a one-line usage error naming the option before
    any robot is loaded."""
    with pytest.raises(SystemExit) as info:
        adaptation_main(["planar2", *argv])
    assert info.value.code == 2 and message in capsys.readouterr().err


def test_identified_experiment_options_are_checked(capsys):
    """An unknown trajectory was found only after the identification experiment had run, and a
    negative seed reached NumPy: both are usage errors up front."""
    from controllers.experiments.identified import main as identified_main
    for argv, message in ((["--trajectory", "spiral"], "--trajectory: invalid choice"),
                          (["--seed", "-3"], "--seed: must be a whole number >= 0")):
        with pytest.raises(SystemExit) as info:
            identified_main(["planar2", *argv])
        assert info.value.code == 2 and message in capsys.readouterr().err

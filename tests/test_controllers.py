"""Controllers on the generated models: closed-loop error dynamics, gains, singularities, model protocol.

All closed loops run on ``generator.load`` models (planar2 and sawyer) in the simulator of
controllers.simulation; bounds were measured and are stated with their margin.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
import pytest

from controllers import (ComputedTorque, FeedforwardJointVelocity, GainError, JointVelocityPD, MissingReferenceError,
                         PDGravity, Reference, ResolvedAcceleration, WorkspaceVelocity)
from controllers.base import MODEL_MEMBERS, ControllerError, JointTerms, RobotModel, model_evaluator, require_model
from controllers.experiments import CONTROLLERS, home_configuration, make_controller, make_reference, make_trajectory, run_demo
from controllers.references import ConstantReference, JointReference
from controllers.se3 import adjoint, se3_inverse, se3_log, so3_exp
from controllers.simulation import PlantOptions, simulate
from controllers.trajectories import JointSample, Quintic, TaskSample

EXACT = PlantOptions(rate=1000.0, torque_limits=False)


def _critically_damped(t: np.ndarray, e0: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Solution of edd + 2 w edot + w^2 e = 0 with e(0) = e0, edot(0) = 0."""
    return e0 * (1.0 + w * t[:, None]) * np.exp(-w * t[:, None])


@pytest.mark.parametrize("robot_name", ["planar2", "sawyer"])
def test_computed_torque_gives_linear_error_dynamics(models, robot_name):
    """With an exact model, e = q_d - q obeys edd + Kv edot + Kp e = 0 on a moving reference.

    Per-joint natural frequencies w_i (Kp = w^2, Kv = 2 w): each joint error must follow
    (1 + w t) exp(-w t) e0 whatever the coupling in M. Measured deviation at 1 kHz:
    2.9e-3 of |e0| (planar2), 4.2e-3 (sawyer), from holding the torque over each period;
    bound 1e-2. Final error measured 7e-5 and 9e-5 rad against 6e-5 for the slowest
    joint's analytic decay; bound twice the analytic value.
    """
    robot = models(robot_name)
    q0 = home_configuration(robot)
    n = robot.n
    w = np.linspace(6.0, 14.0, n)
    ctrl = ComputedTorque(robot, Kp=w ** 2, Kv=2 * w)
    traj = Quintic(q0, q0 + 0.4, duration=1.5)
    e0 = 0.05 * np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    res = simulate(robot, ctrl, JointReference(robot, traj), q0 - e0, duration=1.5, options=EXACT)
    e = res.q_desired - res.q
    deviation = np.abs(e - _critically_damped(res.t, e0, w)).max()
    assert deviation < 1e-2 * 0.05
    # The decay rate itself: after 1.5 s the slowest joint has decayed by (1 + 9) e^-9.
    assert np.abs(e[-1]).max() < 2 * 0.05 * 10 * np.exp(-9.0)


def test_coriolis_variants_on_sawyer(sawyer):
    """On a fast move (0.6-1 rad per joint in 1 s) from an initial error of 0.02 rad:

    - "actual" follows the linear error dynamics up to the zero-order hold of
      the torque, which grows with the reference's jerk: measured 0.050 of |e0|;
    - "desired" (MLS form, C(q, qd) qd_d) keeps a residual M^-1 C edot: measured 0.13;
    - "none" leaves -M^-1 C qd, a disturbance of the speed squared: measured 8.7.
    All three settle once the reference rests (measured final errors <= 1.4e-7 rad).
    """
    q0 = home_configuration(sawyer)
    traj = Quintic(q0, q0 + np.array([0.8, -0.6, 0.8, 0.8, -0.8, 0.8, 1.0]), duration=1.0)
    e0 = np.full(7, 0.02)
    dev = {}
    for variant in ("actual", "desired", "none"):
        ctrl = ComputedTorque(sawyer, Kp=100.0, Kv=20.0, coriolis=variant)
        res = simulate(sawyer, ctrl, JointReference(sawyer, traj), q0 - e0, duration=2.5, options=EXACT)
        e = res.q_desired - res.q
        dev[variant] = np.abs(e - _critically_damped(res.t, e0, np.full(7, 10.0))).max() / 0.02
        assert np.abs(e[-1]).max() < 1e-5
    assert dev["actual"] < 0.1
    assert dev["actual"] < dev["desired"] < 0.3
    assert dev["none"] > 10 * dev["desired"]


def test_resolved_acceleration_moves_planar2_tip_on_a_straight_line(planar2):
    """Task-space feedback moves the tip on a straight line (within 1 mm; measured
    0.19 mm at 1 kHz), joint-space feedback on a curve (measured 0.18 m off the line)."""
    task = run_demo(planar2, "task")
    joint = run_demo(planar2, "joint")
    assert task.max_line_deviation < 1e-3
    assert joint.max_line_deviation > 0.05
    assert task.final_error < 1e-4 and joint.final_error < 1e-4
    assert np.linalg.norm(task.goal - task.start) > 1.0  # a long move, not a trivial one


def test_resolved_acceleration_task_error_dynamics_on_sawyer(sawyer):
    """From a tip 2 cm off a still target, the position error of resolved acceleration on the
    7-joint arm decays as (1 + w t) exp(-w t) along a straight line. Measured deviation
    1.2e-3 of the offset at 1 kHz; bound 1e-2. Joint speeds at the end: measured 5e-5 rad/s."""
    q0 = home_configuration(sawyer)
    g0 = sawyer.fk(q0)
    target = g0.copy()
    offset = np.array([0.02, -0.01, 0.015])
    target[:3, 3] += offset
    w = 8.0
    ctrl = ResolvedAcceleration(sawyer, Kp=w * w, Kv=2 * w, posture_gain=4.0, q_rest=q0)
    ref = ConstantReference(Reference(task=TaskSample(target, np.zeros(6), np.zeros(6))), 1.5)
    res = simulate(sawyer, ctrl, ref, q0, options=EXACT)
    e = target[:3, 3] - res.pose[:, :3, 3]
    expected = _critically_damped(res.t, offset, np.full(3, w))
    assert np.abs(e - expected).max() < 1e-2 * np.linalg.norm(offset)
    assert np.abs(res.qd[-1]).max() < 1e-3  # the self-motion is damped out too


def test_workspace_velocity_pure_rotation_error_commands_no_translation(sawyer):
    """xi = log(g^-1 g_d) used in our J's form: a pure orientation error moves the tip
    origin nowhere (J qd = [0; Kw w]), whereas the MLS spatial twist of the same error fed
    to J would translate the tip by (Kw - 0) p x w."""
    q = home_configuration(sawyer)
    g = sawyer.fk(q)
    gd = g.copy()
    gd[:3, :3] = so3_exp(np.array([0.05, -0.03, 0.04])) @ g[:3, :3]
    ctrl = WorkspaceVelocity(sawyer, Kp=[2.0, 2.0, 2.0, 5.0, 5.0, 5.0])
    qd = ctrl.command(q, np.zeros(7), Reference(task=TaskSample(gd, np.zeros(6), np.zeros(6))))
    V = sawyer.J(q) @ qd
    np.testing.assert_allclose(V[:3], 0.0, atol=1e-12)
    np.testing.assert_allclose(V[3:], 5.0 * np.array([0.05, -0.03, 0.04]), atol=1e-10)
    xi_s = adjoint(g) @ se3_log(se3_inverse(g) @ gd)  # the spatial twist, misread as [pdot; w]
    assert np.linalg.norm(xi_s[:3]) > 0.01


def test_workspace_velocity_feedforward_is_moved_to_the_current_tip(sawyer):
    """V_d is a twist at the desired tip; at a displaced current tip the same rigid motion
    has pdot = pdot_d + w_d x (p - p_d)."""
    q = home_configuration(sawyer)
    g = sawyer.fk(q)
    gd = g.copy()
    gd[:3, 3] += [0.01, 0.0, 0.0]
    Vd = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
    ctrl = WorkspaceVelocity(sawyer, Kp=1e-9)  # feed-forward only
    V = sawyer.J(q) @ ctrl.command(q, np.zeros(7), Reference(task=TaskSample(gd, Vd, np.zeros(6))))
    np.testing.assert_allclose(V, [0.0, -0.003, 0.0, 0.0, 0.0, 0.3], atol=1e-9)


def test_outputs_stay_bounded_and_finite_at_singularities(planar2, sawyer):
    """planar2 stretched out (q2 = 0) reaching for a point 3 m away, and sawyer at q = 0
    (J of rank 4): damped least squares keeps every command finite and bounded by
    ||J^+|| <= 20 times the task command, where plain pinv grows without bound."""
    q = np.array([0.3, 0.0])
    far = np.eye(4)
    far[:3, 3] = [3.0, 3.0, 0.0]
    ref_far = Reference(task=TaskSample(far, np.zeros(6), np.zeros(6)))
    ra = ResolvedAcceleration(planar2, Kp=100.0, Kv=20.0)
    tau = ra.command(q, np.zeros(2), ref_far)
    M = planar2.M(q)
    a_max = 100.0 * np.linalg.norm(far[:2, 3] - planar2.fk(q)[:2, 3])
    assert np.all(np.isfinite(tau))
    assert np.linalg.norm(tau - planar2.G(q)) <= np.linalg.norm(M, 2) * 20.0 * a_max
    qd = WorkspaceVelocity(planar2, Kp=10.0).command(q + [0.0, 1e-9], np.zeros(2), ref_far)
    assert np.all(np.isfinite(qd)) and np.linalg.norm(qd) <= 20.0 * 10.0 * 3.5
    J = planar2.J(q + [0.0, 1e-9])[:2]
    assert np.linalg.norm(np.linalg.pinv(J), 2) > 1e8  # what damping protects against

    qs = np.zeros(7)
    g = sawyer.fk(qs)
    gd = g.copy()
    gd[:3, 3] += [0.05, 0.05, 0.05]
    gd[:3, :3] = so3_exp(np.array([0.1, 0.2, 0.0])) @ g[:3, :3]
    ref = Reference(task=TaskSample(gd, np.zeros(6), np.zeros(6)))
    for ctrl in (ResolvedAcceleration(sawyer, Kp=100.0, Kv=20.0), WorkspaceVelocity(sawyer, Kp=10.0)):
        out = ctrl.command(qs, np.zeros(7), ref)
        assert np.all(np.isfinite(out)) and np.linalg.norm(out) < 1e4

    # And in closed loop: pushing planar2 to the unreachable point ends stretched, finite.
    res = simulate(planar2, ra, ConstantReference(ref_far, 2.0), np.array([0.3, 0.5]), options=EXACT)
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.command))
    assert abs(np.linalg.norm(res.pose[-1, :2, 3]) - 2.0) < 1e-2  # at full reach


@pytest.mark.parametrize("build, message", [
    (lambda r: ComputedTorque(r, Kp=[1.0, 2.0, 3.0], Kv=1.0), r"Kp: expected a scalar, a vector of 7 or a 7x7 matrix, got shape \(3,\)"),
    (lambda r: ComputedTorque(r, Kp=100.0, Kv=np.ones((7, 6))), r"Kv: .* got shape \(7, 6\)"),
    (lambda r: ComputedTorque(r, Kp=-1.0, Kv=1.0), r"Kp: must be positive definite, but has eigenvalue -1"),
    (lambda r: ComputedTorque(r, Kp=[1, 1, 1, 0, 1, 1, 1], Kv=1.0), r"Kp: must be positive definite, but has eigenvalue 0"),
    (lambda r: ComputedTorque(r, Kp=np.triu(np.ones((7, 7))), Kv=1.0), r"Kp: a gain matrix must be symmetric"),
    (lambda r: ComputedTorque(r, Kp=float("nan"), Kv=1.0), r"Kp: values must be finite"),
    (lambda r: ComputedTorque(r, Kp=1.0, Kv=1.0, coriolis="half"), r"coriolis: expected one of actual, desired, none"),
    (lambda r: PDGravity(r, Kp=10.0, Kv=np.diag([1, 1, 1, 1, 1, 1, -1.0])), r"Kv: must be positive definite"),
    (lambda r: JointVelocityPD(r, Kp=5.0, Kv=1.0), r"Kv: every eigenvalue must be < 1, but the largest is 1"),
    (lambda r: JointVelocityPD(r, Kp=5.0, Kv=-0.1), r"Kv: must be positive semidefinite"),
    (lambda r: ResolvedAcceleration(r, Kp=np.ones(3), Kv=1.0), r"Kp: expected a scalar, a vector of 6 or a 6x6"),
    (lambda r: ResolvedAcceleration(r, Kp=1.0, Kv=1.0, rows=(0, 1, 7)), r"rows: expected distinct indices in 0..5"),
    (lambda r: ResolvedAcceleration(r, Kp=1.0, Kv=1.0, posture_gain=1.0), r"posture_gain > 0 needs q_rest"),
    (lambda r: WorkspaceVelocity(r, Kp=np.eye(6) - 2 * np.eye(6)), r"Kp: must be positive definite"),
    (lambda r: WorkspaceVelocity(r, Kp=1.0, posture_gain=1.0, q_rest=np.zeros(3)), r"q_rest: expected shape \(7,\)"),
])
def test_bad_gains_are_rejected_with_a_clear_message(sawyer, build, message):
    with pytest.raises(ControllerError, match=message):
        build(sawyer)


def test_gain_errors_are_value_errors_and_gains_have_three_forms(sawyer):
    with pytest.raises(ValueError):
        ComputedTorque(sawyer, Kp=0.0, Kv=1.0)
    assert issubclass(GainError, ControllerError)
    K = np.diag(np.arange(1.0, 8.0))
    for Kp in (3.0, np.full(7, 3.0), 3.0 * np.eye(7)):
        np.testing.assert_array_equal(ComputedTorque(sawyer, Kp=Kp, Kv=1.0).Kp, 3.0 * np.eye(7))
    full = K + 0.1 * (np.ones((7, 7)) - np.eye(7))
    np.testing.assert_array_equal(ComputedTorque(sawyer, Kp=full, Kv=1.0).Kp, full)


def test_missing_reference_part_names_the_fix(sawyer):
    q = home_configuration(sawyer)
    task_only = Reference(task=TaskSample(sawyer.fk(q), np.zeros(6), np.zeros(6)))
    with pytest.raises(MissingReferenceError, match="joint_trajectory_from_task"):
        ComputedTorque(sawyer, Kp=1.0, Kv=1.0).command(q, np.zeros(7), task_only)
    joint_only = Reference(joint=JointSample(q, np.zeros(7), np.zeros(7)))
    with pytest.raises(MissingReferenceError, match="JointReference"):
        WorkspaceVelocity(sawyer, Kp=1.0).command(q, np.zeros(7), joint_only)


_FIELDS = ("M", "C", "G", "J", "Jdot", "T")
_Terms = namedtuple("_Terms", _FIELDS)


class _Model:
    """A complete RobotModel built from the generated model's separate functions, whose fused
    ``all`` returns a plain tuple or a named tuple (M, C, G, J, Jdot, T): exercises both forms."""

    def __init__(self, robot, named: bool, drop: str | None = None):
        for member in MODEL_MEMBERS:
            if member not in ("all", drop):
                setattr(self, member, getattr(robot, member))
        self._named = named

    def all(self, q, qd):
        terms = (self.M(q), self.C(q, qd), self.G(q), self.J(q), self.Jdot(q, qd), self.fk(q))
        return _Terms(*terms) if self._named else terms


def test_a_loaded_model_satisfies_the_protocol(sawyer, planar2):
    assert isinstance(sawyer, RobotModel) and isinstance(planar2, RobotModel)
    assert require_model(sawyer) is sawyer


@pytest.mark.parametrize("member", ["gravity", "armature", "all", "effort_limit"])
def test_a_model_lacking_a_member_fails_loudly(sawyer, member):
    incomplete = _Partial(sawyer, drop=member)
    assert not isinstance(incomplete, RobotModel)
    with pytest.raises(ControllerError, match=f"lacks {member} "):
        ComputedTorque(incomplete, Kp=1.0, Kv=1.0)


class _Partial:
    """Every member of the generated model but ``drop``."""

    def __init__(self, robot, drop: str):
        for member in MODEL_MEMBERS:
            if member != drop:
                setattr(self, member, getattr(robot, member))


@pytest.mark.parametrize("named", [False, True])
def test_fused_call_as_tuple_or_named_tuple_agrees_with_separate_calls(sawyer, named):
    double = _Model(sawyer, named=named)
    assert isinstance(double, RobotModel)
    q0 = home_configuration(sawyer)
    ref = make_reference(sawyer, make_trajectory("circle", sawyer, q0), q0, 100.0).at(2.0)
    q, qd = ref.joint.q + 0.01, ref.joint.qd + 0.02
    for name in CONTROLLERS:
        np.testing.assert_allclose(make_controller(name, sawyer, q0).command(q, qd, ref),
                                   make_controller(name, double, q0).command(q, qd, ref), rtol=1e-12, atol=1e-12)
    M, g = model_evaluator(double, ("M", "fk"))(q, qd)
    np.testing.assert_array_equal(M, sawyer.M(q))
    np.testing.assert_array_equal(g, sawyer.fk(q))


def test_joint_terms_use_the_joint_law():
    class _Friction:
        pass

    robot = _Friction()
    for member in MODEL_MEMBERS:
        setattr(robot, member, lambda *args: None)   # present; JointTerms calls none of them
    robot.name, robot.n = "double", 2
    robot.armature, robot.viscous, robot.coulomb = np.array([0.1, 0.2]), np.array([1.0, 2.0]), np.array([3.0, 4.0])
    terms = JointTerms(robot)
    qdd, qd, direction = np.array([1.0, -1.0]), np.array([0.5, 0.5]), np.array([-1.0, 1.0])
    # armature * qdd + viscous * qd + coulomb * sign(direction), written out
    np.testing.assert_allclose(terms.torque(qdd, qd, direction), [0.1 + 0.5 - 3.0, -0.2 + 1.0 + 4.0])
    np.testing.assert_allclose(terms.torque(qdd, qd), [0.1 + 0.5 + 3.0, -0.2 + 1.0 + 4.0])


def test_feedforward_ignores_the_state(sawyer):
    q = home_configuration(sawyer)
    ref = Reference(joint=JointSample(q, np.arange(7.0), np.zeros(7)))
    np.testing.assert_array_equal(FeedforwardJointVelocity(sawyer).command(q + 1.0, np.ones(7), ref), np.arange(7.0))


def test_the_as_printed_law_is_positive_feedback_and_diverges(sawyer):
    """e = q_d - q fed back as -Kv edot - Kp e (the MLS form with the other error sign): the
    error obeys edd - Kv edot - Kp e = 0, which grows as exp(r t) with r = (Kv + sqrt(Kv^2 +
    4 Kp)) / 2 = 48.28 /s for Kp 400, Kv 40 (fitted at 1 kHz: 47.4 /s). On sawyer's circle the
    run is stopped (joint error > 1 rad) at t = 0.30 s, measured (0.31 s with torque limits);
    the MLS form with its own error sign tracks."""
    from controllers.experiments import run_tracking

    options = PlantOptions(rate=1000.0, torque_limits=False)
    bad = run_tracking(sawyer, "computed_torque_as_printed", "circle", options, time_scale=0.2)
    assert bad.metrics["diverged_at"] is not None and bad.metrics["diverged_at"] < 1.0
    e = np.abs(bad.result.q_desired - bad.result.q).max(axis=1)
    sel = (e > 1e-4) & (e < 1e-1)
    rate = np.polyfit(bad.result.t[sel], np.log(e[sel]), 1)[0]
    assert abs(rate - (40.0 + np.sqrt(1600.0 + 1600.0)) / 2.0) < 0.05 * 48.28, rate
    good = run_tracking(sawyer, "computed_torque_mls", "circle", options, time_scale=0.2)
    assert good.metrics["diverged_at"] is None and good.metrics["max_position_error"] < 1e-4


def test_workspace_velocity_frames(sawyer):
    """The three error frames agree for a scalar gain and differ for a non-uniform one
    (a translation-only body gain acts along tip axes, a spatial one mixes in w x p)."""
    q0 = home_configuration(sawyer)
    g0 = sawyer.fk(q0)
    target = g0.copy()
    target[:3, :3] = g0[:3, :3] @ so3_exp(np.array([0.05, -0.03, 0.02]))
    target[:3, 3] += [0.01, -0.02, 0.015]
    ref = Reference(task=TaskSample(target, np.zeros(6), np.zeros(6)))
    cmd = {f: WorkspaceVelocity(sawyer, Kp=2.0, frame=f).command(q0, np.zeros(7), ref) for f in ("tip", "spatial", "body")}
    np.testing.assert_allclose(cmd["spatial"], cmd["tip"], atol=1e-12)
    np.testing.assert_allclose(cmd["body"], cmd["tip"], atol=1e-12)
    K = [0.08, 1.2, 0.04, 0.2, 0.2, 0.2]
    J = sawyer.J(q0)
    xi_b = se3_log(se3_inverse(g0) @ target)
    R, p = g0[:3, :3], g0[:3, 3]
    body = J @ WorkspaceVelocity(sawyer, Kp=K, frame="body").command(q0, np.zeros(7), ref)
    np.testing.assert_allclose(body, np.concatenate([R @ (np.array(K[:3]) * xi_b[:3]), R @ (np.array(K[3:]) * xi_b[3:])]),
                               atol=1e-9)
    xi_s = adjoint(g0) @ xi_b
    U_s = np.array(K) * xi_s
    spatial = J @ WorkspaceVelocity(sawyer, Kp=K, frame="spatial").command(q0, np.zeros(7), ref)
    np.testing.assert_allclose(spatial, np.concatenate([U_s[:3] + np.cross(U_s[3:], p), U_s[3:]]), atol=1e-9)
    assert np.abs(spatial - body).max() > 1e-3
    with pytest.raises(ControllerError, match="frame"):
        WorkspaceVelocity(sawyer, Kp=1.0, frame="world")

"""The compiled task-space laws (the model's "task" group) against the NumPy path of the controllers.

ResolvedAcceleration and WorkspaceVelocity run one compiled call a tick on generated models
(controllers/compiled_task.py, generator/task_space.py); ``compiled=False`` keeps the NumPy path,
which composes the model's M, C, G, J, Jdot, fk with controllers/se3.py and
controllers/linalg.py. The two must agree to rounding at random states, near and at singular
configurations (the damped pseudo-inverse), and for pose errors near rotation angles 0 and pi.
The SE(3) error expressions are checked against controllers/se3.py and against their definition
(exp of the rotation vector gives back R_d R^T).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from controllers import Reference, ResolvedAcceleration, WorkspaceVelocity
from controllers.base import ControllerError
from controllers.compiled_task import DampedLaw
from controllers.linalg import damping
from controllers.se3 import error_twist, pose_error, se3_inverse, se3_log, so3_exp
from controllers.trajectories import TaskSample
from generator import task_space

# Differences relative to the largest output. Observed worst: 8.7e-13 (puma560, sawyer 4.3e-13).
RTOL = 1.5e-12

# Rotation angles [rad] of the desired pose relative to the current one: every branch of the
# SE(3) log (series below 1e-6, axis from the symmetric part above 3 pi/4) and its edges.
ANGLES = (0.0, 1e-12, 1e-7, 1e-6 - 1e-12, 1e-6 + 1e-12, 1e-3, 0.5, 2.0,
          0.75 * math.pi - 1e-10, 0.75 * math.pi + 1e-10, 3.0, math.pi - 1e-3,
          math.pi - 1e-4, math.pi - 1e-7, math.pi - 1e-10)


def _close(a: np.ndarray, b: np.ndarray, what: str, rtol: float = RTOL) -> None:
    scale = max(1.0, float(np.max(np.abs(b))))
    err = float(np.max(np.abs(a - b))) / scale
    assert np.all(np.isfinite(a)) and err <= rtol, f"{what}: relative difference {err:.3g}"


def _axis(rng: np.random.Generator) -> np.ndarray:
    a = rng.normal(size=3)
    return a / np.linalg.norm(a)


def _reference(robot, q: np.ndarray, angle: float, rng: np.random.Generator) -> Reference:
    """A desired pose rotated by ``angle`` from the current tip pose and shifted, with random twist and acceleration."""
    g = robot.fk(q)
    gd = g.copy()
    gd[:3, :3] = so3_exp(angle * _axis(rng)) @ g[:3, :3]
    gd[:3, 3] += rng.normal(0.0, 0.05, 3)
    return Reference(task=TaskSample(gd, rng.normal(0.0, 0.3, 6), rng.normal(0.0, 1.0, 6)))


def _gains(rng: np.random.Generator, kind: int, m: int) -> object:
    if kind == 0:
        return 300.0
    if kind == 1:
        return rng.uniform(1.0, 500.0, m)
    A = rng.normal(size=(m, m))
    return A @ A.T + np.eye(m)


def _pairs(robot, rng: np.random.Generator, kind: int,
           rows: tuple[int, ...] | None = None) -> list[tuple[object, object]]:
    """(compiled, NumPy) controller pairs with the same configuration (task rows ``rows``, None: the default)."""
    m = len(rows) if rows is not None else (6 if robot.n >= 6 else 2)
    Kp, Kv = _gains(rng, kind, m), _gains(rng, (kind + 1) % 3, m)
    q_rest = rng.uniform(-1.0, 1.0, robot.n)
    options = [dict(), dict(null_damping=0.0), dict(posture_gain=5.0, q_rest=q_rest),
               dict(null_damping=0.0, posture_gain=0.0, epsilon=0.1, max_damping=0.2)]
    pairs = [(ResolvedAcceleration(robot, Kp=Kp, Kv=Kv, rows=rows, **o),
              ResolvedAcceleration(robot, Kp=Kp, Kv=Kv, rows=rows, compiled=False, **o)) for o in options]
    wv = [dict(), dict(posture_gain=2.0, q_rest=q_rest), dict(epsilon=0.1, max_damping=0.2)]
    if m == 6:
        wv += [dict(frame="spatial"), dict(frame="body", posture_gain=2.0, q_rest=q_rest)]
    for o in wv:
        pairs.append((WorkspaceVelocity(robot, Kp=Kp, rows=rows, **o),
                      WorkspaceVelocity(robot, Kp=Kp, rows=rows, compiled=False, **o)))
    for fast, slow in pairs:
        assert fast.compiled and not slow.compiled
    return pairs


@pytest.mark.parametrize("robot_name, rows", [("sawyer", None), ("puma560", None), ("sawyer", (0, 1, 2)),
                                             ("sawyer", (3, 4, 5)), ("puma560", (0, 1, 2, 5)), ("planar2", None)])
def test_compiled_laws_agree_with_the_numpy_path_at_random_states(models, robot_name, rows):
    """sawyer (7 joints: the null-space terms), puma560 (6 joints, armature and Coulomb friction;
    redundant for four rows), subsets of the rows (position only, orientation only) and planar2
    (2 joints, rows (0, 1))."""
    robot = models(robot_name)
    rng = np.random.default_rng(11)
    for trial in range(60 if rows is None else 30):
        q, qd = rng.uniform(-2.5, 2.5, robot.n), rng.normal(0.0, 1.0, robot.n)
        angle = ANGLES[trial % len(ANGLES)]
        ref = _reference(robot, q, angle, rng)
        for fast, slow in _pairs(robot, rng, trial % 3, rows):
            _close(fast.command(q, qd, ref), slow.command(q, qd, ref), f"{type(fast).__name__} trial {trial}", RTOL)


def _lambda_min(robot, q: np.ndarray) -> float:
    J = robot.J(q)
    return float(np.linalg.eigvalsh(J @ J.T)[0])


def test_compiled_laws_agree_near_and_at_singular_configurations(sawyer, monkeypatch):
    """States with the smallest eigenvalue of J J^T from 0 (q = 0: the arm stretched out) across
    epsilon^2: full damping, partial damping, the bound failing without damping, and no damping."""
    rng = np.random.default_rng(12)
    bound_failed: list[float] = []      # the damping of each tick whose fast bound failed
    law = DampedLaw.__call__

    def recording(self, q, *args):
        inner = self.law
        calls: list[float] = []
        self.law = lambda *a: (calls.append(float(a[-1][0])), inner(*a))[1]
        try:
            return law(self, q, *args)
        finally:
            self.law = inner
            if len(calls) > 1 or self.epsilon ** 4 * float(inner(q, *args, np.zeros(1))[1][0]) > 1.0:
                bound_failed.append(calls[-1])

    monkeypatch.setattr(DampedLaw, "__call__", recording)
    eps2 = 0.05 ** 2
    states = [np.zeros(7)]
    direction = rng.normal(size=7)
    lo, hi = 0.0, 1.0            # bisect the scale s of q = s * direction onto lambda_min = eps^2
    while _lambda_min(sawyer, hi * direction) < eps2:
        lo, hi = hi, 2.0 * hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _lambda_min(sawyer, mid * direction) < eps2 else (lo, mid)
    s_edge = 0.5 * (lo + hi)
    for f in (1e-9, 1e-3, 0.3, 0.9, 0.999, 1.0 + 1e-9, 1.0 + 1e-7, 1.001, 1.1, 2.0):
        states.append(f * s_edge * direction)
    lam = [_lambda_min(sawyer, q) for q in states]
    assert lam[0] < 1e-12 and min(lam[1:4]) < 0.5 * eps2 and any(eps2 < x < 1.001 * eps2 for x in lam)
    for k, q in enumerate(states):
        qd = rng.normal(0.0, 1.0, 7)
        ref = _reference(sawyer, q, 1.0, rng)
        for rows in (None, (0, 1, 2, 4)):
            for fast, slow in _pairs(sawyer, rng, k % 3, rows):
                _close(fast.command(q, qd, ref), slow.command(q, qd, ref), f"state {k} (lambda_min {lam[k]:.3g})")
    # damped ticks (the second call, with the damping law's value at q = 0) and ticks whose bound
    # failed while no damping was due (lambda_min just above epsilon^2)
    assert any(abs(x - damping(0.0, 0.05, 0.05)) < 1e-12 for x in bound_failed)
    assert any(x == 0.0 for x in bound_failed) and max(bound_failed) <= 0.2 ** 2


def _se3_functions() -> tuple[ca.Function, ca.Function, ca.Function]:
    g, gd = ca.SX.sym("g", 16), ca.SX.sym("gd", 16)
    G, GD = ca.reshape(g, 4, 4).T, ca.reshape(gd, 4, 4).T
    return (ca.Function("pose_error", [gd, g], [task_space.pose_error(GD, G)]),
            ca.Function("error_twist", [g, gd], [task_space.error_twist(G, GD)]),
            ca.Function("body_error_twist", [g, gd], [task_space.body_error_twist(G, GD)]))


def test_se3_error_expressions_match_se3_near_angle_0_and_pi():
    """generator/task_space.py's pose error and error twists against controllers/se3.py, and the
    rotation part against its definition: exp(w) = R_d R^T with |w| the angle."""
    f_pose, f_twist, f_body = _se3_functions()
    rng = np.random.default_rng(13)
    for angle in ANGLES + (math.pi,):
        for _ in range(6):
            R = so3_exp(rng.uniform(0.0, 3.0) * _axis(rng))
            g = np.eye(4)
            g[:3, :3], g[:3, 3] = R, rng.normal(0.0, 0.5, 3)
            gd = np.eye(4)
            gd[:3, :3], gd[:3, 3] = so3_exp(angle * _axis(rng)) @ R, rng.normal(0.0, 0.5, 3)
            e = np.array(f_pose(gd.ravel(), g.ravel())).ravel()
            xi = np.array(f_twist(g.ravel(), gd.ravel())).ravel()
            xi_b = np.array(f_body(g.ravel(), gd.ravel())).ravel()
            assert np.all(np.isfinite(e)) and np.all(np.isfinite(xi)) and np.all(np.isfinite(xi_b)), angle
            np.testing.assert_allclose(so3_exp(e[3:]), gd[:3, :3] @ R.T, rtol=0, atol=1e-13, err_msg=f"angle {angle}")
            assert abs(np.linalg.norm(e[3:]) - angle) < 1e-9
            if angle == math.pi:     # either of the two opposite rotation vectors is valid
                continue
            # the same arithmetic in the same order (evaluated here without fused multiply-adds)
            np.testing.assert_allclose(e, pose_error(gd, g), rtol=0, atol=2e-15, err_msg=f"angle {angle}")
            np.testing.assert_allclose(xi, error_twist(g, gd), rtol=0, atol=2e-15, err_msg=f"angle {angle}")
            # R^T R_d: a matrix product here and in NumPy, in different summation orders
            np.testing.assert_allclose(xi_b, se3_log(se3_inverse(g) @ gd), rtol=0, atol=1e-13, err_msg=f"angle {angle}")


def test_models_that_are_not_generated_builds_take_the_numpy_path(sawyer):
    class Wrapped:            # a complete model that is not a generated build
        def __init__(self, robot):
            for name in ("name", "n", "joint_names", "gravity", "lower", "upper", "velocity_limit", "effort_limit",
                         "armature", "viscous", "coulomb", "M", "C", "G", "J", "Jdot", "fk", "forward_dynamics", "all"):
                setattr(self, name, getattr(robot, name))

    assert not WorkspaceVelocity(Wrapped(sawyer), Kp=1.0).compiled
    assert not ResolvedAcceleration(Wrapped(sawyer), Kp=1.0, Kv=1.0).compiled
    with pytest.raises(ControllerError, match="not a model from generator.load"):
        ResolvedAcceleration(Wrapped(sawyer), Kp=1.0, Kv=1.0, compiled=True)
    assert ResolvedAcceleration(sawyer, Kp=1.0, Kv=1.0, compiled=True).compiled
    assert WorkspaceVelocity(sawyer, Kp=1.0, rows=(0, 1, 2), frame="tip").compiled
    flat = Reference(task=TaskSample(np.eye(3), np.zeros(6), np.zeros(6)))
    with pytest.raises(ControllerError, match="reference pose: expected a 4x4 transform"):
        ResolvedAcceleration(sawyer, Kp=1.0, Kv=1.0).command(np.zeros(7), np.zeros(7), flat)


def test_task_group_numpy_and_casadi_forms_agree_with_the_compiled_law(sawyer):
    """The group's NumPy module (with the if_else, comparison and atan2 operations) and its
    serialized CasADi Function give the compiled results, on every branch of the rotation log."""
    group = sawyer.group("task")
    npm = group.numpy_module()
    rng = np.random.default_rng(14)
    mask = np.ones(6)
    gains_ra = np.concatenate([np.eye(6).ravel() * 100.0, np.eye(6).ravel() * 20.0, [10.0, 25.0, 1.0], mask,
                               np.zeros(7)])
    gains_wv = np.concatenate([np.eye(6).ravel() * 10.0, [1.0, 1.0, 1.0], mask, np.zeros(7)])    # frame "spatial"
    f_ra = sawyer.casadi("resolved_acceleration")
    for angle in (0.0, 1e-9, 1.0, math.pi - 1e-6):
        q, qd = rng.uniform(-2, 2, 7), rng.normal(0, 1, 7)
        task = _reference(sawyer, q, angle, rng).task
        pose, lam2 = task.pose.ravel(), np.array([1e-3])
        tau, frob2, gram = sawyer.resolved_acceleration(q, qd, pose, task.twist, task.accel, gains_ra, lam2)
        J = sawyer.J(q)
        _close(gram, J @ J.T, "J J^T")
        with np.errstate(all="ignore"):   # the branches not taken may divide by zero
            tau_np, frob2_np, _ = npm.resolved_acceleration(q, qd, pose, task.twist, task.accel, gains_ra, lam2)
            qd_np = npm.workspace_velocity(q, pose, task.twist, gains_wv, lam2)[0]
        _close(tau_np, tau, f"numpy module, angle {angle}")
        _close(frob2_np, frob2, "numpy module frob2")
        _close(qd_np, sawyer.workspace_velocity(q, pose, task.twist, gains_wv, lam2)[0], "numpy module wv")
        _close(np.array(f_ra(q, qd, pose, task.twist, task.accel, gains_ra, lam2)[0]).ravel(), tau, "casadi")


def test_compiled_laws_agree_on_planar2_stretched_out(planar2):
    """planar2 (rows (0, 1)) at and near its stretched-out singularity q2 = 0, reaching far."""
    rng = np.random.default_rng(15)
    for q2 in (0.0, 1e-12, 1e-6, 1e-3, 0.03, 0.1, 0.5, -0.2):
        q, qd = np.array([0.3, q2]), rng.normal(0.0, 1.0, 2)
        ref = _reference(planar2, q, 0.0, rng)
        for fast, slow in _pairs(planar2, rng, int(abs(q2) * 1e3) % 3):
            _close(fast.command(q, qd, ref), slow.command(q, qd, ref), f"{type(fast).__name__} q2 = {q2}")

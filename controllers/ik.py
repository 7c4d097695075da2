"""Inverse kinematics by damped least squares on the generated fk and J."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .base import ControllerError, RobotModel, default_task_rows
from .linalg import damped_solve
from .se3 import pose_error
from .trajectories.base import TaskTrajectory
from .trajectories.joint import SampledJointTrajectory

__all__ = ["IKError", "IKResult", "solve_ik", "joint_trajectory_from_task"]


class IKError(ControllerError, RuntimeError):
    """Inverse kinematics did not reach the target within tolerance."""


@dataclass(frozen=True)
class IKResult:
    """q: the solution [rad]; error: norm of the remaining pose error on the task rows;
    iterations: Newton steps taken; converged: error <= tol."""

    q: np.ndarray
    error: float
    iterations: int
    converged: bool


def solve_ik(robot: RobotModel, target: np.ndarray, q0: Sequence[float], rows: Sequence[int] | None = None,
             tol: float = 1e-10, max_iterations: int = 200, max_step: float = 0.2,
             epsilon: float = 0.05, max_damping: float = 0.05) -> IKResult:
    """Joint positions whose tip pose matches ``target`` (4x4) on the task ``rows``.

    Damped Newton iterations from q0: dq = J^+ e, e = [p_d - p; log(R_d R^T)] on ``rows``
    (default :func:`controllers.base.default_task_rows`), J^+ the damped pseudo-inverse,
    each step scaled to at most ``max_step`` [rad] and clipped to the joint limits. From a
    nearby q0 the minimum-norm steps stay on the nearest solution branch, which keeps
    successive solutions of a trajectory continuous. Never raises; check ``converged``.
    """
    r = np.array(default_task_rows(robot) if rows is None else tuple(rows))
    q = np.array(q0, dtype=float)
    lower = np.asarray(robot.lower, dtype=float)
    upper = np.asarray(robot.upper, dtype=float)
    err = np.inf
    for k in range(max_iterations + 1):
        e = pose_error(target, robot.fk(q))[r]
        err = float(np.linalg.norm(e))
        if err <= tol:
            return IKResult(q, err, k, True)
        if k == max_iterations:
            break
        dq = damped_solve(robot.J(q)[r], e, epsilon, max_damping)
        step = float(np.max(np.abs(dq)))
        if step > max_step:
            dq *= max_step / step
        q = np.clip(q + dq, lower, upper)
    return IKResult(q, err, max_iterations, False)


def joint_trajectory_from_task(robot: RobotModel, trajectory: TaskTrajectory, q0: Sequence[float], dt: float,
                               rows: Sequence[int] | None = None, tol: float = 1e-10,
                               posture_gain: float = 1.0, accept: float = 1e-6,
                               max_iterations: int = 200) -> SampledJointTrajectory:
    """A joint trajectory whose tip follows ``trajectory``, sampled every ``dt`` [s].

    Each sample is solved by :func:`solve_ik` warm-started from the previous one (the first
    from q0), so the joint path is continuous. For redundant arms the warm start is first
    moved in the null space of J towards q0 by posture_gain * dt of the way [1/s], once
    per sample (so the path stays smooth): without it the minimum-norm solutions drift
    along the self-motion over a long path, into joint limits. qd and qdd are central differences of the
    samples and qdd their second differences (the trajectories rest at both ends). Sample at the control
    period so the controller reads the samples exactly.

    A sample whose Newton iterations stop short of ``tol`` (slow, damped convergence near a
    singularity or a joint limit) is kept when its pose error is below ``accept`` (default
    1e-6: 1 um / 1 urad, far below any tracking error studied here), with one warning for the
    trajectory. Raises IKError, naming the time, when a sample stays further than that.
    """
    if not dt > 0.0:
        raise ControllerError(f"dt: expected > 0, got {dt}")
    steps = int(round(trajectory.duration / dt))
    r = np.array(default_task_rows(robot) if rows is None else tuple(rows))
    q_rest = np.array(q0, dtype=float)
    q = np.empty((steps + 1, int(robot.n)))
    guess = q_rest.copy()
    alpha = min(1.0, posture_gain * dt)
    redundant = len(r) < robot.n and alpha > 0.0
    worst = 0.0
    for k in range(steps + 1):
        if redundant and k > 0:
            J = robot.J(guess)[r]
            z = alpha * (q_rest - guess)
            guess = guess + z - damped_solve(J, J @ z)
        res = solve_ik(robot, trajectory.sample(k * dt).pose, guess, rows=rows, tol=tol, max_iterations=max_iterations)
        if res.error > accept:
            raise IKError(f"inverse kinematics failed at t = {k * dt:.4f} s on {robot.name}: "
                          f"pose error {res.error:.3g} after {res.iterations} iterations, more than the accepted "
                          f"{accept:g} (target out of reach or at a joint limit? try another start pose, --q0)")
        worst = max(worst, res.error if not res.converged else 0.0)
        q[k] = guess = res.q
    if worst > 0.0:
        warnings.warn(f"inverse kinematics on {robot.name}: some samples stopped at a pose error up to {worst:.3g} "
                      f"(tolerance {tol:g}, accepted up to {accept:g})", stacklevel=2)
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    if steps >= 2:
        qd[1:-1] = (q[2:] - q[:-2]) / (2.0 * dt)
        qdd[1:-1] = (q[2:] - 2.0 * q[1:-1] + q[:-2]) / (dt * dt)
        qdd[0], qdd[-1] = qdd[1], qdd[-2]
    return SampledJointTrajectory(dt, q, qd, qdd)

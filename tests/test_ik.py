"""Inverse kinematics of a task path: what is reachable is reached, with a warning when the
Newton iterations stall short of the tolerance, and an error naming the time otherwise."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.ik import IKError, joint_trajectory_from_task
from controllers.trajectories import TaskSample


class _Hold:
    """A task 'trajectory' that holds one tip position for 0.02 s."""

    duration = 0.02

    def __init__(self, position):
        self.pose = np.eye(4)
        self.pose[:3, 3] = position

    def sample(self, t):
        return TaskSample(self.pose, np.zeros(6), np.zeros(6))


def test_a_sample_short_of_the_tolerance_is_accepted_with_a_warning(planar2):
    """One Newton step from 1e-4 rad away leaves ~1e-8 m, short of the 1e-10 tolerance:
    accepted (below 1e-6) with one warning instead of failing the whole trajectory."""
    q_target = np.array([0.3, 0.9])
    target = planar2.fk(q_target)[:3, 3]
    with pytest.warns(UserWarning, match="stopped at a pose error up to .* accepted up to 1e-06"):
        traj = joint_trajectory_from_task(planar2, _Hold(target), q_target + 1e-4, 0.01, max_iterations=1)
    assert 1e-10 < np.linalg.norm(planar2.fk(traj.q[0])[:3, 3] - target) < 1e-6   # the first sample, one step


def test_a_target_out_of_reach_fails_naming_the_time(planar2):
    with pytest.raises(IKError, match=r"failed at t = 0.0000 s on planar2: pose error .* more than the accepted 1e-06"):
        joint_trajectory_from_task(planar2, _Hold([2.0 + 1e-5, 0.0, 0.0]), np.array([0.1, 0.2]), 0.01)

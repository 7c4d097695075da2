"""Start configurations of the experiments: named vendor poses, or a well-conditioned one."""

from __future__ import annotations

import math

import numpy as np

from ..base import RobotModel, default_task_rows, require_model

__all__ = ["HOME_POSES", "home_configuration"]

# Named start configurations [rad], each from its robot's vendor software.
HOME_POSES: dict[str, tuple[float, ...]] = {
    # sawyer_description/params/named_poses.yaml "neutral" (see reference/parameters/rethink_dh.yaml)
    "sawyer": (0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161),
    # baxter_tools tuck_arms.py "untucked" (s0, s1, e0, e1, w0, w1, w2). Not baxter_interface's
    # neutral pose: there the tip is near the edge of the workspace (smallest singular value
    # of J 0.08, 0.01 after the 0.25 m line), here 0.19.
    "baxter_left": (-0.08, -1.0, -1.19, 1.94, 0.67, 1.03, -0.50),
    "baxter_right": (0.08, -1.0, 1.19, 1.94, -0.67, 1.03, 0.50),
    # franka_ros "ready" pose
    "panda": (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4),
    "panda_urdf": (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4),
    # ur_description's upright "home" with the wrist bent (UR's DH angles are the joint readings)
    "ur5": (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0),
    # Our choice for the two-link planar arm: elbow bent, tip well inside the 2 m reach.
    "planar2": (-0.4, 1.6),
}


def home_configuration(robot: RobotModel) -> np.ndarray:
    """The start configuration [rad] (n,) of the experiments on ``robot``.

    A named pose from :data:`HOME_POSES` when the robot has one; otherwise the best
    conditioned of 256 seeded random configurations in the middle half of the joint
    ranges (largest smallest singular value of J on the task rows).
    """
    require_model(robot)
    if robot.name in HOME_POSES and len(HOME_POSES[robot.name]) == robot.n:
        return np.array(HOME_POSES[robot.name], dtype=float)
    n = int(robot.n)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -math.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, math.pi)
    mid, half = 0.5 * (lo + hi), 0.25 * (hi - lo)
    rows = np.array(default_task_rows(robot))
    rng = np.random.default_rng(0)
    best, best_sigma = mid, -1.0
    for _ in range(256):
        q = mid + half * rng.uniform(-1.0, 1.0, n)
        sigma = float(np.linalg.svd(robot.J(q)[rows], compute_uv=False)[-1])
        if sigma > best_sigma:
            best, best_sigma = q, sigma
    return best

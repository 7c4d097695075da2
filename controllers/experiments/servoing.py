"""Visual servoing runs: every controller follows a camera-tracked marker over a course."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TextIO

import numpy as np

from ..base import RobotModel, require_model
from ..servo import SEGMENTS, CameraReference, marker_course
from ..simulation import PlantOptions, SimulationResult, simulate
from .metrics import rms_jerk
from .poses import home_configuration
from .registry import CONTROLLERS, Gains, make_controller
from ..se3 import so3_log

__all__ = ["ServoRun", "run_servo", "servo_metrics"]


@dataclass(frozen=True)
class ServoRun:
    """One controller following the camera-tracked marker.

    desired: the true desired tip positions (N, 3) [m] (marker raised, no camera effects);
    segment: the course segment (0..6, 7 = holding at the end) of each tick; metrics:
    errors of the tip against ``desired`` overall and per segment.
    """

    robot: str
    controller: str
    result: SimulationResult
    desired: np.ndarray
    segment: np.ndarray
    metrics: dict[str, object]


def servo_metrics(robot: str, name: str, res: SimulationResult, desired: np.ndarray, segment: np.ndarray,
                  R_desired: np.ndarray, camera_rate: float, noise: float) -> dict[str, object]:
    """Tip errors [m, rad] against the true desired path, per segment, the tip's rms jerk
    [m/s^3] (smoothness) and every plant and camera option."""
    dist = np.linalg.norm(res.pose[:, :3, 3] - desired, axis=1)
    ang = np.array([np.linalg.norm(so3_log(R_desired @ R.T)) for R in res.pose[:, :3, :3]])
    return {
        "robot": robot, "controller": name, "controller_output": res.output,
        "rms_position_error": float(np.sqrt(np.mean(dist ** 2))),
        "max_position_error": float(dist.max()),
        "final_position_error": float(dist[-1]),
        "max_orientation_error": float(ang.max()),
        "segment_rms_position_error": [float(np.sqrt(np.mean(dist[segment == k] ** 2))) for k in range(SEGMENTS)],
        "tip_rms_jerk": rms_jerk(res.pose[:, :3, 3], 1.0 / res.options.rate),
        "camera_rate": camera_rate, "camera_noise": noise, "saturated_ticks": int(res.saturated),
        "plant": res.options.as_dict(), "plant_description": res.options.describe(res.output),
    }


def run_servo(robot: RobotModel, controllers: Sequence[str] | None = None, options: PlantOptions = PlantOptions(),
              segment_time: float = 3.0, camera_rate: float = 30.0, noise: float = 0.0005, seed: int = 0,
              progress: TextIO | None = None, gains: dict[str, Gains] | None = None) -> list[ServoRun]:
    """Visual servoing: each controller (default: all) follows the marker course.

    The camera (``camera_rate`` [Hz], one frame of latency, ``noise`` [m]) and its noise
    sequence (``seed``) are the same for every controller. Workspace velocity control is the
    natural servo (it needs only the pose); the others run for comparison (joint-space ones
    on per-frame inverse kinematics).
    """
    require_model(robot)
    q0 = home_configuration(robot)
    course = marker_course(np.asarray(robot.fk(q0)), segment_time=segment_time)
    runs = []
    for name in controllers or list(CONTROLLERS):
        ctrl = make_controller(name, robot, q0, (gains or {}).get(name, Gains()), rate=options.rate)
        ref = CameraReference(robot, course, q0, camera_rate=camera_rate, noise=noise, seed=seed)
        if progress is not None:
            print(f"{robot.name}: servo with {name} ({course.duration + 1.0:.1f} s)", file=progress)
        res = simulate(robot, ctrl, ref, q0, duration=course.duration + 1.0, options=options, progress=progress)
        desired = np.array([ref.desired_pose(t)[:3, 3] for t in res.t])
        segment = np.clip(np.searchsorted(course.times, res.t, side="right") - 1, 0, SEGMENTS)
        metrics = servo_metrics(robot.name, name, res, desired, segment, course.rotation, camera_rate, noise)
        runs.append(ServoRun(robot.name, name, res, desired, segment, metrics))
    return runs

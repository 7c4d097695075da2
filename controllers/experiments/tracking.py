"""Tracking runs: one controller, or every controller, on one trajectory and plant."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TextIO

import numpy as np

from ..base import Controller, RobotModel, require_model
from ..references import ReferenceSource
from ..simulation import PlantOptions, SimulationResult, simulate
from .metrics import tracking_metrics
from .poses import home_configuration
from .registry import CONTROLLERS, Gains, make_controller, make_reference, make_trajectory

__all__ = ["DIVERGENCE_LIMIT", "TrackingRun", "run_tracking", "run_comparison"]

# A run is stopped, and reported as diverged, once a joint is this far from its reference [rad].
DIVERGENCE_LIMIT = 1.0


@dataclass(frozen=True)
class TrackingRun:
    """One controller on one trajectory: the logged run and its metrics. ``controller_object``
    is the controller after the run (for a stateful one, e.g. its parameter estimates)."""

    robot: str
    controller: str
    trajectory: str
    space: str
    result: SimulationResult
    metrics: dict[str, object]
    controller_object: Controller | None = field(default=None, compare=False, repr=False)

    def title(self) -> str:
        """robot, controller, trajectory and the plant options, for figure titles."""
        return (f"{self.robot}: {self.controller} on {self.trajectory}\n"
                f"{self.result.options.describe(self.result.output)}")

    def summary(self) -> dict[str, object]:
        """metrics.json content: the names of robot, controller and trajectory, every plant
        option, and the metrics."""
        return {"robot": self.robot, "controller": self.controller, "trajectory": self.trajectory,
                "controller_space": self.space, "controller_output": self.result.output,
                "duration": float(self.result.t[-1]), "plant": self.result.options.as_dict(),
                "plant_description": self.result.options.describe(self.result.output), **self.metrics}


def run_tracking(robot: RobotModel, controller: str, trajectory: str, options: PlantOptions = PlantOptions(),
                 time_scale: float = 1.0, q0: np.ndarray | None = None, progress: TextIO | None = None,
                 reference: ReferenceSource | None = None, gains: Gains = Gains()) -> TrackingRun:
    """Simulate ``controller`` (a name of :data:`CONTROLLERS` or :data:`VARIANTS`) on ``trajectory``.

    The run starts at rest at q0 (default: :func:`home_configuration`), where the
    trajectory starts, and lasts the trajectory's duration plus 1 s of holding the end; it
    stops early (``diverged_at``) when a joint error exceeds :data:`DIVERGENCE_LIMIT`.
    ``reference`` reuses one built by :func:`make_reference` (e.g. for a comparison).
    """
    require_model(robot)
    q0 = home_configuration(robot) if q0 is None else np.asarray(q0, dtype=float)
    ctrl = make_controller(controller, robot, q0, gains, rate=options.rate)
    if reference is None:
        traj = make_trajectory(trajectory, robot, q0, time_scale)
        reference = make_reference(robot, traj, q0, options.rate)
    if progress is not None:
        print(f"{robot.name}: {controller} on {trajectory} ({reference.duration + 1.0:.1f} s at {options.rate:g} Hz)",
              file=progress)
    res = simulate(robot, ctrl, reference, q0, duration=reference.duration + 1.0, options=options, progress=progress,
                   divergence_limit=DIVERGENCE_LIMIT)
    return TrackingRun(robot.name, controller, trajectory, ctrl.space, res, tracking_metrics(res), ctrl)


def run_comparison(robot: RobotModel, trajectory: str, controllers: Sequence[str] | None = None,
                   options: PlantOptions = PlantOptions(), time_scale: float = 1.0,
                   progress: TextIO | None = None, q0: np.ndarray | None = None,
                   gains: dict[str, Gains] | None = None) -> list[TrackingRun]:
    """Every controller (default: all of :data:`CONTROLLERS`) on the same trajectory and plant.

    gains: per controller name, overrides of its default gains.
    """
    q0 = home_configuration(robot) if q0 is None else np.asarray(q0, dtype=float)
    traj = make_trajectory(trajectory, robot, q0, time_scale)
    reference = make_reference(robot, traj, q0, options.rate)
    gains = gains or {}
    return [run_tracking(robot, name, trajectory, options, time_scale, q0, progress, reference, gains.get(name, Gains()))
            for name in (controllers or list(CONTROLLERS))]

"""The experiments as functions: start poses, named controllers and trajectories, runs, metrics.

Everything here is headless and returns data; :mod:`controllers.plotting` draws it and
:mod:`controllers.commands` wires it to the command line. One module per concern:
poses (start configurations), registry (controllers with default gains, trajectories,
references), metrics (errors, smoothness, tables), tracking (runs and comparisons), demo
(the planar set-point move), servoing (the camera-tracked marker course).
"""

from .demo import DemoRun, run_demo
from .metrics import format_table, orientation_errors, rms_jerk, tracking_metrics
from .poses import HOME_POSES, home_configuration
from .registry import (CONTROLLER_CLASSES, CONTROLLERS, TRAJECTORIES, VARIANTS, Gains, make_controller, make_reference,
                       make_trajectory)
from .servoing import ServoRun, run_servo
from .tracking import DIVERGENCE_LIMIT, TrackingRun, run_comparison, run_tracking

__all__ = [
    "HOME_POSES", "CONTROLLERS", "VARIANTS", "CONTROLLER_CLASSES", "TRAJECTORIES", "DIVERGENCE_LIMIT", "Gains",
    "home_configuration", "make_controller", "make_trajectory", "make_reference",
    "tracking_metrics", "orientation_errors", "rms_jerk", "TrackingRun", "run_tracking", "run_comparison",
    "format_table", "DemoRun", "run_demo", "ServoRun", "run_servo",
]

"""Trajectories in task space (line, circle, polygon, waypoints) and joint space (quintic, trapezoidal)."""

from .base import JointSample, JointTrajectory, TaskSample, TaskTrajectory, TrajectoryError
from .joint import Quintic, SampledJointTrajectory, Trapezoidal
from .profiles import PROFILES, get_profile, quintic, triangular
from .task import Circle, Line, Polygon, Waypoints, regular_polygon

__all__ = [
    "JointSample", "JointTrajectory", "TaskSample", "TaskTrajectory", "TrajectoryError",
    "Quintic", "Trapezoidal", "SampledJointTrajectory",
    "PROFILES", "get_profile", "quintic", "triangular",
    "Line", "Circle", "Polygon", "Waypoints", "regular_polygon",
]

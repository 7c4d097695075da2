"""Controllers that run on the generated dynamics, trajectories, and a simulated arm.

Every controller takes a model from ``generator.load`` and validated gains, and returns
joint torques [N m] or joint velocities [rad/s] for the measured state and a Reference.
"""

from .base import (Controller, ControllerError, GainError, MissingReferenceError, Reference, RobotModel,
                   default_task_rows, gain_matrix)
from .adaptive import AdaptiveComputedTorque
from .computed_torque import ComputedTorque
from .joint_velocity_feedforward import FeedforwardJointVelocity
from .joint_velocity_pd import JointVelocityPD
from .pd_gravity import PDGravity
from .resolved_acceleration import ResolvedAcceleration
from .workspace_velocity import WorkspaceVelocity

__all__ = [
    "Controller", "ControllerError", "GainError", "MissingReferenceError", "Reference", "RobotModel",
    "default_task_rows", "gain_matrix",
    "AdaptiveComputedTorque", "ComputedTorque", "FeedforwardJointVelocity", "JointVelocityPD", "PDGravity",
    "ResolvedAcceleration", "WorkspaceVelocity",
]

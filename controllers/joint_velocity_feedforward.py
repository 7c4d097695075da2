"""Feed-forward (open-loop) joint velocity control, the seeds' baseline."""

from __future__ import annotations

import numpy as np

from .base import Controller, Reference

__all__ = ["FeedforwardJointVelocity"]


class FeedforwardJointVelocity(Controller):
    """qd_cmd = qd_d: replays the desired joint velocities and ignores the measured state.

    The open-loop baseline of seeds 001 and 002: any error (an initial offset, a lagging
    velocity loop, noise) is never corrected and accumulates. Output: joint velocities [rad/s].
    """

    output = "velocity"
    space = "joint"

    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        return np.array(self._joint(ref).qd, dtype=float)

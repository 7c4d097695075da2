"""Feed-forward (open-loop) joint velocity control, the baseline of a comparison."""

from __future__ import annotations

import numpy as np

from .base import Controller, Reference

__all__ = ["FeedforwardJointVelocity"]


class FeedforwardJointVelocity(Controller):
    """qd_cmd = qd_d: replays the desired joint velocities and ignores the measured state.

    The open-loop baseline: any error (an initial offset, the transient of the arm's velocity
    loop under a payload or friction, noise) is never corrected and accumulates. Output: joint velocities [rad/s].
    """

    output = "velocity"
    space = "joint"

    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        return np.array(self._joint(ref).qd, dtype=float)

"""Errors of a run (tip position, orientation per axis, joints), tip smoothness, and tables."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..se3 import rotation_error
from ..simulation import SimulationResult

__all__ = ["orientation_errors", "rms_jerk", "tracking_metrics", "format_table"]


def orientation_errors(pose: np.ndarray, pose_desired: np.ndarray) -> np.ndarray:
    """log(R_d R^T)^vee per tick (N, 3) [rad]: the orientation error as a rotation vector in base axes."""
    return np.array([rotation_error(gd[:3, :3], g[:3, :3]) for g, gd in zip(pose, pose_desired)])


def rms_jerk(position: np.ndarray, dt: float) -> float:
    """rms of the third time derivative of a sampled path (N, 3) [m] at spacing dt [s]: [m/s^3].

    Third differences of the samples; the smoothness measure of a tip path (a path that
    trembles at the camera rate has a large one). 0 for fewer than four samples.
    """
    if len(position) < 4:
        return 0.0
    j = np.diff(position, n=3, axis=0) / dt ** 3
    return float(np.sqrt(np.mean(np.sum(j * j, axis=1))))


def tracking_metrics(result: SimulationResult) -> dict[str, object]:
    """Tip and joint errors of a run: position [m], orientation [rad], joints [rad].

    rms/max/final position error: |p - p_d| over all ticks (final: the last tick);
    orientation: the angle of R_d R^T (max and rms) and the largest error per base axis
    (on an arm with fewer than 6 joints, e.g. planar2, the orientation is not controlled
    and this is reported as is); joint errors when the reference had a joint part;
    tip_rms_jerk [m/s^3]; saturated: ticks at which a limit clipped the command;
    diverged_at [s] when the run was stopped for diverging.
    """
    p, pd = result.pose[:, :3, 3], result.pose_desired[:, :3, 3]
    dist = np.linalg.norm(p - pd, axis=1)
    rot = orientation_errors(result.pose, result.pose_desired)
    ang = np.linalg.norm(rot, axis=1)
    out: dict[str, object] = {
        "rms_position_error": float(np.sqrt(np.mean(dist ** 2))),
        "max_position_error": float(dist.max()),
        "final_position_error": float(dist[-1]),
        "max_orientation_error": float(ang.max()),
        "rms_orientation_error": float(np.sqrt(np.mean(ang ** 2))),
        "max_orientation_error_xyz": [float(v) for v in np.abs(rot).max(axis=0)],
    }
    if result.q_desired is not None:
        e = result.q_desired - result.q
        out["max_joint_error"] = float(np.abs(e).max())
        out["rms_joint_error"] = float(np.sqrt(np.mean(e ** 2)))
    out["tip_rms_jerk"] = rms_jerk(p, 1.0 / result.options.rate)
    out["saturated_ticks"] = int(result.saturated)
    out["diverged_at"] = result.diverged_at
    return out


_TABLE_COLUMNS = (("controller", "controller", "{}"), ("rms_position_error", "rms pos [mm]", "{:.3f}"),
                  ("max_position_error", "max pos [mm]", "{:.3f}"), ("final_position_error", "final pos [mm]", "{:.3f}"),
                  ("max_orientation_error", "max ori [mrad]", "{:.3f}"), ("saturated_ticks", "saturated", "{}"),
                  ("diverged_at", "diverged at [s]", "{:.3f}"))


def format_table(rows: Sequence[dict[str, object]], title: str | None = None) -> str:
    """A Markdown table of summaries (see TrackingRun.summary): errors in mm and mrad.

    title: a first line (e.g. the robot, trajectory and plant options) above the table.
    """
    head = "| " + " | ".join(t for _, t, _ in _TABLE_COLUMNS) + " |"
    rule = "|" + "|".join("---" for _ in _TABLE_COLUMNS) + "|"
    lines = ([title, ""] if title else []) + [head, rule]
    for r in rows:
        cells = []
        for key, _, fmt in _TABLE_COLUMNS:
            v = r.get(key)
            if v is None:
                cells.append("-")
                continue
            if key.endswith("_error"):
                v = 1000.0 * float(v)  # type: ignore[arg-type]
            cells.append(fmt.format(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)

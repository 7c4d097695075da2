"""Figures of the experiments, written as PNG files (matplotlib, headless Agg backend)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .experiments import DemoRun, ServoRun, TrackingRun
from .se3 import so3_log
from .servo import SEGMENTS

__all__ = ["plot_tracking", "plot_demo", "plot_servo", "plot_comparison"]

_AXES = ("x", "y", "z")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.96))  # room for the suptitle
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def plot_tracking(run: TrackingRun, out_dir: str | Path) -> list[Path]:
    """The seeds' figures for one run; returns the files written in ``out_dir``.

    tip_position_velocity.png: desired and actual tip position [m] and velocity [m/s] per
    axis; tip_errors.png: their differences; orientation_error.png: the angle of R_d R^T
    [rad]; joint_errors.png (joint-space controllers): q_d - q [rad] and qd_d - qd [rad/s]
    per joint; path.png: desired and actual tip path seen from above (x-y) and from the side.
    """
    plt = _pyplot()
    out = Path(out_dir)
    r = run.result
    t = r.t
    p, pd = r.pose[:, :3, 3], r.pose_desired[:, :3, 3]
    v, vd = r.twist[:, :3], r.twist_desired[:, :3]
    title = f"{run.robot}: {run.controller} on {run.trajectory}"
    files = []

    fig, ax = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    for i, name in enumerate(_AXES):
        ax[i, 0].plot(t, pd[:, i], color="tab:orange", label="desired")
        ax[i, 0].plot(t, p[:, i], color="tab:blue", linestyle="--", label="actual")
        ax[i, 0].set_ylabel(f"{name} [m]")
        ax[i, 1].plot(t, vd[:, i], color="tab:orange", label="desired")
        ax[i, 1].plot(t, v[:, i], color="tab:blue", linestyle="--", label="actual")
        ax[i, 1].set_ylabel(f"v{name} [m/s]")
    for a in ax.ravel():
        a.ticklabel_format(axis="y", useOffset=False)
    ax[0, 0].legend(loc="best")
    ax[2, 0].set_xlabel("t [s]")
    ax[2, 1].set_xlabel("t [s]")
    fig.suptitle(f"{title}: tip position and velocity")
    files.append(_save(fig, out / "tip_position_velocity.png"))

    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for i, name in enumerate(_AXES):
        ax[0].plot(t, 1000.0 * (pd[:, i] - p[:, i]), label=name)
        ax[1].plot(t, 1000.0 * (vd[:, i] - v[:, i]), label=name)
    ax[0].set_ylabel("position error [mm]")
    ax[1].set_ylabel("velocity error [mm/s]")
    ax[1].set_xlabel("t [s]")
    ax[0].legend(loc="best")
    fig.suptitle(f"{title}: tip errors (desired - actual)")
    files.append(_save(fig, out / "tip_errors.png"))

    ang = np.array([np.linalg.norm(so3_log(Rd @ R.T)) for R, Rd in zip(r.pose[:, :3, :3], r.pose_desired[:, :3, :3])])
    fig, ax = plt.subplots(figsize=(10, 3.5))
    ax.plot(t, ang)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("orientation error [rad]")
    ax.set_title(f"{title}: angle of R_d R^T")
    files.append(_save(fig, out / "orientation_error.png"))

    if run.space == "joint" and r.q_desired is not None and r.qd_desired is not None:
        fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
        for j in range(r.q.shape[1]):
            ax[0].plot(t, r.q_desired[:, j] - r.q[:, j], label=f"joint {j + 1}")
            ax[1].plot(t, r.qd_desired[:, j] - r.qd[:, j], label=f"joint {j + 1}")
        ax[0].set_ylabel("q_d - q [rad]")
        ax[1].set_ylabel("qd_d - qd [rad/s]")
        ax[1].set_xlabel("t [s]")
        ax[0].legend(loc="best", ncol=4, fontsize="small")
        fig.suptitle(f"{title}: joint errors")
        files.append(_save(fig, out / "joint_errors.png"))

    fig, ax = plt.subplots(1, 2, figsize=(11, 5))
    for k, (i, j) in enumerate(((0, 1), (0, 2))):
        ax[k].plot(pd[:, i], pd[:, j], color="tab:orange", label="desired")
        ax[k].plot(p[:, i], p[:, j], color="tab:blue", linestyle="--", label="actual")
        ax[k].set_xlabel(f"{_AXES[i]} [m]")
        ax[k].set_ylabel(f"{_AXES[j]} [m]")
        ax[k].set_aspect("equal", adjustable="datalim")
    ax[0].legend(loc="best")
    fig.suptitle(f"{title}: tip path")
    files.append(_save(fig, out / "path.png"))
    return files


def plot_demo(runs: Sequence[DemoRun], path: str | Path) -> Path:
    """Seed 000's figure: the tip paths of the given demo runs, with start, goal and the straight line."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 6))
    labels = {"joint": "joint space (computed torque)", "task": "task space (resolved acceleration)"}
    for d in runs:
        p = d.result.pose[:, :3, 3]
        ax.plot(p[:, 0], p[:, 1], label=labels.get(d.control, d.control))
    if runs:
        a, b = runs[0].start, runs[0].goal
        ax.plot([a[0], b[0]], [a[1], b[1]], color="gray", linestyle=":", label="straight line")
        ax.plot(*a[:2], "ko")
        ax.plot(*b[:2], "k*", markersize=12)
        ax.annotate("start", a[:2], textcoords="offset points", xytext=(6, 6))
        ax.annotate("goal", b[:2], textcoords="offset points", xytext=(6, 6))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    ax.set_title("Tip path of a set-point move")
    return _save(fig, Path(path))


def plot_servo(runs: Sequence[ServoRun], path: str | Path) -> Path:
    """Seed 001's Fig. 5: per controller (rows) and segment (columns), desired (orange)
    and actual (blue) tip path in the table plane (x-y)."""
    plt = _pyplot()
    fig, ax = plt.subplots(len(runs), SEGMENTS, figsize=(2.2 * SEGMENTS, 2.2 * max(len(runs), 1)), squeeze=False)
    for row, run in enumerate(runs):
        p = run.result.pose[:, :3, 3]
        for k in range(SEGMENTS):
            sel = run.segment == k
            a = ax[row, k]
            a.plot(run.desired[sel, 0], run.desired[sel, 1], color="tab:orange")
            a.plot(p[sel, 0], p[sel, 1], color="tab:blue", linestyle="--")
            a.set_xticks([])
            a.set_yticks([])
            a.set_aspect("equal", adjustable="datalim")
            if row == 0:
                a.set_title(f"segment {k + 1}")
        ax[row, 0].set_ylabel(run.controller, fontsize="small")
    fig.suptitle("Visual servoing: desired (orange) and actual (blue) tip path per segment")
    return _save(fig, Path(path))


def plot_comparison(rows: Sequence[dict[str, object]], path: str | Path, title: str = "") -> Path:
    """Bars of rms and max tip position error [mm] per controller (log scale)."""
    plt = _pyplot()
    names = [str(r["controller"]) for r in rows]
    rms = [1000.0 * float(r["rms_position_error"]) for r in rows]  # type: ignore[arg-type]
    mx = [1000.0 * float(r["max_position_error"]) for r in rows]  # type: ignore[arg-type]
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(names)), 4.5))
    ax.bar(x - 0.2, rms, 0.4, label="rms")
    ax.bar(x + 0.2, mx, 0.4, label="max")
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=30, ha="right")
    ax.set_yscale("log")
    ax.set_ylabel("tip position error [mm]")
    ax.legend(loc="best")
    ax.set_title(title)
    return _save(fig, Path(path))

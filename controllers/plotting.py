"""Figures of the experiments, written as PNG (and GIF) files with matplotlib's headless Agg backend.

Every figure has labelled axes with units and a title naming the robot, the run and the plant
options (:meth:`controllers.simulation.PlantOptions.describe`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .base import RobotModel
from .experiments import DemoRun, ServoRun, TrackingRun, orientation_errors
from .servo import SEGMENTS
from .simulation import SimulationResult

__all__ = ["plot_tracking", "plot_demo", "plot_demo_series", "plot_servo", "plot_comparison", "plot_error_series",
           "plot_torques", "arm_points", "plot_arm", "animate_runs"]

_AXES = ("x", "y", "z")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path, top: float = 0.93) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, top))  # room for the suptitle
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def plot_tracking(run: TrackingRun, out_dir: str | Path, robot: RobotModel | None = None) -> list[Path]:
    """The figures of one run; returns the files written in ``out_dir``.

    tip_position_velocity.png: desired and actual tip position [m] and velocity [m/s] per
    axis; tip_errors.png: their differences; orientation_error.png: log(R_d R^T) per base
    axis and its angle [mrad]; joint_errors.png (joint-space controllers): q_d - q [rad] and
    qd_d - qd [rad/s] per joint; path.png: desired and actual tip path seen from above (x-y)
    and from the side; torques.png: the joint torques with the effort limits (with ``robot``);
    arm.png: the arm at the start and at the end (with ``robot``).
    """
    plt = _pyplot()
    out = Path(out_dir)
    r = run.result
    t = r.t
    p, pd = r.pose[:, :3, 3], r.pose_desired[:, :3, 3]
    v, vd = r.twist[:, :3], r.twist_desired[:, :3]
    title = run.title()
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

    rot = 1000.0 * orientation_errors(r.pose, r.pose_desired)
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for i, name in enumerate(_AXES):
        ax.plot(t, rot[:, i], label=f"about {name}")
    ax.plot(t, np.linalg.norm(rot, axis=1), color="black", linewidth=0.8, label="angle")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("orientation error log(R_d R^T) [mrad]")
    ax.legend(loc="best")
    fig.suptitle(f"{title}: orientation error per base axis")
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
    if robot is not None:
        files.append(plot_torques([run], robot, out / "torques.png", title))
        files.append(plot_arm(robot, [r.q[0], r.q[-1]], out / "arm.png", f"{title}: the arm", ["start", "end"]))
    return files


def plot_demo(runs: Sequence[DemoRun], path: str | Path) -> Path:
    """The tip paths of the given demo runs, with start, goal and the straight line between them."""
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
    plant = runs[0].result.options.describe("torque") if runs else ""
    ax.set_title(f"Tip path of a set-point move\n{plant}", fontsize="medium")
    return _save(fig, Path(path))


def plot_servo(runs: Sequence[ServoRun], path: str | Path, title: str = "Visual servoing") -> Path:
    """Per controller (rows) and course segment (columns): desired (orange) and actual (blue,
    dashed) tip path in the table plane, x and y in mm relative to the segment's start, every
    panel on the same scale."""
    plt = _pyplot()
    fig, ax = plt.subplots(len(runs), SEGMENTS, figsize=(2.4 * SEGMENTS, 2.3 * max(len(runs), 1) + 0.8),
                           squeeze=False)
    half = 1.0
    for run in runs:
        for k in range(SEGMENTS):
            d = run.desired[run.segment == k]
            if len(d):
                half = max(half, 0.55 * 1000.0 * float(np.max(d[:, :2].max(axis=0) - d[:, :2].min(axis=0))))
    for row, run in enumerate(runs):
        p = run.result.pose[:, :3, 3]
        for k in range(SEGMENTS):
            sel = run.segment == k
            a = ax[row, k]
            if np.any(sel):
                o = run.desired[sel][0]
                dx, dy = 1000 * (run.desired[sel, 0] - o[0]), 1000 * (run.desired[sel, 1] - o[1])
                a.plot(dx, dy, color="tab:orange")
                a.plot(1000 * (p[sel, 0] - o[0]), 1000 * (p[sel, 1] - o[1]), color="tab:blue", linestyle="--")
                cx, cy = 0.5 * (dx.min() + dx.max()), 0.5 * (dy.min() + dy.max())
                a.set_xlim(cx - half, cx + half)   # the same scale in every panel
                a.set_ylim(cy - half, cy + half)
            a.tick_params(labelsize="x-small")
            a.set_aspect("equal", adjustable="box")
            if row == 0:
                a.set_title(f"segment {k + 1}", fontsize="small")
            if row == len(runs) - 1:
                a.set_xlabel("x [mm]", fontsize="small")
        ax[row, 0].set_ylabel(f"{run.controller}\ny [mm]", fontsize="small")
    fig.suptitle(f"{title}\ndesired (orange) and actual (blue, dashed) tip path per segment", fontsize="medium")
    return _save(fig, Path(path), top=0.9)


def plot_comparison(rows: Sequence[dict[str, object]], path: str | Path, title: str = "") -> Path:
    """Bars of rms and max tip position error [mm] per controller, each labelled with its value.

    Log scale when the errors span more than two decades, with the axis starting below the
    smallest bar so that no bar is hidden; linear otherwise.
    """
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
    values = [v for v in rms + mx if v > 0]
    if values and max(values) / min(values) > 100.0:
        ax.set_yscale("log")
        ax.set_ylim(bottom=min(values) / 3.0, top=max(values) * 3.0)
    for xs, vs in ((x - 0.2, rms), (x + 0.2, mx)):
        for xi, v in zip(xs, vs):
            ax.annotate(f"{v:.3g}", (xi, v), ha="center", va="bottom", fontsize="x-small")
    ax.set_xlabel("controller")
    ax.set_ylabel("tip position error [mm]")
    ax.legend(loc="best")
    ax.set_title(title, fontsize="medium")
    return _save(fig, Path(path))


def plot_demo_series(runs: Sequence[DemoRun], path: str | Path) -> Path:
    """Joint angles [rad] and tip distance to the goal [mm] over time for each demo run."""
    plt = _pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    styles = ("-", "--", ":", "-.")
    for d, style in zip(runs, styles):
        r = d.result
        for j in range(r.q.shape[1]):
            ax[0].plot(r.t, r.q[:, j], linestyle=style, label=f"q{j + 1}, {d.control} space")
        ax[1].plot(r.t, 1000.0 * np.linalg.norm(r.pose[:, :3, 3] - d.goal, axis=1), linestyle=style,
                   label=f"{d.control} space")
    ax[0].set_ylabel("joint angle [rad]")
    ax[1].set_ylabel("tip distance to the goal [mm]")
    ax[1].set_xlabel("t [s]")
    ax[0].legend(loc="best", fontsize="small", ncol=2)
    ax[1].legend(loc="best")
    plant = runs[0].result.options.describe("torque") if runs else ""
    fig.suptitle(f"Set-point move: joint angles and tip error\n{plant}", fontsize="medium")
    return _save(fig, Path(path), top=0.9)


def plot_error_series(runs: Sequence[TrackingRun], path: str | Path, title: str = "") -> Path:
    """Every run's tip position error |p_d - p| [mm] and orientation error [mrad] over time, overlaid."""
    plt = _pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for run in runs:
        r = run.result
        dist = np.linalg.norm(r.pose_desired[:, :3, 3] - r.pose[:, :3, 3], axis=1)
        ang = np.linalg.norm(orientation_errors(r.pose, r.pose_desired), axis=1)
        ax[0].plot(r.t, 1000.0 * dist, label=run.controller)
        ax[1].plot(r.t, 1000.0 * ang, label=run.controller)
    ax[0].set_yscale("log")
    ax[1].set_yscale("log")
    ax[0].set_ylabel("tip position error [mm]")
    ax[1].set_ylabel("orientation error [mrad]")
    ax[1].set_xlabel("t [s]")
    ax[0].legend(loc="best", fontsize="small", ncol=2)
    fig.suptitle(f"{title}\ntip error of every controller over time", fontsize="medium")
    return _save(fig, Path(path), top=0.9)


def plot_torques(runs: Sequence[TrackingRun], robot: RobotModel, path: str | Path, title: str = "") -> Path:
    """Joint torques [N m] of each run (one panel per joint) with the effort limits dashed."""
    plt = _pyplot()
    n = int(robot.n)
    cols = 2 if n > 1 else 1
    rows = (n + cols - 1) // cols
    fig, ax = plt.subplots(rows, cols, figsize=(11, 2.2 * rows + 1.0), sharex=True, squeeze=False)
    limit = np.asarray(robot.effort_limit, dtype=float)
    for j in range(n):
        a = ax[j // cols, j % cols]
        for run in runs:
            if run.result.torque is not None and np.any(np.isfinite(run.result.torque[:, j])):
                a.plot(run.result.t, run.result.torque[:, j], linewidth=0.9, label=run.controller)
        if np.isfinite(limit[j]):
            a.axhline(limit[j], color="red", linestyle="--", linewidth=0.8)
            a.axhline(-limit[j], color="red", linestyle="--", linewidth=0.8, label="effort limit")
        a.set_ylabel(f"tau{j + 1} [N m]")
    for a in ax[-1]:
        a.set_xlabel("t [s]")
    for j in range(n, rows * cols):
        ax[j // cols, j % cols].axis("off")
    ax[0, 0].legend(loc="best", fontsize="x-small", ncol=2)
    fig.suptitle(f"{title}\njoint torques (velocity controllers: the inner loop's)", fontsize="medium")
    return _save(fig, Path(path), top=0.9)


def arm_points(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """Points (k, 3) [m] to draw the chain through: the base origin, one point on each revolute
    joint's axis, the tip.

    The model exposes the tip pose and J only, so each revolute joint is drawn at the point of
    its axis nearest the tip, p - v_i x z_i (J column i = [z_i x (p - o_i); z_i]). For a planar
    arm whose axes are normal to the plane of motion these are the joint positions exactly;
    prismatic joints (w_i = 0) get no point.
    """
    g = np.asarray(robot.fk(q), dtype=float)
    J = np.asarray(robot.J(q), dtype=float)
    p = g[:3, 3]
    points = [np.zeros(3)]
    for i in range(J.shape[1]):
        v, z = J[:3, i], J[3:, i]
        if np.linalg.norm(z) > 1e-12:
            points.append(p - np.cross(v, z / np.linalg.norm(z)))
    points.append(p)
    return np.array(points)


def _planar(robot: RobotModel) -> bool:
    return int(robot.n) < 6


def _draw_arm(ax, pts: np.ndarray, planar: bool, **style):
    style.setdefault("marker", "o")
    if planar:
        return ax.plot(pts[:, 0], pts[:, 1], **style)
    return ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], **style)


def _arm_axes(plt, robot: RobotModel, size: tuple[float, float] = (6.5, 6)):
    fig = plt.figure(figsize=size)
    if _planar(robot):
        ax = fig.add_subplot(1, 1, 1)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    else:
        ax = fig.add_subplot(1, 1, 1, projection="3d")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
    return fig, ax


def _limits(ax, pts: np.ndarray, planar: bool) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, half = 0.5 * (lo + hi), 0.55 * float(np.max(hi - lo)) + 0.05
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    if not planar:
        ax.set_zlim(c[2] - half, c[2] + half)


def plot_arm(robot: RobotModel, poses: Sequence[np.ndarray], path: str | Path, title: str,
             labels: Sequence[str] | None = None) -> Path:
    """The chain drawn at each configuration of ``poses`` (see :func:`arm_points`), in the
    base frame (x-y for arms of fewer than six joints, 3-D otherwise)."""
    plt = _pyplot()
    fig, ax = _arm_axes(plt, robot)
    planar = _planar(robot)
    all_pts = []
    for k, q in enumerate(poses):
        pts = arm_points(robot, np.asarray(q, dtype=float))
        all_pts.append(pts)
        _draw_arm(ax, pts, planar, label=None if labels is None else labels[k])
    _limits(ax, np.vstack(all_pts), planar)
    if labels is not None:
        ax.legend(loc="best")
    ax.set_title(title, fontsize="medium")
    return _save(fig, Path(path), top=0.95)


def animate_runs(robot: RobotModel, results: Sequence[SimulationResult], labels: Sequence[str], path: str | Path,
                 title: str, frames: int = 40, fps: int = 10) -> Path:
    """An animated GIF (matplotlib's PillowWriter) of the arm in each run moving together, with
    the tip paths traced; ``frames`` evenly spaced ticks of the longest run."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    plt = _pyplot()
    fig, ax = _arm_axes(plt, robot)
    planar = _planar(robot)
    N = max(len(r.t) for r in results)
    ticks = np.unique(np.linspace(0, N - 1, frames).astype(int))
    pts = [[arm_points(robot, r.q[min(k, len(r.t) - 1)]) for k in ticks] for r in results]
    _limits(ax, np.vstack([p for run in pts for p in run]), planar)
    arms = [_draw_arm(ax, run[0], planar, label=label)[0] for run, label in zip(pts, labels)]
    traces = [_draw_arm(ax, run[0][-1:], planar, linewidth=0.8, marker=None, color=a.get_color())[0]
              for run, a in zip(pts, arms)]
    stamp = ax.set_title(title, fontsize="small")
    ax.legend(loc="best")

    def update(i: int):
        t = results[0].t[min(ticks[i], len(results[0].t) - 1)]
        for run, arm, trace in zip(pts, arms, traces):
            tip = np.array([p[-1] for p in run[: i + 1]])
            if planar:
                arm.set_data(run[i][:, 0], run[i][:, 1])
                trace.set_data(tip[:, 0], tip[:, 1])
            else:
                arm.set_data_3d(run[i][:, 0], run[i][:, 1], run[i][:, 2])
                trace.set_data_3d(tip[:, 0], tip[:, 1], tip[:, 2])
        stamp.set_text(f"{title}, t = {t:.2f} s")
        return [*arms, *traces, stamp]

    anim = FuncAnimation(fig, update, frames=len(ticks), blit=False)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out

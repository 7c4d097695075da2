"""Figures of the optimal-control examples (MPC run, trajectory optimisation), as PNG files."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .mpc import MPCRun
from .trajopt import TrajoptResult

__all__ = ["plot_mpc", "plot_trajopt"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.95))
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def _limit_lines(ax, limit: float, color: str) -> None:
    if np.isfinite(limit):
        for s in (-1.0, 1.0):
            ax.axhline(s * limit, color=color, linestyle=":", linewidth=0.8)


def plot_mpc(run: MPCRun, out_dir: str | Path) -> list[Path]:
    """mpc_path.png (tip path and reference), mpc_errors.png (tip error [mm], solve time
    [ms] against the period), mpc_torques.png (torques [N m] with their limits)."""
    plt = _pyplot()
    out = Path(out_dir)
    title = f"{run.robot}: MPC, horizon {run.options.horizon} x {run.options.dt * 1000:g} ms"
    files = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 5))
    for k, (i, j) in enumerate(((0, 1), (0, 2))):
        ax[k].plot(run.tip_ref[:, i], run.tip_ref[:, j], color="tab:orange", label="reference")
        ax[k].plot(run.tip[:, i], run.tip[:, j], color="tab:blue", linestyle="--", label="tip")
        ax[k].set_xlabel("xyz"[i] + " [m]")
        ax[k].set_ylabel("xyz"[j] + " [m]")
        ax[k].set_aspect("equal", adjustable="datalim")
    ax[0].legend(loc="best")
    fig.suptitle(f"{title}: tip path")
    files.append(_save(fig, out / "mpc_path.png"))

    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    ax[0].plot(run.t, 1000.0 * run.tip_error)
    ax[0].set_ylabel("tip error [mm]")
    ax[1].plot(run.t[:-1], 1000.0 * run.solve_time, label="solve (wall)")
    ax[1].plot(run.t[:-1], 1000.0 * run.eval_time, label="function evaluations (CPU)")
    ax[1].axhline(1000.0 * run.options.dt, color="gray", linestyle=":", label="control period")
    ax[1].set_ylabel("time per step [ms]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(loc="best")
    fig.suptitle(f"{title}: tracking error and solve time")
    files.append(_save(fig, out / "mpc_errors.png"))
    files.append(_torques(run.t[:-1], run.tau.T, run.limits.effort, f"{title}: torques", out / "mpc_torques.png"))
    return files


def _torques(t: np.ndarray, U: np.ndarray, effort: np.ndarray, title: str, path: Path) -> Path:
    plt = _pyplot()
    n = U.shape[0]
    fig, ax = plt.subplots(n, 1, figsize=(10, 1.6 * n + 1.2), sharex=True, squeeze=False)
    for j in range(n):
        ax[j, 0].step(t, U[j], where="post", color=f"C{j}")
        _limit_lines(ax[j, 0], effort[j], "red")
        ax[j, 0].set_ylabel(f"tau{j + 1} [N m]", fontsize="small")
    ax[-1, 0].set_xlabel("t [s]")
    fig.suptitle(f"{title} (dotted: limits)")
    return _save(fig, path)


def plot_trajopt(res: TrajoptResult, out_dir: str | Path) -> list[Path]:
    """trajopt.png: optimised and simulated joint positions and velocities; trajopt_torques.png."""
    plt = _pyplot()
    out = Path(out_dir)
    n = len(res.q_goal)
    title = f"{res.robot}: {res.options.mode}, T = {res.duration:.3f} s"
    fig, ax = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    for j in range(n):
        ax[0].plot(res.t, res.X[j], color=f"C{j}", label=f"q{j + 1}")
        ax[0].plot(res.t, res.simulated[j], color=f"C{j}", linestyle="--")
        ax[1].plot(res.t, res.X[n + j], color=f"C{j}")
        ax[1].plot(res.t, res.simulated[n + j], color=f"C{j}", linestyle="--")
        _limit_lines(ax[1], res.limits.velocity[j], f"C{j}")
    ax[0].set_ylabel("q [rad]")
    ax[1].set_ylabel("qd [rad/s]")
    ax[1].set_xlabel("t [s]")
    ax[0].legend(loc="best", ncol=4, fontsize="small")
    fig.suptitle(f"{title}: optimised (solid) and simulated on the plant (dashed); "
                 f"final error {res.final_error:.2e}")
    files = [_save(fig, out / "trajopt.png")]
    files.append(_torques(res.t[:-1], res.U, res.limits.effort, f"{title}: torques", out / "trajopt_torques.png"))
    return files

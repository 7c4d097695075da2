"""Adaptive against plain computed torque under an unmodelled payload, with the estimates over time.

Run from the repository root (writes adaptation.png, metrics.json and series.npz):

    python -m controllers.experiments.adaptation sawyer --payload 1 --out out/sawyer/adaptation

Both controllers follow the same reference on the same plant (the arm carrying ``payload`` kg
at the tip frame's origin, which neither model contains). The adaptive controller starts from
the description's parameters; the figure shows its estimates of the last link's mass and first
moments against the true values (description + payload, ``robot.with_payload``) and the torque
its estimate mispredicts along the run.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TextIO

import numpy as np

from ..adaptive import AdaptiveComputedTorque
from ..base import ControllerError, RobotModel, require_model
from ..simulation import PlantOptions, SimulationResult
from .poses import home_configuration
from .registry import Gains, make_reference, make_trajectory
from .tracking import TrackingRun, run_tracking

RATE_MAX = 1e4      # [Hz] the command line's --rate (main)

__all__ = ["AdaptationRun", "run_adaptation", "error_summary", "plot_adaptation", "main"]


@dataclass(frozen=True)
class AdaptationRun:
    """The two runs, the adaptive controller's estimates and the true parameters.

    estimates (N, 10 n): the estimate after each tick; true_parameters (10 n,): the plant's
    (description + payload); initial (10 n,): the description's; mispredicted (N, n) [N m]:
    Y(q, qd, v, a) (pi_hat - pi_true) at each tick, the torque the estimate gets wrong.
    """

    plain: TrackingRun
    adaptive: TrackingRun
    estimates: np.ndarray
    initial: np.ndarray
    true_parameters: np.ndarray
    parameter_names: tuple[str, ...]
    gravity_error: np.ndarray

    def summary(self) -> dict[str, object]:
        """metrics.json: both runs' summaries plus the rms over the run and its last half."""
        out: dict[str, object] = {}
        for run in (self.plain, self.adaptive):
            out[run.controller] = {**run.summary(), **error_summary(run.result)}
        last = self.estimates[-1]
        out["adaptive_computed_torque"]["final_estimate"] = dict(zip(self.parameter_names, map(float, last)))
        out["adaptive_computed_torque"]["true_parameters"] = dict(zip(self.parameter_names,
                                                                       map(float, self.true_parameters)))
        g = np.linalg.norm(self.gravity_error, axis=1)
        out["adaptive_computed_torque"]["gravity_error_initial"] = float(g[0])
        out["adaptive_computed_torque"]["gravity_error_final"] = float(g[-1])
        return out


def error_summary(result: SimulationResult) -> dict[str, float]:
    """rms tip position error [m] over the whole run and over its second half, and the max."""
    dist = np.linalg.norm(result.pose[:, :3, 3] - result.pose_desired[:, :3, 3], axis=1)
    h = len(dist) // 2
    return {"rms_position_error_all": float(np.sqrt(np.mean(dist ** 2))),
            "rms_position_error_last_half": float(np.sqrt(np.mean(dist[h:] ** 2))),
            "max_position_error_all": float(dist.max())}


def run_adaptation(robot: RobotModel, trajectory: str = "circle", payload: float = 1.0,
                   options: PlantOptions | None = None, gains: Gains = Gains(), time_scale: float = 1.0,
                   progress: TextIO | None = None) -> AdaptationRun:
    """computed_torque and adaptive_computed_torque on ``trajectory`` with a ``payload`` [kg]
    point mass at the tip origin (``options`` give the rest of the plant; their payload is
    replaced). gains: overrides for the adaptive controller (Kp = Lambda, Kv = K_D rate,
    adaptation = Gamma^-1)."""
    require_model(robot)
    base = options or PlantOptions()
    opts = replace(base, payload=float(payload))
    q0 = home_configuration(robot)
    reference = make_reference(robot, make_trajectory(trajectory, robot, q0, time_scale), q0, opts.rate)
    plain = run_tracking(robot, "computed_torque", trajectory, opts, time_scale, q0, progress, reference)
    adaptive = run_tracking(robot, "adaptive_computed_torque", trajectory, opts, time_scale, q0, progress, reference,
                            gains)
    ctrl = adaptive.controller_object
    if not isinstance(ctrl, AdaptiveComputedTorque):
        raise ControllerError("run_adaptation: adaptive_computed_torque did not build an AdaptiveComputedTorque")
    true = np.asarray(robot.with_payload(float(payload), np.zeros(3)).pi, dtype=float)[:ctrl.p]
    estimates = ctrl.history
    return AdaptationRun(plain, adaptive, estimates, ctrl.initial, true, tuple(robot.parameter_names[:ctrl.p]),
                         _gravity_error(robot, estimates, ctrl.initial, adaptive.result.q, true))


def _gravity_error(robot: RobotModel, estimates: np.ndarray, initial: np.ndarray, q: np.ndarray,
                   true: np.ndarray) -> np.ndarray:
    """G_hat(q) - G_true(q) = Y(q, 0, 0, 0) (pi_hat - pi_true) along the logged q [N m], (N, n),
    with the estimate used at each tick (the initial one at tick 0)."""
    zero = np.zeros(q.shape[1])
    used = np.vstack([initial[None, :], estimates[:-1]]) if len(estimates) else initial[None, :]
    return np.array([robot.regressor_slotine_li(x, zero, zero, zero) @ (p - true) for x, p in zip(q, used)])


def plot_adaptation(run: AdaptationRun, path: Path) -> Path:
    """adaptation.png: tip error of both controllers, the last link's mass and first-moment
    estimates against the true values (dashed), and |G_hat(q) - G_true(q)| over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = run.adaptive.result
    t = res.t
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for r in (run.plain, run.adaptive):
        d = np.linalg.norm(r.result.pose[:, :3, 3] - r.result.pose_desired[:, :3, 3], axis=1)
        ax[0].semilogy(r.result.t, np.maximum(1000 * d, 1e-6), label=r.controller)
    ax[0].set_ylabel("tip position error [mm]")
    ax[0].legend()
    last = slice(len(run.initial) - 10, len(run.initial) - 6)   # m, mx, my, mz of the last link
    est = np.vstack([run.initial[None, :], run.estimates])[:len(t)]
    for j, colour in zip(range(last.start, last.stop), ("C0", "C1", "C2", "C3")):
        ax[1].plot(t, est[:, j], color=colour, label=f"{run.parameter_names[j]} estimate")
        ax[1].axhline(run.true_parameters[j], color=colour, ls="--", lw=0.8)
    ax[1].set_ylabel("last link [kg, kg m]")
    ax[1].legend(fontsize=7, ncol=2, title="dashed: true (description + payload)", title_fontsize=7)
    ax[2].plot(t, np.linalg.norm(run.gravity_error, axis=1))
    ax[2].set_ylabel("|G_hat(q) - G_true(q)| [N m]")
    ax[2].set_xlabel("t [s]")
    fig.suptitle(run.adaptive.title().replace("adaptive_computed_torque", "adaptive vs plain computed torque"),
                 fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ROBOT [--trajectory NAME] [--payload KG] [--rate HZ] [--plant builtin|mujoco]
    [--kp LAMBDA] [--kv K] [--adaptation G] [--out DIR]; returns the exit status."""
    from generator.argtypes import number

    from ..commands import _numbers
    from ..simulation import PLANTS
    from .registry import TRAJECTORIES

    p = argparse.ArgumentParser(prog="python -m controllers.experiments.adaptation", description=__doc__.split("\n")[0])
    p.add_argument("robot", help="robot name or description file, e.g. sawyer")
    p.add_argument("--trajectory", default="circle", choices=list(TRAJECTORIES))
    p.add_argument("--payload", type=number(0, 1e4), default=1.0, help="unmodelled tip payload [kg] (default 1)")
    # The run keeps one estimate of every parameter per tick (and a regressor call each): at most
    # 10 kHz keeps a 10 s trajectory at 10^5 ticks, tens of MB for a 7-joint arm.
    p.add_argument("--rate", type=number(0, RATE_MAX, above=True), default=1000.0,
                   help=f"control rate [Hz] (default 1000, at most {RATE_MAX:g})")
    p.add_argument("--plant", choices=PLANTS, default="builtin", help="the simulated arm (default builtin)")
    p.add_argument("--kp", help="Lambda [1/s] (default 20)")
    p.add_argument("--kv", help="K_D rate [1/s], K_D = k M(q0) (default 20)")
    p.add_argument("--adaptation", help="Gamma^-1: a number, 10 per parameter kind or 10 n values")
    p.add_argument("--out", help="output folder (default out/<robot>/adaptation_<trajectory>)")
    args = p.parse_args(argv)
    import generator
    from ..commands import _write_series

    try:
        robot = generator.load(args.robot)
        gains = Gains(Kp=_numbers(args.kp, "--kp"), Kv=_numbers(args.kv, "--kv"),
                      adaptation=_numbers(args.adaptation, "--adaptation"))
        run = run_adaptation(robot, args.trajectory, args.payload, PlantOptions(rate=args.rate, plant=args.plant), gains,
                             progress=sys.stderr)
    except generator.GeneratorError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path("out") / robot.name / f"adaptation_{args.trajectory}"
    plot_adaptation(run, out / "adaptation.png")
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(run.summary(), indent=2) + "\n")
    _write_series(out / "series.npz", {r.controller: r.result.series() for r in (run.plain, run.adaptive)}
                  | {"adaptive_computed_torque_estimates": {"t": run.adaptive.result.t, "pi_hat": run.estimates}})
    print(f"{robot.name}, {args.trajectory}, unmodelled payload {args.payload:g} kg, {args.rate:g} Hz, "
          f"{args.plant} plant:")
    for r in (run.plain, run.adaptive):
        e = error_summary(r.result)
        print(f"  {r.controller:26s} rms {1000 * e['rms_position_error_all']:.3f} mm, last half "
              f"{1000 * e['rms_position_error_last_half']:.3f} mm, max {1000 * e['max_position_error_all']:.3f} mm")
    print(f"wrote adaptation.png, metrics.json and series.npz to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Computed torque before and after identification, on a "true" arm the model does not know.

The plant is a robot description other than the controller's (PlantOptions.plant_model): the
"true" robot of the identification experiment (generator.identify_experiment: the description
perturbed, plus a payload and joint friction). The same controller runs three times on the same
trajectory and plant, with three models:

* nominal: the published description (what a user starts with);
* identified: the description identified from an excitation run on the true robot;
* exact: the true description itself (the best any model can do);

and, as the baseline that needs no model beyond gravity, PD plus gravity compensation with the
nominal model. Reported: rms and max tip error [mm] of each, metrics.json and a figure.

    python -m controllers.experiments.identified sawyer --out out/identified
runs the identification experiment first (about two minutes for Sawyer), then the four runs.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Sequence, TextIO

import numpy as np

from ..simulation import PlantOptions
from .poses import home_configuration
from .registry import make_reference, make_trajectory
from .tracking import TrackingRun, run_tracking


@dataclass(frozen=True)
class IdentifiedLoop:
    """The four runs (nominal, identified, exact: computed torque; nominal: PD + gravity)."""

    runs: dict[str, TrackingRun]

    def metrics(self) -> dict[str, object]:
        out: dict[str, object] = {}
        for key, run in self.runs.items():
            out[key] = {"controller": run.controller,
                        "rms_tip_error_mm": 1e3 * float(run.metrics["rms_position_error"]),
                        "max_tip_error_mm": 1e3 * float(run.metrics["max_position_error"])}
        first = next(iter(self.runs.values()))
        out["plant"] = first.result.options.as_dict()
        return out


def run_identified_loop(nominal: str | Path, identified: str | Path, true: str | Path,
                        trajectory: str = "circle", options: PlantOptions | None = None,
                        progress: TextIO | None = None) -> IdentifiedLoop:
    """The four runs of the module docstring on ``trajectory``; nominal, identified and true are
    robot names or description files with the same joints (true is the plant)."""
    import generator
    opts = replace(options or PlantOptions(), plant_model=str(true))
    models = {"nominal": generator.load(nominal), "identified": generator.load(identified),
              "exact": generator.load(true)}
    base = models["nominal"]
    q0 = home_configuration(base)
    reference = make_reference(base, make_trajectory(trajectory, base, q0), q0, opts.rate)
    runs = {key: run_tracking(model, "computed_torque", trajectory, opts, q0=q0, progress=progress,
                              reference=reference)
            for key, model in models.items()}
    runs["pd_gravity (nominal)"] = run_tracking(base, "pd_gravity", trajectory, opts, q0=q0,
                                                progress=progress, reference=reference)
    return IdentifiedLoop(runs)


def plot(loop: IdentifiedLoop, path: Path) -> Path:
    """Tip error over time of the four runs (PNG, headless)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for key, run in loop.runs.items():
        res = run.result
        err = np.linalg.norm(res.pose[:, :3, 3] - res.pose_desired[:, :3, 3], axis=1)
        ax.plot(res.t, 1e3 * err, label=f"{key} ({run.controller})")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tip position error [mm]")
    ax.set_yscale("log")
    first = next(iter(loop.runs.values()))
    ax.set_title("Computed torque with the nominal, identified and exact model; the plant is the "
                 "true robot\n(its description holds the perturbation and payload) - "
                 + first.result.options.describe(first.result.output), fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    from generator.argtypes import seed

    from .registry import TRAJECTORIES
    p = argparse.ArgumentParser(prog="python -m controllers.experiments.identified",
                                description=__doc__.split("\n")[0])
    p.add_argument("robot", help="the nominal robot (a name or description file)")
    p.add_argument("--trajectory", default="circle", choices=list(TRAJECTORIES))
    p.add_argument("--out", default=None, help="output folder (default out/<robot>/identified)")
    p.add_argument("--seed", type=seed(), default=0, help="seed of the perturbation")
    args = p.parse_args(argv)
    from generator.identify_experiment import Perturbation, experiment
    out = Path(args.out or Path("out") / Path(args.robot).stem / "identified")
    exp = experiment(args.robot, Perturbation(seed=args.seed), out=out / "identification", plots=False)
    loop = run_identified_loop(args.robot, exp.identified_description, exp.true_description,
                               args.trajectory)
    metrics = loop.metrics()
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    plot(loop, out / "identified.png")
    for key in loop.runs:
        m = metrics[key]
        print(f"{key:<22} {m['controller']:<16} rms {m['rms_tip_error_mm']:8.3f} mm   "
              f"max {m['max_tip_error_mm']:8.3f} mm")
    print(f"wrote {out / 'metrics.json'} and {out / 'identified.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

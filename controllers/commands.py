"""Sub-commands demo, track, servo and compare for the project's cli.py.

``add_commands(sub)`` registers them on an argparse sub-parsers object; each sets
``func``, a handler ``(args) -> int`` returning the exit status. Errors the user can fix
(an unknown controller, an unreachable path) are ControllerErrors, which cli.py's
GeneratorError handler reports in one line.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from generator.argtypes import number as _number
from generator.argtypes import seed as _seed

from .base import ControllerError
from .simulation import PLANTS, VELOCITY_LOOPS, PlantOptions

__all__ = ["add_commands"]

_PROMPT = "Select feedback signal\n1: Joint Space\n2: Task Space"


def add_commands(subparsers: Any) -> None:
    """Register demo, track, servo and compare on ``subparsers`` (from ArgumentParser.add_subparsers)."""
    from .experiments import CONTROLLERS, TRAJECTORIES, VARIANTS

    p = subparsers.add_parser(
        "demo", help="joint-space vs task-space control of a set-point move (planar2)",
        description="Computed torque (joint space) moves the tip on a curve, resolved acceleration "
                    "(task space) on a straight line. Writes <control>.png, paths.png (both paths), "
                    "time series (joint angles, tip error), the arm drawn at start and goal, an animated "
                    "GIF of both moves, series.npz and metrics.json.")
    p.add_argument("robot", help="robot name or description file, e.g. planar2")
    p.add_argument("--control", choices=("joint", "task"),
                   help="feedback signal; read from standard input when omitted (asked again on a terminal)")
    p.add_argument("--no-gif", action="store_true", help="do not write the animated GIF")
    p.add_argument("--out", help="output folder (default out/<robot>/demo)")
    p.set_defaults(func=_demo)

    known = [*CONTROLLERS, *VARIANTS]
    p = subparsers.add_parser(
        "track", help="run one controller on one trajectory; write figures, series.npz and metrics.json",
        description="Simulates the controller on the generated dynamics and writes PNG figures, the time "
                    "series (series.npz) and metrics.json (errors in m and rad, every plant option).")
    p.add_argument("robot", help="robot name or description file, e.g. sawyer")
    p.add_argument("--controller", required=True, choices=known)
    p.add_argument("--trajectory", required=True, choices=list(TRAJECTORIES))
    p.add_argument("--gif", action="store_true", help="also write run.gif, the arm moving (slow for long runs)")
    p.add_argument("--out", help="output folder (default out/<robot>/<controller>_<trajectory>)")
    _run_arguments(p)
    p.set_defaults(func=_track)

    p = subparsers.add_parser(
        "servo", help="visual servoing of a marker moving through seven segments",
        description="A camera sees the marker at --camera-rate with one frame of latency; the workspace "
                    "velocity controller follows it, and the other controllers for comparison.")
    p.add_argument("robot", help="robot name or description file, e.g. sawyer")
    p.add_argument("--controllers", help=f"comma-separated subset of: {', '.join(known)} (default all but variants)")
    p.add_argument("--camera-rate", type=_number(0, 1e4, above=True), default=30.0, help="camera frames per second [Hz] (default 30)")
    p.add_argument("--camera-noise", type=_number(0, 1), default=0.0005, help="marker position noise [m] (default 0.0005)")
    p.add_argument("--out", help="output folder (default out/<robot>/servo)")
    _run_arguments(p, trajectory=False)
    p.set_defaults(func=_servo)

    p = subparsers.add_parser(
        "compare", help="run every controller on one trajectory and tabulate the errors",
        description="Prints a Markdown table and writes table.md, metrics.json, comparison.png, "
                    "tip_errors.png (every controller's tip error over time) and series.npz.")
    p.add_argument("robot", help="robot name or description file, e.g. sawyer")
    p.add_argument("--trajectory", default="circle", choices=list(TRAJECTORIES), help="default circle")
    p.add_argument("--controllers", help=f"comma-separated subset of: {', '.join(known)} "
                                         "(default all but the variant computed_torque_as_printed)")
    p.add_argument("--out", help="output folder (default out/<robot>/compare_<trajectory>)")
    _run_arguments(p)
    p.set_defaults(func=_compare)


def _run_arguments(p: argparse.ArgumentParser, trajectory: bool = True) -> None:
    g = p.add_argument_group("controller")
    g.add_argument("--kp", help="position gain: a number or comma-separated per joint / per task row "
                                "(default: the controller's)")
    g.add_argument("--kv", help="velocity gain, like --kp")
    g.add_argument("--frame", choices=("tip", "spatial", "body"),
                   help="workspace_velocity: coordinates the gain multiplies (default tip)")
    if trajectory:
        g.add_argument("--time-scale", type=_number(0, 100, above=True), default=1.0,
                       help="multiply the trajectory's duration (below 1: faster; default 1)")
        g.add_argument("--q0", help="start configuration [rad], comma-separated, e.g. --q0=-0.4,1.6 "
                                    "(default: the robot's home pose)")
    g = p.add_argument_group("simulated arm")
    g.add_argument("--plant", choices=PLANTS, default="builtin",
                   help="'builtin' (the generated dynamics, RK4) or 'mujoco' (MuJoCo on the robot's URDF; "
                        "optional extra: pip install robot-dyngen[mujoco])")
    g.add_argument("--rate", type=_number(0, 1e5, above=True), default=1000.0, help="control rate [Hz] (default 1000)")
    g.add_argument("--substeps", type=_number(1, 1000, integer=True), default=1, help="RK4 (and inner velocity loop) steps per control period")
    g.add_argument("--payload", type=_number(0, 1e4), default=0.0, help="unmodelled tip payload [kg] (default 0)")
    g.add_argument("--model-error", type=_number(0, 0.9), default=0.0,
                   help="plant rigid-body dynamics = model's x (1 + d), d uniform in [-E, E] from --seed (default 0)")
    g.add_argument("--plant-model", help="robot name or description file generated as the plant (same joints, "
                                        "other parameters; default: the controller's model)")
    g.add_argument("--viscous-error", type=_number(0, 1e4), default=0.0, help="unmodelled viscous friction [N m s/rad] per joint")
    g.add_argument("--coulomb-error", type=_number(0, 1e4), default=0.0, help="unmodelled Coulomb friction [N m] per joint")
    g.add_argument("--command-delay", type=_number(0, 10000, integer=True), default=0, help="ticks before a command reaches the arm (default 0)")
    g.add_argument("--measurement-delay", type=_number(0, 10000, integer=True), default=0, help="ticks by which the measured state is old")
    g.add_argument("--q-noise", type=_number(0, 10), default=0.0, help="joint position noise std [rad] (default 0)")
    g.add_argument("--qd-noise", type=_number(0, 10), default=0.0, help="joint velocity noise std [rad/s] (default 0)")
    g.add_argument("--velocity-loop", choices=VELOCITY_LOOPS, default="arm",
                   help="velocity-controlled arm: 'arm' (inner PI loop on the dynamics) or 'ideal' (kinematic)")
    g.add_argument("--velocity-bandwidth", type=_number(0, 1e4, above=True), default=10.0,
                   help="bandwidth of the inner velocity loop [Hz] (default 10)")
    g.add_argument("--velocity-lag", type=_number(0, 100), default=0.0,
                   help="with --velocity-loop ideal: first-order lag time constant [s] (default 0)")
    g.add_argument("--no-torque-limits", action="store_true", help="do not clip torques to the effort limits")
    g.add_argument("--seed", type=_seed(), default=0, help="random seed of the noise and the model error (default 0)")


def _options(args: argparse.Namespace) -> PlantOptions:
    return PlantOptions(rate=args.rate, substeps=args.substeps, payload=args.payload, model_error=args.model_error,
                        viscous_error=args.viscous_error, coulomb_error=args.coulomb_error,
                        command_delay=args.command_delay, measurement_delay=args.measurement_delay,
                        q_noise=args.q_noise, qd_noise=args.qd_noise, velocity_loop=args.velocity_loop,
                        velocity_bandwidth=args.velocity_bandwidth, velocity_lag=args.velocity_lag,
                        torque_limits=not args.no_torque_limits, seed=args.seed, plant_model=args.plant_model,
                        plant=args.plant)


def _numbers(text: str | None, flag: str) -> float | np.ndarray | None:
    """A scalar or a comma-separated vector from the command line (never evaluated)."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ControllerError(f"{flag}: expected a number or comma-separated numbers, got {text!r}") from None
    if not values:
        raise ControllerError(f"{flag}: expected a number or comma-separated numbers, got {text!r}")
    return values[0] if len(values) == 1 else np.array(values)


def _gains(args: argparse.Namespace, names: list[str]) -> dict[str, Any]:
    """The --kp/--kv/--frame overrides for each controller that has such a gain."""
    from .experiments import Gains

    kp, kv = _numbers(args.kp, "--kp"), _numbers(args.kv, "--kv")
    out = {}
    for name in names:
        if name == "joint_velocity_ff":
            continue   # open loop: nothing to override
        out[name] = Gains(Kp=kp, Kv=None if name == "workspace_velocity" else kv,
                          frame=args.frame if name == "workspace_velocity" else None)
    return out


def _start(args: argparse.Namespace, robot: Any) -> np.ndarray | None:
    q0 = _numbers(getattr(args, "q0", None), "--q0")
    if q0 is None:
        return None
    q0 = np.atleast_1d(np.asarray(q0, dtype=float))
    if q0.shape != (robot.n,):
        raise ControllerError(f"--q0: {robot.name} has {robot.n} joints, got {q0.size} values")
    return q0


def _names(text: str | None) -> list[str] | None:
    if not text:
        return None
    from .experiments import CONTROLLERS, VARIANTS

    known = [*CONTROLLERS, *VARIANTS]
    names = [s.strip() for s in text.split(",") if s.strip()]
    unknown = [s for s in names if s not in known]
    if unknown:
        raise ControllerError(f"unknown controllers {', '.join(unknown)}; known: {', '.join(known)}")
    return names


def _load(robot: str) -> Any:
    import generator

    return generator.load(robot)


def _write_json(path: Path, data: object) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")


def _write_series(path: Path, series: dict[str, dict[str, np.ndarray]]) -> None:
    """series.npz: for each run (controller), its arrays as ``<run>/<name>`` (see SimulationResult.series)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **{f"{run}/{key}": value for run, arrays in series.items() for key, value in arrays.items()})


_ANSWERS = {"1": "joint", "2": "task"}


def _ask_control() -> str | None:
    """The answer to the prompt: one line read from standard input (a pipe or a terminal). On a
    terminal a wrong answer is asked again; piped input gets one chance. None: no valid answer."""
    while True:
        print(_PROMPT, flush=True)
        line = sys.stdin.readline()
        if not line:
            return None
        answer = _ANSWERS.get(line.strip())
        if answer is not None or not sys.stdin.isatty():
            return answer
        print(f"please answer 1 or 2 (got {line.strip()!r})")


def _demo(args: argparse.Namespace) -> int:
    control = args.control
    if control is None:
        import generator

        generator.read(args.robot)   # an unknown robot is reported before anything is asked
        control = _ask_control()
        if control is None:
            print("error: demo: answer 1 (Joint Space) or 2 (Task Space) on standard input, or pass "
                  "--control joint (joint space, computed torque) or --control task (task space, resolved "
                  "acceleration); with the option: --control joint|task", file=sys.stderr)
            return 2
    return _demo_run(args, control)


def _demo_run(args: argparse.Namespace, control: str) -> int:
    from .experiments import run_demo
    from .plotting import animate_runs, plot_arm, plot_demo, plot_demo_series

    robot = _load(args.robot)
    out = Path(args.out) if args.out else Path("out") / robot.name / "demo"
    runs = {c: run_demo(robot, c) for c in ("joint", "task")}
    chosen = runs[control]
    files = [plot_demo([chosen], out / f"{control}.png"), plot_demo([runs["joint"], runs["task"]], out / "paths.png"),
             plot_demo_series([runs["joint"], runs["task"]], out / "series.png"),
             plot_arm(robot, [chosen.result.q[0], chosen.result.q[-1]], out / "arm.png",
                      f"{robot.name}: the arm at the start and at the goal ({control} space)", ["start", "goal"])]
    if not args.no_gif:
        files.append(animate_runs(robot, [runs["joint"].result, runs["task"].result], ["joint space", "task space"],
                                  out / "demo.gif", f"{robot.name}: set-point move"))
    _write_series(out / "series.npz", {c: d.result.series() for c, d in runs.items()})
    summary = {c: {"max_line_deviation": d.max_line_deviation, "final_error": d.final_error,
                   "start": d.start.tolist(), "goal": d.goal.tolist()} for c, d in runs.items()}
    _write_json(out / "metrics.json", {"robot": robot.name, "control": control, "runs": summary,
                                       "plant": chosen.result.options.as_dict()})
    label = "joint space (computed torque)" if control == "joint" else "task space (resolved acceleration)"
    print(f"{robot.name}, {label}: largest distance of the tip from the straight line "
          f"{1000 * chosen.max_line_deviation:.2f} mm, final error {1000 * chosen.final_error:.3f} mm")
    print(f"figures: {', '.join(str(f) for f in files)}")
    return 0


def _track(args: argparse.Namespace) -> int:
    from .experiments import format_table, run_tracking
    from .plotting import animate_runs, plot_tracking

    robot = _load(args.robot)
    out = Path(args.out) if args.out else Path("out") / robot.name / f"{args.controller}_{args.trajectory}"
    gains = _gains(args, [args.controller]).get(args.controller)
    kwargs = {} if gains is None else {"gains": gains}
    run = run_tracking(robot, args.controller, args.trajectory, _options(args), time_scale=args.time_scale,
                       q0=_start(args, robot), progress=sys.stderr, **kwargs)
    files = plot_tracking(run, out, robot)
    if args.gif:
        files.append(animate_runs(robot, [run.result], [run.controller], out / "run.gif", run.title()))
    summary = run.summary()
    _write_json(out / "metrics.json", summary)
    _write_series(out / "series.npz", {run.controller: run.result.series()})
    print(format_table([summary], title=run.title().replace("\n", "; ")))
    print(f"wrote {len(files)} figures, series.npz and metrics.json to {out}")
    return 0


def _servo(args: argparse.Namespace) -> int:
    from .experiments import CONTROLLERS, format_table, run_servo
    from .plotting import plot_comparison, plot_servo

    names = _names(args.controllers) or list(CONTROLLERS)
    robot = _load(args.robot)
    out = Path(args.out) if args.out else Path("out") / robot.name / "servo"
    options = _options(args)
    runs = run_servo(robot, names, options, camera_rate=args.camera_rate, noise=args.camera_noise,
                     progress=sys.stderr, gains=_gains(args, names))
    rows = [r.metrics for r in runs]
    title = (f"{robot.name}: visual servoing, camera {args.camera_rate:g} Hz, noise {1000 * args.camera_noise:g} mm\n"
             f"{options.describe()}")
    plot_servo(runs, out / "servo.png", title)
    plot_comparison(rows, out / "comparison.png", title)
    _write_json(out / "metrics.json", rows)
    _write_series(out / "series.npz", {r.controller: r.result.series() for r in runs})
    table = format_table(rows, title=title.replace("\n", "; "))
    (out / "table.md").write_text(table + "\n")
    print(table)
    print(f"wrote servo.png, comparison.png, table.md, series.npz and metrics.json to {out}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from .experiments import CONTROLLERS, format_table, run_comparison
    from .plotting import plot_comparison, plot_error_series, plot_torques

    names = _names(args.controllers) or list(CONTROLLERS)
    robot = _load(args.robot)
    out = Path(args.out) if args.out else Path("out") / robot.name / f"compare_{args.trajectory}"
    options = _options(args)
    runs = run_comparison(robot, args.trajectory, names, options, time_scale=args.time_scale, progress=sys.stderr,
                          q0=_start(args, robot), gains=_gains(args, names))
    rows = [r.summary() for r in runs]
    title = f"{robot.name}: {args.trajectory} (time scale {args.time_scale:g})\n{options.describe()}"
    plot_comparison(rows, out / "comparison.png", title)
    plot_error_series(runs, out / "tip_errors.png", title)
    plot_torques(runs, robot, out / "torques.png", title)
    _write_json(out / "metrics.json", rows)
    _write_series(out / "series.npz", {r.controller: r.result.series() for r in runs})
    table = format_table(rows, title=title.replace("\n", "; "))
    (out / "table.md").write_text(table + "\n")
    print(table)
    print(f"wrote comparison.png, tip_errors.png, torques.png, table.md, series.npz and metrics.json to {out}")
    return 0

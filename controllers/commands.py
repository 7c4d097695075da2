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

from .base import ControllerError
from .simulation import PlantOptions

__all__ = ["add_commands"]

_PROMPT = "Select feedback signal\n1: Joint Space\n2: Task Space"


def add_commands(subparsers: Any) -> None:
    """Register demo, track, servo and compare on ``subparsers`` (from ArgumentParser.add_subparsers)."""
    from .experiments import CONTROLLERS, TRAJECTORIES

    p = subparsers.add_parser(
        "demo", help="seed 000: joint-space vs task-space control of a set-point move (planar2)",
        description="Computed torque (joint space) moves the tip on a curve, resolved acceleration "
                    "(task space) on a straight line. Writes <control>.png and paths.png (both paths).")
    p.add_argument("robot", help="robot name or description file, e.g. planar2")
    p.add_argument("--control", choices=("joint", "task"),
                   help="feedback signal; asked interactively when omitted on a terminal")
    p.add_argument("--out", help="output folder (default out/<robot>/demo)")
    p.set_defaults(func=_demo)

    p = subparsers.add_parser(
        "track", help="run one controller on one trajectory; write figures and metrics.json",
        description="Simulates the controller on the generated dynamics and writes PNG figures and "
                    "metrics.json (errors in m and rad).")
    p.add_argument("robot", help="robot name or description file, e.g. sawyer")
    p.add_argument("--controller", required=True, choices=list(CONTROLLERS))
    p.add_argument("--trajectory", required=True, choices=list(TRAJECTORIES))
    p.add_argument("--out", help="output folder (default out/<robot>/<controller>_<trajectory>)")
    _plant_arguments(p)
    p.set_defaults(func=_track)

    p = subparsers.add_parser(
        "servo", help="seed 001: visual servoing of a marker moving through seven segments",
        description="A camera sees the marker at --camera-rate with one frame of latency; the workspace "
                    "velocity controller follows it, and the other controllers for comparison.")
    p.add_argument("robot", help="robot name or description file, e.g. sawyer")
    p.add_argument("--controllers", help=f"comma-separated subset of: {', '.join(CONTROLLERS)} (default all)")
    p.add_argument("--camera-rate", type=float, default=30.0, help="camera frames per second [Hz] (default 30)")
    p.add_argument("--camera-noise", type=float, default=0.0005, help="marker position noise [m] (default 0.0005)")
    p.add_argument("--out", help="output folder (default out/<robot>/servo)")
    _plant_arguments(p)
    p.set_defaults(func=_servo)

    p = subparsers.add_parser(
        "compare", help="run every controller on one trajectory and tabulate the errors",
        description="Prints a Markdown table and writes table.md, metrics.json and comparison.png.")
    p.add_argument("robot", help="robot name or description file, e.g. sawyer")
    p.add_argument("--trajectory", default="circle", choices=list(TRAJECTORIES), help="default circle")
    p.add_argument("--controllers", help=f"comma-separated subset of: {', '.join(CONTROLLERS)} (default all)")
    p.add_argument("--out", help="output folder (default out/<robot>/compare_<trajectory>)")
    _plant_arguments(p)
    p.set_defaults(func=_compare)


def _plant_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("simulated arm")
    g.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    g.add_argument("--substeps", type=int, default=1, help="RK4 steps per control period (default 1)")
    g.add_argument("--payload", type=float, default=0.0, help="unmodelled tip payload [kg] (default 0)")
    g.add_argument("--q-noise", type=float, default=0.0, help="joint position noise std [rad] (default 0)")
    g.add_argument("--qd-noise", type=float, default=0.0, help="joint velocity noise std [rad/s] (default 0)")
    g.add_argument("--velocity-lag", type=float, default=0.0,
                   help="time constant of the velocity loop [s] for velocity controllers (default 0)")
    g.add_argument("--no-torque-limits", action="store_true", help="do not clip torques to the effort limits")
    g.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")


def _options(args: argparse.Namespace) -> PlantOptions:
    return PlantOptions(rate=args.rate, substeps=args.substeps, payload=args.payload, q_noise=args.q_noise,
                        qd_noise=args.qd_noise, velocity_lag=args.velocity_lag,
                        torque_limits=not args.no_torque_limits, seed=args.seed)


def _names(text: str | None) -> list[str] | None:
    if not text:
        return None
    from .experiments import CONTROLLERS

    names = [s.strip() for s in text.split(",") if s.strip()]
    unknown = [s for s in names if s not in CONTROLLERS]
    if unknown:
        raise ControllerError(f"unknown controllers {', '.join(unknown)}; known: {', '.join(CONTROLLERS)}")
    return names


def _load(robot: str) -> Any:
    import generator

    return generator.load(robot)


def _write_json(path: Path, data: object) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")


def _ask_control() -> str | None:
    print(_PROMPT)
    try:
        answer = input().strip()
    except EOFError:
        return None
    return {"1": "joint", "2": "task"}.get(answer)


def _demo(args: argparse.Namespace) -> int:
    control = args.control
    if control is None:
        from generator.robots import resolve
        resolve(args.robot)   # an unknown robot is reported before anything is asked
        if not sys.stdin.isatty():
            print("error: demo: no terminal to ask on; pass --control joint (joint space, computed "
                  "torque) or --control task (task space, resolved acceleration)", file=sys.stderr)
            return 2
        control = _ask_control()
        if control is None:
            print("error: demo: answer 1 (Joint Space) or 2 (Task Space), or pass --control joint|task",
                  file=sys.stderr)
            return 2
    return _demo_run(args, control)


def _demo_run(args: argparse.Namespace, control: str) -> int:
    from .experiments import run_demo
    from .plotting import plot_demo

    robot = _load(args.robot)
    out = Path(args.out) if args.out else Path("out") / robot.name / "demo"
    runs = {c: run_demo(robot, c) for c in ("joint", "task")}
    chosen = runs[control]
    plot_demo([chosen], out / f"{control}.png")
    plot_demo([runs["joint"], runs["task"]], out / "paths.png")
    summary = {c: {"max_line_deviation": d.max_line_deviation, "final_error": d.final_error,
                   "start": d.start.tolist(), "goal": d.goal.tolist()} for c, d in runs.items()}
    _write_json(out / "metrics.json", {"robot": robot.name, "control": control, "runs": summary})
    label = "joint space (computed torque)" if control == "joint" else "task space (resolved acceleration)"
    print(f"{robot.name}, {label}: largest distance of the tip from the straight line "
          f"{1000 * chosen.max_line_deviation:.2f} mm, final error {1000 * chosen.final_error:.3f} mm")
    print(f"figures: {out / (control + '.png')}, {out / 'paths.png'}")
    return 0


def _track(args: argparse.Namespace) -> int:
    from .experiments import format_table, run_tracking
    from .plotting import plot_tracking

    robot = _load(args.robot)
    out = Path(args.out) if args.out else Path("out") / robot.name / f"{args.controller}_{args.trajectory}"
    run = run_tracking(robot, args.controller, args.trajectory, _options(args), progress=sys.stderr)
    files = plot_tracking(run, out)
    summary = run.summary()
    _write_json(out / "metrics.json", summary)
    print(format_table([summary]))
    print(f"wrote {len(files)} figures and metrics.json to {out}")
    return 0


def _servo(args: argparse.Namespace) -> int:
    from .experiments import format_table, run_servo
    from .plotting import plot_comparison, plot_servo

    names = _names(args.controllers)
    robot = _load(args.robot)
    out = Path(args.out) if args.out else Path("out") / robot.name / "servo"
    runs = run_servo(robot, names, _options(args), camera_rate=args.camera_rate,
                     noise=args.camera_noise, progress=sys.stderr)
    rows = [r.metrics for r in runs]
    plot_servo(runs, out / "servo.png")
    plot_comparison(rows, out / "comparison.png", f"{robot.name}: visual servoing")
    _write_json(out / "metrics.json", rows)
    table = format_table(rows)
    (out / "table.md").write_text(table + "\n")
    print(table)
    print(f"wrote servo.png, comparison.png, table.md and metrics.json to {out}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from .experiments import format_table, run_comparison
    from .plotting import plot_comparison

    names = _names(args.controllers)
    robot = _load(args.robot)
    out = Path(args.out) if args.out else Path("out") / robot.name / f"compare_{args.trajectory}"
    runs = run_comparison(robot, args.trajectory, names, _options(args), progress=sys.stderr)
    rows = [r.summary() for r in runs]
    plot_comparison(rows, out / "comparison.png", f"{robot.name}: {args.trajectory}")
    _write_json(out / "metrics.json", rows)
    table = format_table(rows)
    (out / "table.md").write_text(table + "\n")
    print(table)
    print(f"wrote comparison.png, table.md and metrics.json to {out}")
    return 0

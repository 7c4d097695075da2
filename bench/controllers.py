"""Controller and simulator benchmark (issues 3 and 11): one control tick and 10 s of closed loop.

For each controller on a 7-joint arm (default sawyer): the median time of one
``controller.command(q, qd, reference)`` call from Python at states along a circle, and the
wall time of simulating 10 s at 1 kHz (RK4, one substep) on the generated forward dynamics
(velocity controllers behind the inner velocity loop of the velocity-controlled arm). For the
task-space controllers, whose tick is one call of the model's compiled "task" group, the same
tick on the NumPy path (``numpy_command``) is timed beside it.
Targets: issue 11 (6), every tick at most 10 us on a 7-joint arm; issue 3, 10 s at 1 kHz in at
most a few seconds. Ticks are medians over 15 runs of 200 states; on a shared machine they vary.

    python bench/controllers.py [ROBOT]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import generator  # noqa: E402
from controllers.experiments import (CONTROLLERS, home_configuration, make_controller,  # noqa: E402
                                     make_reference, make_trajectory, run_tracking)
from controllers.base import Reference  # noqa: E402
from controllers.simulation import PlantOptions  # noqa: E402
from controllers.trajectories import TaskSample  # noqa: E402


TICK_TARGET_US = 10.0   # issue 11, target 6


def tick_us(command, states, refs, repeats: int = 15) -> float:
    """Median over ``repeats`` runs of the mean time per command(q, qd, ref) over all states [us]."""
    runs = []
    for _ in range(repeats):
        t = time.perf_counter()
        for (q, qd), ref in zip(states, refs):
            command(q, qd, ref)
        runs.append((time.perf_counter() - t) / len(states) * 1e6)
    return statistics.median(runs)


def singular_ticks(robot, q0: np.ndarray) -> float:
    """Ticks of the task-space controllers at q = 0 (on sawyer the arm stretched out: J J^T nearly
    singular, so the damped pseudo-inverse needs the smallest eigenvalue and a second call)."""
    q = np.zeros(robot.n)
    J = robot.J(q)
    lam = float(np.linalg.eigvalsh(J @ J.T)[0])
    rng = np.random.default_rng(1)
    states = [(q, rng.normal(0, 1e-2, robot.n)) for _ in range(50)]
    ref = Reference(task=TaskSample(robot.fk(q0), np.zeros(6), np.zeros(6)))
    refs = [ref] * len(states)
    worst = 0.0
    for cname in ("resolved_acceleration", "workspace_velocity"):
        ctrl = make_controller(cname, robot, q0)
        if getattr(ctrl, "compiled", False):
            us = tick_us(ctrl.command, states, refs)
            worst = max(worst, us)
            print(f"{cname + ' at q = 0':<28} {us:9.1f} "
                  f"{tick_us(ctrl.numpy_command, states, refs):16.1f}   (smallest eigenvalue of J J^T "
                  f"{lam:.2g}, epsilon^2 {ctrl.epsilon ** 2:.2g})")
    return worst


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", nargs="?", default="sawyer", metavar="ROBOT",
                        help="name in robots/ or description path (default: sawyer)")
    name = parser.parse_args(argv).robot
    robot = generator.load(name, verbose=False)
    q0 = home_configuration(robot)
    reference = make_reference(robot, make_trajectory("circle", robot, q0), q0, 1000.0)
    times = np.linspace(0.5, reference.duration - 0.5, 200)
    refs = [reference.at(t) for t in times]
    rng = np.random.default_rng(0)
    states = [(r.joint.q + rng.normal(0, 1e-3, robot.n) if r.joint is not None else q0,
               rng.normal(0, 1e-2, robot.n)) for r in refs]
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}; robot {name} ({robot.n} joints)")
    print(f"{'controller':<28} {'tick [us]':>9} {'NumPy path [us]':>16} {'10 s at 1 kHz [s]':>18} "
          f"{'rms error [mm]':>15}")
    worst = 0.0
    for cname in CONTROLLERS:
        ctrl = make_controller(cname, robot, q0)
        us = tick_us(ctrl.command, states, refs)
        worst = max(worst, us)
        numpy_us = (f"{tick_us(ctrl.numpy_command, states, refs):16.1f}" if getattr(ctrl, "compiled", False)
                    else f"{'-':>16}")
        t = time.perf_counter()
        run = run_tracking(robot, cname, "circle", PlantOptions(rate=1000.0), q0=q0, reference=reference)
        wall = time.perf_counter() - t
        print(f"{cname:<28} {us:9.1f} {numpy_us} {wall:18.2f} {run.metrics['rms_position_error'] * 1e3:15.4f}")
    worst_singular = singular_ticks(robot, q0)
    verdict = lambda us: "met" if us <= TICK_TARGET_US else "NOT met"  # noqa: E731
    print(f"target (issue 11): every tick at most {TICK_TARGET_US:.0f} us on a 7-joint arm: worst along the "
          f"circle {worst:.1f} us, {verdict(worst)}; worst at q = 0 {worst_singular:.1f} us, "
          f"{verdict(worst_singular)}")
    print(f"target (issue 3): 10 s at 1 kHz in a few seconds (the circle run is {reference.duration + 1.0:.0f} s "
          "of simulated time)")
    print("ticks are medians; the machine may be shared (other processes change them)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

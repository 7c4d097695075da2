"""Cost of the on-demand groups against Pinocchio, measured in one run (ratios, medians).

    python bench/groups.py [--robots sawyer,panda_urdf] [--repeat 2000]

For each robot: the regressor against pin.computeJointTorqueRegressor; the parameter-dependent
calls (robot.with_parameters(pi).M, ...) against the fixed-parameter calls; the analytic
derivatives against pin.computeRNEADerivatives / computeABADerivatives; and the time to
generate each group (a fresh build in a temporary folder). URDF robots only (Pinocchio reads the
same file). Prints a Markdown table; timings are medians of 7 rounds of --repeat calls each.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path
from statistics import median
from typing import Any, Callable

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import generator  # noqa: E402
from generator.model import Model  # noqa: E402


def per_call(f: Callable[[], Any], repeat: int) -> float:
    """Median over 7 rounds of the time of one call [us]."""
    rounds = []
    for _ in range(7):
        t = time.perf_counter()
        for _ in range(repeat):
            f()
        rounds.append((time.perf_counter() - t) / repeat * 1e6)
    return median(rounds)


def bench_robot(name: str, repeat: int) -> list[tuple[str, float, float]]:
    import pinocchio as pin
    from oracle import oracle_from_file
    tmp = Path(tempfile.mkdtemp(prefix="bench-groups-"))
    try:
        t = time.perf_counter()
        robot = generator.load(name, out=tmp)
        core_s = time.perf_counter() - t
        times = {}
        for group in ("parameters", "derivatives"):
            t = time.perf_counter()
            robot.group(group)
            times[group] = time.perf_counter() - t
        oracle = oracle_from_file(Path(robot.manifest.source))
        model, data = oracle.model, oracle.data
        rng = np.random.default_rng(0)
        q, qd, qdd = (rng.uniform(-1, 1, robot.n) for _ in range(3))
        tau = robot.inverse_dynamics(q, qd, qdd)
        other = robot.with_parameters(robot.parameters * 1.1)
        rows = [
            ("regressor vs computeJointTorqueRegressor",
             per_call(lambda: robot.regressor(q, qd, qdd), repeat),
             per_call(lambda: pin.computeJointTorqueRegressor(model, data, q, qd, qdd), repeat)),
            ("with_parameters(pi).M vs M", per_call(lambda: other.M(q), repeat),
             per_call(lambda: robot.M(q), repeat)),
            ("with_parameters(pi).C vs C", per_call(lambda: other.C(q, qd), repeat),
             per_call(lambda: robot.C(q, qd), repeat)),
            ("with_parameters(pi).inverse_dynamics vs inverse_dynamics",
             per_call(lambda: other.inverse_dynamics(q, qd, qdd), repeat),
             per_call(lambda: robot.inverse_dynamics(q, qd, qdd), repeat)),
            ("with_parameters(pi).forward_dynamics vs forward_dynamics",
             per_call(lambda: other.forward_dynamics(q, qd, tau), repeat),
             per_call(lambda: robot.forward_dynamics(q, qd, tau), repeat)),
            ("inverse_dynamics_derivatives vs computeRNEADerivatives",
             per_call(lambda: robot.inverse_dynamics_derivatives(q, qd, qdd), repeat),
             per_call(lambda: pin.computeRNEADerivatives(model, data, q, qd, qdd), repeat)),
            ("forward_dynamics_derivatives vs computeABADerivatives",
             per_call(lambda: robot.forward_dynamics_derivatives(q, qd, tau), repeat),
             per_call(lambda: pin.computeABADerivatives(model, data, q, qd, tau), repeat)),
        ]
        print(f"\n{name}: {robot.n} joints; generation: core {core_s:.1f} s, parameters "
              f"{times['parameters']:.1f} s, derivatives {times['derivatives']:.1f} s")
        ops = {**robot.group("parameters").manifest.functions,
               **robot.group("derivatives").manifest.functions}
        print("operations: " + ", ".join(f"{k} {v.operations}" for k, v in ops.items()))
        return rows
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default="sawyer", help="comma-separated URDF robots")
    p.add_argument("--repeat", type=int, default=2000)
    args = p.parse_args(argv)
    for name in args.robots.split(","):
        rows = bench_robot(name, args.repeat)
        print("\n| call | ours [us] | reference [us] | ratio |\n|---|---|---|---|")
        for what, ours, ref in rows:
            print(f"| {what} | {ours:.2f} | {ref:.2f} | {ours / ref:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

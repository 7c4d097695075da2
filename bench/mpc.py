"""MPC benchmark (issue 14): solve time of the tracking MPC on the Panda, by derivative source.

A short closed-loop run (default 20 steps of 20 ms, horizon 10, a 0.05 m circle at one lap
per 2 s) per variant; the same problem, warm start and IPOPT options in each:

- ad:       the NLP expanded into one SX graph over robot.casadi("forward_dynamics"); the
            derivatives (Jacobian, exact Hessian of the Lagrangian) by CasADi's symbolic AD,
            evaluated by CasADi's virtual machine.
- ad-mx:    not expanded: CasADi's AD on the serialized graph as an MX call tree (--mx).
- jit:      as ad, then the NLP's functions and derivatives generated as C by CasADi and
            compiled with gcc -O2 (CasADi's own codegen: a compiled comparison available today).
- compiled: the build's step_rk4 / step_rk4_jacobians as custom Jacobians (provider
            "compiled"); reported "not available" on builds without the derivatives group.

Per variant: the one-off setup (first solve, incl. compilation), the median and max wall
time of a solve, the median CPU time CasADi spent in function evaluations per solve (what
compiled derivatives change), IPOPT iterations and the tip error. The machine's load is
printed too: wall times on a shared machine are upper bounds.

    python bench/mpc.py [ROBOT] [--steps K] [--horizon N] [--dt S] [--mx]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import generator  # noqa: E402
from controllers.discrete import ProviderUnavailable  # noqa: E402
from controllers.mpc import MPCOptions, run_mpc  # noqa: E402

VARIANTS = {"ad": dict(), "ad-mx": dict(expand=False), "jit": dict(jit=True), "compiled": dict(provider="compiled")}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("robot", nargs="?", default="panda")
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--horizon", type=int, default=10)
    p.add_argument("--dt", type=float, default=0.02)
    p.add_argument("--radius", type=float, default=0.05)
    p.add_argument("--lap", type=float, default=2.0)
    p.add_argument("--mx", action="store_true", help="also time ad-mx (slow on 7 joints)")
    a = p.parse_args(argv)
    robot = generator.load(a.robot)
    print(f"{robot.name}: {robot.n} joints; horizon {a.horizon} x {a.dt * 1000:g} ms, {a.steps} closed-loop "
          f"steps, circle {a.radius} m per {a.lap} s; {platform.processor() or platform.machine()}, "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"{'variant':<9} {'setup s':>8} {'median ms':>10} {'max ms':>8} {'eval CPU ms':>12} "
          f"{'iters':>6} {'met period':>10} {'rms mm':>8} {'max mm':>8}")
    medians = {}
    for name, extra in VARIANTS.items():
        if name == "ad-mx" and not a.mx:
            continue
        opts = MPCOptions(horizon=a.horizon, dt=a.dt, **extra)
        try:
            run = run_mpc(robot, steps=a.steps, options=opts, radius=a.radius, lap=a.lap)
        except ProviderUnavailable as exc:
            print(f"{name:<9} not available: {exc}")
            continue
        m = run.metrics()
        medians[name] = m
        print(f"{name:<9} {m['setup_s']:8.2f} {m['solve_time_median_ms']:10.1f} {m['solve_time_max_ms']:8.1f} "
              f"{m['function_eval_cpu_median_ms']:12.2f} {m['ipopt_iterations_median']:6.0f} "
              f"{100 * m['fraction_met_period']:9.0f}% {m['rms_tip_error_mm']:8.3f} {m['max_tip_error_mm']:8.3f}")
    base = medians.get("ad")
    for name in ("jit", "compiled", "ad-mx"):
        if base and name in medians:
            m = medians[name]
            print(f"{name} vs ad: solve {base['solve_time_median_ms'] / m['solve_time_median_ms']:.2f}x, "
                  f"function evaluations {base['function_eval_cpu_median_ms'] / m['function_eval_cpu_median_ms']:.2f}x "
                  f"faster (median per solve)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

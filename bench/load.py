"""Load time in a fresh process (issue 11 target 3): import, cached load, first call.

    python bench/load.py [ROBOT] [--runs 15]

Each run is a new Python process (bytecode caching on, as for an installed package) that times,
with time.perf_counter:
  ours:      import numpy | import generator + generator.load(ROBOT) (cached, up to date) +
             the first robot.M(q)
  Pinocchio: import numpy | import pinocchio + buildModelFromUrdf(the same URDF) + createData +
             the first crba(q)   (URDF robots only; skipped when pin is not installed)
Prints the median of --runs runs of each part, and the sum. ROBOT is built first if needed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

OURS = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy
t1 = time.perf_counter()
sys.path.insert(0, sys.argv[1])
import generator
robot = generator.load(sys.argv[2], verbose=False)
robot.M(numpy.zeros(robot.n))
t2 = time.perf_counter()
print(json.dumps({"numpy": t1 - t0, "rest": t2 - t1}))
"""

PIN = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy
t1 = time.perf_counter()
import pinocchio as pin
model = pin.buildModelFromUrdf(sys.argv[1])
data = model.createData()
pin.crba(model, data, pin.neutral(model))
t2 = time.perf_counter()
print(json.dumps({"numpy": t1 - t0, "rest": t2 - t1}))
"""


def fresh(code: str, *args: str) -> dict[str, float]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                         env=env, check=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


def urdf_of(robot: str) -> Path | None:
    """The URDF file a robot's description reads, or None for DH robots."""
    import generator
    from generator.robots import urdf_file
    return urdf_file(Path(generator.read(robot).source))


def medians(runs: list[dict[str, float]]) -> dict[str, float]:
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robot", nargs="?", default="sawyer")
    ap.add_argument("--runs", type=int, default=15)
    args = ap.parse_args(argv)
    import generator
    generator.generate(args.robot, verbose=False)          # built and up to date
    fresh(OURS, str(ROOT), args.robot)                        # bytecode written, files cached
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load "
          f"average {os.getloadavg()[0]:.1f}, Python {platform.python_version()}; robot "
          f"{args.robot}; median of {args.runs} fresh processes [ms]")
    rows = [("ours: generator.load + first M", medians([fresh(OURS, str(ROOT), args.robot)
                                                        for _ in range(args.runs)]))]
    urdf = urdf_of(args.robot)
    try:
        import pinocchio  # noqa: F401
        have_pin = True
    except ImportError:
        have_pin = False
    if urdf is not None and have_pin:
        fresh(PIN, str(urdf))
        rows.append(("Pinocchio: import + URDF + first crba",
                     medians([fresh(PIN, str(urdf)) for _ in range(args.runs)])))
    elif urdf is None:
        print("Pinocchio: skipped (not a URDF robot)")
    else:
        print("Pinocchio: skipped (pin is not installed)")
    print(f"{'':<40}{'import numpy':>14}{'the rest':>10}{'total':>8}")
    for label, m in rows:
        print(f"{label:<40}{m['numpy'] * 1e3:>14.1f}{m['rest'] * 1e3:>10.1f}"
              f"{(m['numpy'] + m['rest']) * 1e3:>8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

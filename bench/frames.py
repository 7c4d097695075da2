"""Operation counts in the chain's own frames and in the modified DH frames of generator/frames.py.

    python bench/frames.py [ROBOT ...]

ROBOT: a name in robots/, a description path, or PATH.urdf:TIP (default: sawyer baxter_left
panda_urdf panda ur5 puma560, and xarm7 and ur10 from the example-robot-data wheel when it is
installed). For each it prints the operations of every core function derived in the frames
as given (``kinematics(chain, reframe=False)``), in the reframed ones (``frames.reframed``,
whether or not the derivation would choose them) and which of the two a build uses
(``frames.derivation_chain``). Deterministic; no timing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import generator  # noqa: E402
from generator.casadi_functions import build_functions  # noqa: E402
from generator.derive import dynamics, kinematics  # noqa: E402
from generator.frames import derivation_chain, reframed  # noqa: E402

DEFAULT = ["sawyer", "baxter_left", "panda_urdf", "panda", "ur5", "puma560"]
EXAMPLES = {"xarm7": ("xarm_description/urdf/xarm7.urdf", "link_eef"),
            "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0")}
SHOWN = ("fk", "J", "Jdot", "M", "C", "G", "inverse_dynamics", "forward_dynamics", "all")


def _examples() -> list[str]:
    """xarm7 and ur10 of the example-robot-data wheel (a test dependency), if installed."""
    for entry in map(Path, sys.path):
        robots = entry / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if robots.is_dir():
            return [f"{robots / path}:{tip}" for path, tip in EXAMPLES.values()]
    return []


def _read(spec: str):
    path, sep, tip = spec.rpartition(":")
    return generator.read(path, tip=tip) if sep else generator.read(spec)


def _counts(chain) -> dict[str, int]:
    specs = build_functions(dynamics(kinematics(chain, reframe=False)))
    return {name: specs[name].operations for name in SHOWN}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("robots", nargs="*")
    args = ap.parse_args(argv)
    robots = args.robots or DEFAULT + _examples()
    print(f"{'robot':14s} {'frames':9s} " + " ".join(f"{n:>8s}" for n in SHOWN) + "  build uses")
    for spec in robots:
        chain = _read(spec)
        name = Path(spec.rpartition(":")[0] or spec).stem
        uses = "reframed" if derivation_chain(chain) is not chain else "given"
        for label, c in (("given", chain), ("reframed", reframed(chain))):
            counts = _counts(c)
            print(f"{name:14s} {label:9s} " + " ".join(f"{counts[n]:8d}" for n in SHOWN)
                  + (f"  {uses}" if label == "given" else ""), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

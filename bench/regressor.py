"""Regressor cost: operation counts, and call time from Python beside Pinocchio's regressor.

    python bench/regressor.py [ROBOT ...] [--repeats N] [--no-compile]

For each robot (default: panda sawyer baxter_left ur5 puma560) it prints the derivation time
with standard parameters as symbols, the operation counts of every parameter Function
(generator/regressor.py), and the median time of one call from Python of
  * the CasADi SX Function (CasADi's generic call path: what is timed is mostly CasADi's
    Python overhead, not the arithmetic),
  * the same Function emitted with ca.Function.generate, compiled with gcc -O2 and loaded with
    ca.external (same Python overhead, compiled arithmetic),
  * pin.computeJointTorqueRegressor on the test oracle's model (tests/oracle.py).
The project's fast CPython-extension call path is not used here (the lead wires the regressor
into the build): the ratio against Pinocchio for that path is measured there.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import casadi as ca  # noqa: E402

import generator  # noqa: E402
import generator.robots  # noqa: E402
from generator.base_parameters import base_parameters, base_regressor_function  # noqa: E402
from generator.regressor import derive_standard, operation_counts, parameter_functions  # noqa: E402


def median_us(fn, repeats: int) -> float:
    number = 200
    times = timeit.repeat(fn, number=number, repeat=repeats)
    return statistics.median(times) / number * 1e6


def compiled(f: ca.Function, folder: Path) -> ca.Function | None:
    if shutil.which("gcc") is None:
        return None
    src = f.generate(f"{f.name()}.c", {"with_header": False})
    shutil.move(src, folder / src)
    lib = folder / f"{f.name()}.so"
    subprocess.run(["gcc", "-O2", "-fPIC", "-shared", str(folder / src), "-o", str(lib)], check=True)
    return ca.external(f.name(), str(lib))


def bench(robot: str, repeats: int, compile_: bool) -> None:
    chain = generator.read(robot)
    t0 = time.perf_counter()
    dyn = derive_standard(chain)
    t1 = time.perf_counter()
    F = parameter_functions(dyn, prefix=f"{chain.name}_")
    t2 = time.perf_counter()
    base = base_parameters(chain, regressor=F["regressor"])
    F["base_regressor"] = base_regressor_function(F["regressor"], base, f"{chain.name}_base_regressor")
    t3 = time.perf_counter()
    print(f"\n{robot}: n = {chain.n}, derivation with 10 n symbols {t1 - t0:.2f} s, CasADi "
          f"Functions {t2 - t1:.2f} s, base parameters ({base.count}) {t3 - t2:.2f} s")
    ops = operation_counts(F)
    print("  operations: " + ", ".join(f"{k} {v}" for k, v in ops.items()))
    rng = np.random.default_rng(0)
    q, qd, qdd = (rng.uniform(-1, 1, chain.n) for _ in range(3))
    Y = F["regressor"]
    rows = [("CasADi SX Function", median_us(lambda: Y(q, qd, qdd), repeats))]
    if compile_:
        with tempfile.TemporaryDirectory() as tmp:
            ext = compiled(Y, Path(tmp))
            if ext is not None:
                rows.append(("compiled (generate + gcc -O2, ca.external)",
                             median_us(lambda: ext(q, qd, qdd), repeats)))
    try:
        import pinocchio as pin
        from oracle import oracle_from_file
        o = oracle_from_file(generator.robots.resolve(robot))
        qp = o.q_pin(q)
        rows.append(("pin.computeJointTorqueRegressor",
                     median_us(lambda: pin.computeJointTorqueRegressor(o.model, o.data, qp, qd, qdd), repeats)))
    except ImportError:
        print("  (pinocchio not installed: pip install -e .[test])")
    ref = rows[-1][1]
    for name, us in rows:
        print(f"  {name:45s} {us:8.2f} us  ({us / ref:.2f}x the last row)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robots", nargs="*", default=["panda", "sawyer", "baxter_left", "ur5", "puma560"])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--no-compile", action="store_true")
    args = ap.parse_args(argv)
    for robot in args.robots:
        bench(robot, args.repeats, not args.no_compile)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

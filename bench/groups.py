"""Cost of the on-demand groups against Pinocchio, measured in one run (ratios, medians).

    python bench/groups.py [--robots sawyer,panda_urdf] [--repeat 2000] [--no-native]
                           [--native-repeats 1001] [--native-rounds 3]

For each robot: the regressor against pin.computeJointTorqueRegressor; the parameter-dependent
calls (robot.with_parameters(pi).M, ...) against the fixed-parameter calls; the analytic
derivatives against pin.computeRNEADerivatives / computeABADerivatives; and the time to
generate each group (a fresh build in a temporary folder). URDF robots only (Pinocchio reads the
same file). Prints a Markdown table; timings are medians of 7 rounds of --repeat calls each
(the thread's CPU time; generation: wall clock).

Natively (skipped with --no-native): the parameters group's compiled library (regressor,
base_regressor, M_pi, inverse_dynamics_pi, forward_dynamics_pi with pi the robot's own
parameters) and the core library's fixed-parameter M, inverse_dynamics, forward_dynamics, timed
in C by bench/harness.c, beside Pinocchio's computeJointTorqueRegressor, crba, rnea and aba timed
in C++ by bench/pinocchio_native.cpp (bench/run.py compiles and caches both; Pinocchio's column
is left out when its headers are missing). Each figure is the median over --native-rounds
alternating rounds of the median of --native-repeats samples (the thread's CPU time), with the
operation counts the manifests record; one table for all robots, with the machine.
"""

from __future__ import annotations

import argparse
import os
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

import run as bench_run  # noqa: E402  (bench/run.py: the native harnesses and the report helpers)

# Native rows: (label, our library ("parameters" or "core"), our function, Pinocchio's
# algorithm, the fixed-parameter core function it is compared with, or None).
NATIVE_ROWS = [
    ("regressor", "parameters", "regressor", "computeJointTorqueRegressor", None),
    ("base_regressor", "parameters", "base_regressor", "computeJointTorqueRegressor", None),
    ("with_parameters(pi).M", "parameters", "M_pi", "crba", "M"),
    ("with_parameters(pi).inverse_dynamics", "parameters", "inverse_dynamics_pi", "rnea",
     "inverse_dynamics"),
    ("with_parameters(pi).forward_dynamics", "parameters", "forward_dynamics_pi", "aba",
     "forward_dynamics"),
    ("M (fixed parameters)", "core", "M", "crba", None),
    ("inverse_dynamics (fixed parameters)", "core", "inverse_dynamics", "rnea", None),
    ("forward_dynamics (fixed parameters)", "core", "forward_dynamics", "aba", None),
]


def per_call(f: Callable[[], Any], repeat: int) -> float:
    """Median over 7 rounds of the time of one call [us], by the thread's CPU time (other load
    on the machine does not inflate it)."""
    rounds = []
    for _ in range(7):
        t = time.thread_time()
        for _ in range(repeat):
            f()
        rounds.append((time.thread_time() - t) / repeat * 1e6)
    return median(rounds)


def bench_robot(name: str, repeat: int, native: argparse.Namespace | None = None,
                pin_exe: Path | None = None) -> tuple[list[tuple[str, float, float]], list[list[str]]]:
    """(the rows timed from Python: call, ours [us], reference [us]; the native table's rows,
    empty when ``native`` is None)."""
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
        qp = oracle.q_pin(q)  # Pinocchio's configuration (cos, sin of continuous joints)
        tau = robot.inverse_dynamics(q, qd, qdd)
        other = robot.with_parameters(robot.parameters * 1.1)
        rows = [
            ("regressor vs computeJointTorqueRegressor",
             per_call(lambda: robot.regressor(q, qd, qdd), repeat),
             per_call(lambda: pin.computeJointTorqueRegressor(model, data, qp, qd, qdd), repeat)),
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
             per_call(lambda: pin.computeRNEADerivatives(model, data, qp, qd, qdd), repeat)),
            ("forward_dynamics_derivatives vs computeABADerivatives",
             per_call(lambda: robot.forward_dynamics_derivatives(q, qd, tau), repeat),
             per_call(lambda: pin.computeABADerivatives(model, data, qp, qd, tau), repeat)),
        ]
        print(f"\n{name}: {robot.n} joints; generation: core {core_s:.1f} s, parameters "
              f"{times['parameters']:.1f} s, derivatives {times['derivatives']:.1f} s")
        ops = {**robot.group("parameters").manifest.functions,
               **robot.group("derivatives").manifest.functions}
        print("operations: " + ", ".join(f"{k} {v.operations}" for k, v in ops.items()))
        native_rows = [] if native is None else bench_native(robot, oracle, native, pin_exe)
        return rows, native_rows
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def bench_native(robot: Model, oracle: Any, args: argparse.Namespace,
                 pin_exe: Path | None) -> list[list[str]]:
    """The native table's rows of one robot: our group and core libraries timed by
    bench/harness.c and Pinocchio by bench/pinocchio_native.cpp, in alternating rounds."""
    group = robot.group("parameters")
    pi = np.concatenate([robot.parameters, robot.joint_parameters])
    libraries = {"parameters": (group.folder / f"lib{group.manifest.robot}.so", group.manifest.robot),
                 "core": (robot.folder / f"lib{robot.name}.so", robot.name)}
    names = {lib: [fn for _, where, fn, _, _ in NATIVE_ROWS if where == lib] for lib in libraries}
    rng = np.random.default_rng(5)
    states = [tuple(rng.uniform(-1, 1, robot.n) for _ in range(3)) for _ in range(64)]
    ours_rounds: list[dict[str, float]] = []
    pin_rounds: list[dict[str, float]] = []
    deviation = None
    print(f"  timing {robot.name} natively ...", file=sys.stderr, flush=True)
    for _ in range(args.native_rounds):
        times = {}
        for lib, (path, prefix) in libraries.items():
            got = bench_run.native_library(path, prefix, names[lib], args.native_repeats, {"pi": pi})
            times.update({(lib, k): v for k, v in got.items()})
        ours_rounds.append(times)
        if pin_exe is not None:
            pin_times, deviation = bench_run.native_pinocchio(pin_exe, oracle, states, args.native_repeats)
            pin_rounds.append(pin_times)
    ours = {k: median(r[k] for r in ours_rounds) for k in ours_rounds[0]}
    pin = bench_run.median_of_rounds(pin_rounds)
    if deviation is not None and deviation > 1e-9:
        raise RuntimeError(f"native Pinocchio differs from Python's Pinocchio by {deviation:.1e} "
                           f"on {robot.name}: its times are not comparable")
    ops = {"parameters": {k: v.operations for k, v in group.manifest.functions.items()},
           "core": robot.operations()}
    out = []
    for label, lib, fn, pin_name, core_fn in NATIVE_ROWS:
        t, p = ours[(lib, fn)], pin.get(pin_name)
        c = ours[("core", core_fn)] if core_fn else None
        out.append([robot.name, label, bench_run.us(t, 3), f"{ops[lib][fn]:,}", pin_name,
                    bench_run.us(p, 3), bench_run.ratio(t, p), bench_run.us(c, 3),
                    bench_run.ratio(t, c)])
    dev = "not measured" if deviation is None else f"matches Python's Pinocchio to {deviation:.1e}"
    print(f"  native Pinocchio on {robot.name}: {dev}", file=sys.stderr, flush=True)
    return out


def native_report(rows: list[list[str]], args: argparse.Namespace, pin_note: str,
                  load: tuple[tuple[float, ...], tuple[float, ...]]) -> str:
    """The native table of every robot, with the machine it ran on."""
    info = bench_run.machine()
    head = [f"Natively: machine {info['cpu']}, {info['cores']} cores, {info['os']}; load average "
            f"{load[0][0]:.2f} at the start, {load[1][0]:.2f} at the end; {info['cc']}, generated C "
            f"compiled with {info['cflags']}; pin {info['pin']}",
            f"Times in us per call: median of {args.native_rounds} alternating rounds of the median of "
            f"{args.native_repeats} samples of 256 calls (the thread's CPU time; bench/harness.c, "
            f"bench/pinocchio_native.cpp); ops: the manifests' operation counts; ratio = ours / "
            f"Pinocchio, vs fixed = the call / the fixed-parameter core call (below 1, ours is faster)."]
    if pin_note:
        head.append(f"Pinocchio natively: not measured ({pin_note})")
    headers = ["robot", "call", "ours C [us]", "ours ops", "Pinocchio function", "Pinocchio C [us]",
               "ratio", "fixed-parameter C [us]", "vs fixed"]
    table = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers),
             *("| " + " | ".join(row) + " |" for row in rows)]
    return "\n".join(head + [""] + table)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default="sawyer", help="comma-separated URDF robots")
    p.add_argument("--repeat", type=int, default=2000)
    p.add_argument("--no-native", action="store_true", help="skip the native timing (C harnesses)")
    p.add_argument("--native-repeats", type=int, default=1001, help="native samples (median)")
    p.add_argument("--native-rounds", type=int, default=3,
                   help="alternating rounds of the two native harnesses (median)")
    args = p.parse_args(argv)
    if args.native_repeats < 1 or args.native_rounds < 1:
        p.error("--native-repeats and --native-rounds must be at least 1")
    native = None if args.no_native else args
    pin_exe, pin_note = (None, "") if args.no_native else bench_run.pin_native_harness()
    load_start = os.getloadavg()
    native_rows: list[list[str]] = []
    for name in args.robots.split(","):
        rows, more = bench_robot(name, args.repeat, native, pin_exe)
        native_rows += more
        print("\n| call | ours [us] | reference [us] | ratio |\n|---|---|---|---|")
        for what, ours, ref in rows:
            print(f"| {what} | {ours:.2f} | {ref:.2f} | {ours / ref:.2f} |")
    if native_rows:
        print("\n" + native_report(native_rows, args, pin_note, (load_start, os.getloadavg())))
    return 0


if __name__ == "__main__":
    sys.exit(main())

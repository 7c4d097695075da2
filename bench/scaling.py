"""Scaling benchmark: operations and call times of synthetic chains of n joints against Pinocchio.

    python bench/scaling.py [--n 2,4,7,10,14,20] [--repeats N] [--no-time] [--peer]

Each chain is a standard-DH arm whose rows alternate alpha = pi/2 and alpha = 0 (parallel
neighbours, as on UR-like arms) with generic link lengths, masses, centres of mass and
diagonal inertias (fixed pseudo-random numbers, the same on every run). For every n it
generates the robot into a temporary folder and prints the operation count of each function
and, from Python, the median call time of ours and of Pinocchio's call for the same quantity
(the oracle of tests/oracle.py, built independently from the same file). Last, the growth
exponent p of a least-squares fit t ~ n^p over the measured n, for ops and for both call times.
With --peer, also the Pinocchio-CasADi peer of bench/peer.py on every chain (Pinocchio's
algorithms on casadi::SX, cse, compiled with our flags): its operation counts and the native
times of both sides (bench/harness.c), as ratios ours / peer (issue 11's 0.8 target), and the
critical path of both in the latency model of generator/latency.py.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import generator  # noqa: E402

FUNCTIONS = ("M", "C", "G", "J", "Jdot", "inverse_dynamics", "forward_dynamics")
ARGS = {"M": "q", "C": "q, qd", "G": "q", "J": "q", "Jdot": "q, qd", "inverse_dynamics": "q, qd, qdd",
        "forward_dynamics": "q, qd, qdd"}
PIN = {"M": "pin.crba(m, d, q)", "C": "pin.computeCoriolisMatrix(m, d, q, v)",
       "G": "pin.computeGeneralizedGravity(m, d, q)",
       "J": "pin.computeFrameJacobian(m, d, q, fid, LWA)",
       "Jdot": "pin.computeJointJacobiansTimeVariation(m, d, q, v); "
               "pin.getFrameJacobianTimeVariation(m, d, fid, LWA)",
       "inverse_dynamics": "pin.rnea(m, d, q, v, a)", "forward_dynamics": "pin.aba(m, d, q, v, a)"}


def chain_yaml(n: int) -> str:
    """A standard-DH description of a synthetic n-joint arm (robots/README.md schema)."""
    rng = np.random.default_rng(1000 + n)
    rows = []
    for i in range(n):
        alpha = 1.5707963267948966 if i % 2 == 0 else 0.0
        d, a = float(rng.uniform(0.05, 0.3)), (0.0 if i % 2 == 0 else float(rng.uniform(0.1, 0.4)))
        mass = float(rng.uniform(0.5, 4.0))
        com = [float(x) for x in rng.uniform(-0.1, 0.1, 3)]
        # each principal moment in [0.01, 0.02] kg m^2: any two add up to at least the third
        ixx, iyy, izz = (float(x) for x in rng.uniform(0.01, 0.02, 3))
        rows.append(f"""  - name: j{i + 1}
    type: revolute
    d: {d!r}
    a: {a!r}
    alpha: {alpha!r}
    offset: 0.0
    inertial:
      mass: {mass!r}
      com: [{com[0]!r}, {com[1]!r}, {com[2]!r}]
      inertia: {{ixx: {ixx!r}, iyy: {iyy!r}, izz: {izz!r}, ixy: 0.0, ixz: 0.0, iyz: 0.0}}""")
    return (f"name: chain{n}\nsource: synthetic (bench/scaling.py)\nlicence: none\nconvention: standard\n"
            f"gravity: [0.0, 0.0, -9.81]\njoints:\n" + "\n".join(rows) + "\n")


def median_call(stmt: str, env: dict, repeats: int) -> float:
    """Median seconds per call of ``stmt`` (the thread's CPU time)."""
    timer = timeit.Timer(stmt, timer=time.thread_time, globals=env)
    number = max(1, int(0.002 / max(timer.timeit(20) / 20, 1e-9)))
    return statistics.median(timer.repeat(repeats, number)) / number


def exponent(ns: list[int], values: list[float]) -> float:
    """p of the least-squares fit log(value) = p log(n) + c."""
    return float(np.polyfit(np.log(ns), np.log(values), 1)[0])


def peer_ratios(model, path: Path, exe: Path, rounds: int = 3
                ) -> tuple[dict[str, tuple[float, float]], dict[str, tuple[float, float]]]:
    """{quantity: (ops ours / peer, native time ours / peer)} of one chain (bench/run.py's
    harnesses, both sides timed together, medians over ``rounds``; the peer checked against
    Python Pinocchio), and {quantity: (our critical path, the peer's)} in the latency model of
    generator/latency.py [cycles]."""
    from generator.latency import critical_path
    import run  # bench/run.py
    from oracle import oracle_from_file
    oracle = oracle_from_file(path)
    rng = np.random.default_rng(7)
    states = [tuple(rng.uniform(-1, 1, model.n) for _ in range(3)) for _ in range(64)]
    ops, deviation, theirs, own, peer_paths = run.peer_native(oracle, states, exe, rounds, 501, model)
    if deviation > 1e-9:
        raise RuntimeError(f"{model.name}: the peer deviates from Python Pinocchio by {deviation:.1e}")
    peer_times, ours = run.median_of_rounds(theirs), run.median_of_rounds(own)
    own_ops = model.operations()
    paths = {k: (critical_path(model.casadi(k)), peer_paths[k]) for k in ops}
    return {k: (own_ops[k] / ops[k], ours[k] / peer_times[k]) for k in ops}, paths


def measure(n: int, folder: Path, repeats: int, timed: bool, peer_exe: Path | None = None
            ) -> dict[str, tuple[int, float | None, float | None]]:
    """{function: (operations, our call [s], Pinocchio's call [s])} of the n-joint chain; with
    peer_exe, also {"peer": {quantity: (ops ratio, native time ratio)}}."""
    path = folder / f"chain{n}.yaml"
    path.write_text(chain_yaml(n))
    t = time.perf_counter()
    model = generator.load(path, out=folder / "build", verbose=False)
    print(f"  chain{n}: generated in {time.perf_counter() - t:.1f} s", file=sys.stderr, flush=True)
    ops = model.operations()
    out = {}
    if timed:
        import pinocchio as pin
        from oracle import oracle_from_file
        oracle = oracle_from_file(path)
        rng = np.random.default_rng(n)
        q, qd, qdd = (rng.uniform(-1, 1, n) for _ in range(3))
        env = {"pin": pin, "m": oracle.model, "d": oracle.data, "q": oracle.q_pin(q), "v": qd, "a": qdd,
               "fid": oracle.tip_frame_id, "LWA": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED}
    for name in FUNCTIONS:
        ours = theirs = None
        if timed:
            ours = median_call(f"f({ARGS[name]})", {"f": model.functions[name], "q": q, "qd": qd, "qdd": qdd},
                               repeats)
            theirs = median_call(PIN[name], env, repeats)
        out[name] = (ops[name], ours, theirs)
    if peer_exe is not None:
        out["peer"], out["paths"] = peer_ratios(model, path, peer_exe)  # type: ignore[assignment]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", default="2,4,7,10,14,20", help="joint counts, comma-separated")
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--no-time", action="store_true", help="operation counts only")
    parser.add_argument("--peer", action="store_true",
                        help="also the Pinocchio-CasADi peer: ops and native time ratios")
    args = parser.parse_args(argv)
    ns = [int(x) for x in args.n.split(",")]
    timed = not args.no_time
    if timed:
        try:
            import pinocchio  # noqa: F401
        except ImportError:
            print("timing needs pin (pip install -e '.[test]'); use --no-time", file=sys.stderr)
            return 2
    peer_exe = None
    if args.peer:
        import run  # bench/run.py
        peer_exe, note = run.peer.peer_generator(run.pin_prefix(), run.compile_cached, run.cache_dir())
        if peer_exe is None:
            print(f"Pinocchio-CasADi peer skipped: {note}", file=sys.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        results = {n: measure(n, Path(tmp), args.repeats, timed, peer_exe) for n in ns}
    head = f"{'function':17s}" + "".join(f"{'n=' + str(n):>16s}" for n in ns) + "   exponent ops / ours / pin"
    print("ops | ours us | pin us (ratio ours/pin) per joint count; fitted exponents p of n^p\n" + head)
    for name in FUNCTIONS:
        cells, ops, ours, pins = [], [], [], []
        for n in ns:
            o, a, b = results[n][name]
            ops.append(o)
            cells.append(f"{o:>16d}")
            if a is not None:
                ours.append(a)
                pins.append(b)
        line = f"{name:17s}" + "".join(cells) + f"   {exponent(ns, ops):.2f}"
        if ours:
            line += f" / {exponent(ns, ours):.2f} / {exponent(ns, pins):.2f}"
            line += "\n" + f"{'  time ratio':17s}" + "".join(f"{a / b:>16.2f}" for a, b in zip(ours, pins))
        print(line)
    if peer_exe is not None:
        print("\nagainst Pinocchio-CasADi: ops ratio / native time ratio (ours / peer)")
        print(f"{'function':17s}" + "".join(f"{'n=' + str(n):>16s}" for n in ns) + "   worst")
        for name in FUNCTIONS:
            pairs = [results[n]["peer"][name] for n in ns]  # type: ignore[index]
            worst = max(max(p) for p in pairs)
            print(f"{name:17s}" + "".join(f"{f'{a:.2f} / {b:.2f}':>16s}" for a, b in pairs)
                  + f"   {worst:.2f}")
        print("\ncritical path in generator/latency.py's model [cycles], ours / peer")
        for name in FUNCTIONS:
            print(f"{name:17s}" + "".join(f"{f'{a:.0f} / {b:.0f}':>16s}"
                                          for a, b in (results[n]["paths"][name] for n in ns)))  # type: ignore[index]
    return 0


if __name__ == "__main__":
    sys.exit(main())

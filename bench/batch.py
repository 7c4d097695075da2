"""Batch evaluation at scale (issue 11 target 5): microseconds per state at 100,000 states.

    python bench/batch.py [ROBOT] [--states 100000] [--rounds 5]

For every generated function of ROBOT (default panda) it times, per state:
  * loop:        a Python loop of single calls (the baseline a batch must never lose to);
  * fresh:       f.batch(...) back to back, new output arrays every call;
  * out=:        f.batch(..., out=...) into arrays allocated once and reused;
  * interleaved: one batch of every function in turn, fresh outputs (the outputs of one evict
                 the others' from cache, and fresh memory costs first-touch page faults);
  * interleaved out=: the same with reused outputs.
The clock is the thread's CPU time (time.thread_time: page faults are counted, other load on
the machine is not); each figure is the median over --rounds. The batch runs on one thread
(ROBOTGEN_BATCH_THREADS unset). Prints the table, whether every out= figure is at most 0.9
us per state and below the loop (the issue's target), and which fresh-output figures are not.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import generator  # noqa: E402

TARGET_US = 0.9


def inputs_of(model: Any, name: str, states: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Random inputs in [-1, 1] for each of the function's inputs, shape (states, size)."""
    entry = model.manifest.functions[name]
    return [rng.uniform(-1.0, 1.0, (states, model.n)) for _ in entry.inputs]


def outputs_for(f: Any, arrays: list[np.ndarray]) -> Any:
    """Preallocated outputs (one array, or a tuple) shaped like f.batch's result."""
    result = f.batch(*arrays)
    if isinstance(result, tuple):
        return tuple(np.empty_like(r) for r in result)
    return np.empty_like(result)


def per_state_us(work: Callable[[], Any], states: int, rounds: int) -> float:
    """Median over ``rounds`` of the thread CPU time of work() per state [us]."""
    times = []
    for _ in range(rounds):
        t = time.thread_time()
        work()
        times.append((time.thread_time() - t) / states * 1e6)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("robot", nargs="?", default="panda")
    ap.add_argument("--states", type=int, default=100_000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--loop-states", type=int, default=20_000,
                    help="states of the single-call loop (its cost per state does not depend on N)")
    args = ap.parse_args(argv)
    if os.environ.get("ROBOTGEN_BATCH_THREADS"):
        print("note: ROBOTGEN_BATCH_THREADS is set; this benchmark is meant for one thread")
    model = generator.load(args.robot, verbose=False)
    rng = np.random.default_rng(11)
    names = list(model.manifest.functions)
    data = {name: inputs_of(model, name, args.states, rng) for name in names}
    funcs = {name: getattr(model, name) for name in names}
    outs = {name: outputs_for(funcs[name], data[name]) for name in names}
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f}, Python {platform.python_version()}, "
          f"numpy {np.__version__}; robot {args.robot} ({model.n} joints), {args.states:,} states, "
          f"one thread, median of {args.rounds} rounds [us per state]")
    rows: dict[str, dict[str, float]] = {name: {} for name in names}
    for name in names:
        f, arrays, out = funcs[name], data[name], outs[name]
        k = min(args.loop_states, args.states)
        single = [[a[i] for a in arrays] for i in range(k)]

        def loop(f: Any = f, single: list = single) -> None:
            for xs in single:
                f(*xs)
        rows[name]["loop"] = per_state_us(loop, k, args.rounds)
        rows[name]["fresh"] = per_state_us(lambda: f.batch(*arrays), args.states, args.rounds)
        rows[name]["out="] = per_state_us(lambda: f.batch(*arrays, out=out), args.states, args.rounds)
    for mode, use_out in (("interleaved", False), ("interleaved out=", True)):
        samples: dict[str, list[float]] = {name: [] for name in names}
        for _ in range(args.rounds):
            for name in names:
                f, arrays = funcs[name], data[name]
                t = time.thread_time()
                if use_out:
                    f.batch(*arrays, out=outs[name])
                else:
                    f.batch(*arrays)
                samples[name].append((time.thread_time() - t) / args.states * 1e6)
        for name in names:
            rows[name][mode] = statistics.median(samples[name])
    modes = ["loop", "fresh", "out=", "interleaved", "interleaved out="]
    print(f"{'function':<18}" + "".join(f"{m:>18}" for m in modes))
    ok = True
    fresh_slower = []
    for name in names:
        r = rows[name]
        print(f"{name:<18}" + "".join(f"{r[m]:>18.3f}" for m in modes))
        for m in ("out=", "interleaved out="):
            ok &= r[m] <= TARGET_US and r[m] <= r["loop"]
        fresh_slower += [f"{name} {m}" for m in ("fresh", "interleaved") if r[m] > r["loop"]]
    worst = max(max(rows[n]["out="], rows[n]["interleaved out="]) for n in names)
    print(f"target (issue 11): with out=, every batch at most {TARGET_US} us per state (worst "
          f"{worst:.3f}) and none slower than the loop of single calls: {'met' if ok else 'NOT met'}")
    print("fresh outputs slower than the loop: " + (", ".join(fresh_slower) or "none")
          + " (fresh memory costs the kernel's first-touch page faults, and transparent huge "
          "pages vary with the machine's memory state; out= avoids both)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

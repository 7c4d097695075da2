"""Benchmark the generated dynamics against Pinocchio, from Python and natively.

    python bench/run.py [ROBOT ...] [--repeats N] [--quick] [--no-native-pinocchio]
                        [--no-generation] [--flags] [--json FILE]
                        [--no-load] [--no-batch-scale] [--no-scaling]

For each robot (default: panda sawyer baxter_left ur5) it prints, side by side in one process:
  * the median time of one call from Python of each generated function and of the Pinocchio
    function computing the same quantity (called directly with preallocated arrays), and the ratio;
  * the fused call (M, C, G, J, Jdot and fk at once) against Pinocchio's slowest single call;
  * the same functions timed natively: our C in bench/harness.c, Pinocchio in
    bench/pinocchio_native.cpp (both compiled here; Pinocchio's column is left out when its
    headers or Eigen's are not installed), beside Pinocchio's native figures quoted in issue 5;
  * batch evaluation of 10,000 states (us per state, conversions included);
  * operation counts beside SymPyBotics' figures, and the end-to-end generation time;
  * the strongest peer of generated code, Pinocchio-CasADi (bench/peer.py: Pinocchio's
    algorithms on casadi::SX, built here once; skipped with a message when the headers are
    missing): operation counts and native times of M, C, G, J, Jdot, inverse and forward dynamics;
and the machine it ran on. Every time is the median over repeated runs. Then, each from its own
script in a fresh process (skipped by --quick): the load time in a fresh process beside
Pinocchio's (bench/load.py), the 100,000-state batch with and without out= (bench/batch.py), and
the synthetic chains of 2 to 20 joints with fitted growth exponents (bench/scaling.py).

Pinocchio and example-robot-data are test dependencies (pip install -e .[test]); nothing is
installed by this script. Native Pinocchio also needs Eigen's headers (pip install cmeel-eigen).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import generator  # noqa: E402
from generator.build import generated_dir  # noqa: E402
from generator.toolchain import cflags, compiler  # noqa: E402
from generator.model import Model  # noqa: E402

import peer  # noqa: E402  (bench/peer.py)

DEFAULT_ROBOTS = ["panda", "sawyer", "baxter_left", "ur5"]
BATCH_STATES = 10_000
# Pinocchio 4.1 natively (C++ -O3) on the 7-joint Panda, as quoted in issue 5 [us].
ISSUE_NATIVE_PIN = {"M": 0.95, "C": 3.80, "G": 0.98, "J": 0.65, "Jdot": 1.30}
# The same from Python, as quoted in issue 5 [us].
ISSUE_PYTHON_PIN = {"M": 2.35, "C": 4.65, "G": 2.04, "J": 1.8, "Jdot": 3.3}
# SymPyBotics' operation counts for a 7-joint arm with symbolic parameters (issue 5).
SYMPYBOTICS_OPS = {"M": 1400, "C": 10300}
FLAG_VARIANTS = ["-O1", "-O2", "-O3", "-O2 -march=native", "-O3 -march=native"]


# ---------------------------------------------------------------------------------------------
# Timing


def median_per_call(timers: dict[str, timeit.Timer], repeats: int, target_s: float) -> dict[str, float]:
    """Median seconds per call of each timer; the repeats of all timers are interleaved."""
    numbers = {}
    for key, timer in timers.items():
        n, t = 1, 0.0
        while t < target_s / 4:
            n *= 4
            t = timer.timeit(n)
        numbers[key] = max(1, int(n * target_s / t))
    samples: dict[str, list[float]] = {key: [] for key in timers}
    for _ in range(repeats):
        for key, timer in timers.items():
            samples[key].append(timer.timeit(numbers[key]) / numbers[key])
    return {key: statistics.median(v) for key, v in samples.items()}


def median_of_rounds(rounds: list[dict[str, float]]) -> dict[str, float]:
    return {k: statistics.median(r[k] for r in rounds) for k in rounds[0]} if rounds else {}


def run(cmd: list[str], timeout: float = 1800, env: dict[str, str] | None = None) -> str:
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-3000:]}")
    return proc.stdout


# ---------------------------------------------------------------------------------------------
# Native harnesses (compiled here, cached in generated/.bench keyed by source and flags)


def cache_dir() -> Path:
    d = generated_dir() / ".bench"
    d.mkdir(parents=True, exist_ok=True)
    return d


def compile_cached(name: str, cmd: list[str], libs: list[str], sources: list[Path],
                   note: str = "") -> Path:
    """Compile ``cmd -o EXE libs`` once; EXE's name hashes the command and the sources."""
    h = hashlib.sha256(" ".join(cmd + libs).encode())
    for src in sources:
        h.update(src.read_bytes())
    exe = cache_dir() / f"{name}-{h.hexdigest()[:12]}"
    if not exe.exists():
        if note:
            print(note, file=sys.stderr, flush=True)
        tmp = exe.with_name(f"{exe.name}.{os.getpid()}.tmp")
        run(cmd + ["-o", str(tmp)] + libs, timeout=3600)
        os.replace(tmp, exe)
    return exe


def our_harness() -> Path:
    src = BENCH / "harness.c"
    return compile_cached("harness", [compiler(), "-O2", str(src)], ["-ldl"], [src])


def native_ours(model: Any, names: list[str], repeats: int) -> dict[str, float]:
    """Median seconds per call of each generated C function, timed in C."""
    return native_library(model.folder / f"lib{model.name}.so", model.name, names, repeats)


def native_library(lib: Path, prefix: str, names: list[str], repeats: int,
                   fixed: dict[str, np.ndarray] | None = None) -> dict[str, float]:
    """Median seconds per call of the functions <prefix>_<name> of the CasADi library ``lib``,
    timed in C (bench/harness.c); each input named in ``fixed`` holds those values, the other
    inputs random states."""
    with tempfile.TemporaryDirectory() as tmp:
        options = []
        for name, values in (fixed or {}).items():
            path = Path(tmp) / f"{name}.txt"
            path.write_text(" ".join(f"{x:.17g}" for x in np.ravel(values)) + "\n")
            options += ["--fixed", name, str(path)]
        out = run([str(our_harness()), *options, str(Path(lib).resolve()), prefix, str(repeats), *names])
    return harness_times(out)


def harness_times(text: str) -> dict[str, float]:
    """bench/harness.c's output as {name: median seconds per call}."""
    return {line.split()[0]: float(line.split()[1]) * 1e-9 for line in text.splitlines()}


def pin_prefix() -> Path | None:
    """cmeel's install prefix (where the pin wheel puts Pinocchio's headers and libraries)."""
    import pinocchio as pin
    for parent in Path(pin.__file__).resolve().parents:
        if parent.name == "cmeel.prefix":
            return parent
    return None


def pin_native_harness() -> tuple[Path | None, str]:
    """(executable, "") or (None, why not)."""
    import pinocchio as pin
    prefix = pin_prefix()
    if prefix is None:
        return None, "Pinocchio's C++ headers not found (pin not installed as a cmeel wheel)"
    include = prefix / "include"
    if not (include / "pinocchio" / "multibody.hpp").exists():
        return None, f"Pinocchio's C++ headers not found under {include}"
    eigen = include / "eigen3"
    if not (eigen / "Eigen" / "Core").exists():
        return None, ("Eigen's headers not found (the pin wheel does not ship them; "
                      "pip install cmeel-eigen)")
    cxx = os.environ.get("CXX", "g++")
    if shutil.which(cxx) is None:
        return None, f"C++ compiler {cxx!r} not found"
    src = BENCH / "pinocchio_native.cpp"
    lib = prefix / "lib"
    if not (lib / "libpinocchio_default.so").exists():
        return None, f"libpinocchio_default.so not found in {lib}"
    # Pinocchio's algorithms come from the wheel's own release build (explicit template
    # instantiations in libpinocchio_default); the harness itself is compiled with -O3.
    cmd = [cxx, "-O3", "-DNDEBUG", "-std=c++17", "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
           f"-I{include}", f"-I{eigen}", *peer.BOOST_DEFINES,
           f"-DBENCH_PIN_VERSION=\"{pin.__version__}\"",  # keys the cached executable
           str(src)]
    libs = [f"-L{lib}", "-lpinocchio_default", f"-Wl,-rpath,{lib}"]
    note = (f"  compiling bench/pinocchio_native.cpp against Pinocchio {pin.__version__} "
            f"(about 2 minutes, once: cached in {cache_dir()})")
    try:
        return compile_cached("pinocchio_native", cmd, libs, [src, peer.MODEL_READER], note), ""
    except (RuntimeError, subprocess.SubprocessError) as exc:
        return None, f"compiling {src.name} failed: {str(exc).splitlines()[0]}"


_JOINT_TYPES = {"JointModelRX": "RX", "JointModelRY": "RY", "JointModelRZ": "RZ",
                "JointModelPX": "PX", "JointModelPY": "PY", "JointModelPZ": "PZ",
                "JointModelRUBX": "RUBX", "JointModelRUBY": "RUBY", "JointModelRUBZ": "RUBZ",
                "JointModelRevoluteUnaligned": "RevoluteUnaligned",
                "JointModelRevoluteUnboundedUnaligned": "RevoluteUnboundedUnaligned",
                "JointModelPrismaticUnaligned": "PrismaticUnaligned"}


def write_pin_model(oracle: Any, states: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
                    path: Path) -> None:
    """The oracle's pin.Model as the text file bench/pinocchio_native.cpp rebuilds it from."""
    m = oracle.model
    se3 = lambda T: " ".join(f"{x:.17g}" for x in [*T.rotation.ravel(), *T.translation])  # noqa: E731
    lines = [f"joints {m.njoints}", "gravity " + " ".join(f"{x:.17g}" for x in m.gravity.linear)]
    for j in range(1, m.njoints):
        jm = m.joints[j]
        kind = _JOINT_TYPES.get(jm.shortname())
        if kind is None:
            raise ValueError(f"joint type {jm.shortname()} not supported by the native harness")
        axis = np.asarray(getattr(jm, "axis", np.zeros(3)), dtype=float).ravel()
        inertia = m.inertias[j]
        arm = float(m.armature[jm.idx_v]) if len(m.armature) else 0.0
        lines.append(" ".join([
            "joint", str(m.parents[j]), kind, *(f"{x:.17g}" for x in axis), se3(m.jointPlacements[j]),
            f"{inertia.mass:.17g}", *(f"{x:.17g}" for x in inertia.lever),
            *(f"{x:.17g}" for x in inertia.inertia.ravel()), f"{arm:.17g}"]))
    lines.append(f"frames {len(m.frames)}")
    for f in list(m.frames)[1:]:
        lines.append(f"frame {f.parentJoint} {se3(f.placement)}")
    lines.append(f"tip {oracle.tip_frame_id}")
    lines.append(f"states {len(states)}")
    for q, v, a in states:
        lines.append(" ".join(f"{x:.17g}" for x in [*oracle.q_pin(q), *v, *a]))
    path.write_text("\n".join(lines) + "\n")


def native_pinocchio(exe: Path, oracle: Any, states: list, repeats: int) -> tuple[dict[str, float], float]:
    """(median seconds per call of each Pinocchio algorithm natively, max deviation from Python)."""
    import pinocchio as pin
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.txt"
        write_pin_model(oracle, states, path)
        out = run([str(exe), str(path), str(repeats)])
    times, checks = {}, {}
    for line in out.splitlines():
        word, name, *values = line.split()
        if word == "time":
            times[name] = float(values[0]) * 1e-9
        elif word == "check":
            checks[name] = np.array([float(x) for x in values])
    # The rebuilt model must compute what the oracle's model computes from Python.
    m, d, fid = oracle.model, oracle.model.createData(), oracle.tip_frame_id
    q, v, a = states[0]
    qp = oracle.q_pin(q)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    ref = {"crba": np.triu(pin.crba(m, d, qp)), "computeCoriolisMatrix": pin.computeCoriolisMatrix(m, d, qp, v),
           "computeGeneralizedGravity": pin.computeGeneralizedGravity(m, d, qp),
           "computeFrameJacobian": pin.computeFrameJacobian(m, d, qp, fid, lwa),
           "rnea": pin.rnea(m, d, qp, v, a),
           "computeJointTorqueRegressor": np.array(pin.computeJointTorqueRegressor(m, d, qp, v, a))}
    pin.computeJointJacobiansTimeVariation(m, d, qp, v)
    ref["getFrameJacobianTimeVariation"] = pin.getFrameJacobianTimeVariation(m, d, fid, lwa)
    deviation = 0.0
    for name, r in ref.items():
        got = checks[name].reshape(np.shape(r))
        if name == "crba":
            got = np.triu(got)
        deviation = max(deviation, float(np.max(np.abs(got - r)) / max(1.0, np.max(np.abs(r)))))
    return times, deviation


# ---------------------------------------------------------------------------------------------
# One robot


@dataclass
class Row:
    quantity: str
    pin_name: str
    ours_py: float
    pin_py: float | None
    ours_c: float | None = None
    pin_c: float | None = None
    batch: float | None = None
    ops: int | None = None


@dataclass
class RobotResult:
    robot: str
    n: int
    kind: str
    call_path: str
    rows: list[Row] = field(default_factory=list)
    fused: dict[str, Any] = field(default_factory=dict)
    generation: dict[str, float] = field(default_factory=dict)
    agreement: float = 0.0
    native_pin_deviation: float | None = None
    native_pin_note: str = ""
    batch_threads: int = 1
    batch_single: dict[str, float] = field(default_factory=dict)
    peer_ops: dict[str, int] = field(default_factory=dict)     # Pinocchio-CasADi, cse
    peer_c: dict[str, float] = field(default_factory=dict)     # its native times [s]
    peer_ours_c: dict[str, float] = field(default_factory=dict)  # ours, timed together with it
    peer_deviation: float | None = None
    peer_note: str = ""
    peer_paths: dict[str, tuple[int, int]] = field(default_factory=dict)  # critical paths, ours / its


def pinocchio_calls(oracle: Any, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict[str, list[tuple[str, str, dict]]]:
    """For each quantity, the ways Pinocchio computes it from Python: (label, statement, globals).

    The fastest way is the one compared against (it is the fairest to Pinocchio).
    """
    import pinocchio as pin
    g = {"pin": pin, "m": oracle.model, "d": oracle.data, "q": oracle.q_pin(q), "v": qd.copy(),
         "a": qdd.copy(), "fid": oracle.tip_frame_id, "LWA": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED}
    return {
        "M": [("crba", "pin.crba(m, d, q)", g)],
        "C": [("computeCoriolisMatrix", "pin.computeCoriolisMatrix(m, d, q, v)", g)],
        "G": [("computeGeneralizedGravity", "pin.computeGeneralizedGravity(m, d, q)", g)],
        "J": [("computeFrameJacobian", "pin.computeFrameJacobian(m, d, q, fid, LWA)", g),
              ("computeJointJacobians+getFrameJacobian",
               "pin.computeJointJacobians(m, d, q); pin.getFrameJacobian(m, d, fid, LWA)", g)],
        "Jdot": [("computeJointJacobiansTimeVariation+getFrameJacobianTimeVariation",
                  "pin.computeJointJacobiansTimeVariation(m, d, q, v); "
                  "pin.getFrameJacobianTimeVariation(m, d, fid, LWA)", g)],
        "fk": [("framesForwardKinematics", "pin.framesForwardKinematics(m, d, q)", g)],
        "bias": [("nonLinearEffects", "pin.nonLinearEffects(m, d, q, v)", g)],
        "inverse_dynamics": [("rnea", "pin.rnea(m, d, q, v, a)", g)],
        "forward_dynamics": [("aba", "pin.aba(m, d, q, v, a)", g)],
    }


ARGS = {"M": "q", "C": "q, qd", "G": "q", "J": "q", "Jdot": "q, qd", "fk": "q", "bias": "q, qd",
        "inverse_dynamics": "q, qd, qdd", "forward_dynamics": "q, qd, qdd", "all": "q, qd"}


def agreement(model: Any, oracle: Any, rng: np.random.Generator) -> float:
    """Largest relative difference from Pinocchio over a few random states (sanity check)."""
    worst = 0.0
    for _ in range(5):
        q, qd, qdd = (rng.uniform(-1, 1, model.n) for _ in range(3))
        pairs = [(model.M(q), oracle.M(q)), (model.C(q, qd), oracle.C(q, qd)), (model.G(q), oracle.G(q)),
                 (model.J(q), oracle.J(q)), (model.Jdot(q, qd), oracle.Jdot(q, qd))]
        if not (model.armature.any() or model.viscous.any() or model.coulomb.any()):
            pairs.append((model.inverse_dynamics(q, qd, qdd), oracle.rnea(q, qd, qdd)))
        for ours, ref in pairs:
            worst = max(worst, float(np.max(np.abs(ours - ref)) / max(1.0, np.max(np.abs(ref)))))
    return worst


def batch_worker(robot: str, repeats: int) -> dict[str, Any]:
    """Seconds per state of f.batch on BATCH_STATES random states.

    On one thread the clock is the thread's CPU time (as for single calls); on several threads it
    is the wall clock, which other load on the machine inflates.
    """
    model = generator.load(robot, verbose=False)
    threads = model.extension.BATCH_THREADS if model.extension is not None else 1
    clock = time.thread_time if threads == 1 else time.perf_counter
    rng = np.random.default_rng(9)
    inputs = {nm: rng.uniform(-1, 1, (BATCH_STATES, model.n)) for nm in ("q", "qd", "qdd")}
    times = {}
    for name in ARGS:
        f = model.functions[name]
        arrays = [inputs[nm] for nm in ARGS[name].split(", ")]
        f.batch(*arrays)
        timer = timeit.Timer("f.batch(*arrays)", timer=clock, globals={"f": f, "arrays": arrays})
        times[name] = statistics.median(timer.repeat(repeats, 1)) / BATCH_STATES
    return {"threads": threads, "times": times}


def batch_times(robot: str, threads: str, repeats: int) -> tuple[int, dict[str, float]]:
    """(threads used, seconds per state) measured in a fresh process.

    A fresh process, because the extension reads ROBOTGEN_BATCH_THREADS ("1", "auto", ...) when
    it is imported.
    """
    env = dict(os.environ, ROBOTGEN_BATCH_THREADS=threads)
    out = run([sys.executable, str(Path(__file__).resolve()), "--batch-worker", robot,
               "--batch-repeats", str(repeats)], env=env)
    data = json.loads(out)
    return int(data["threads"]), data["times"]


def time_generation(robot: str) -> dict[str, float]:
    """End-to-end generation (derivation, emission, compilation) into a temporary folder."""
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        result = generator.generate(robot, out=tmp, force=True, verbose=False)
        total = time.perf_counter() - t
        timings = dict(result.manifest.timings_s)
    return {"total": total, **timings}


def peer_native(oracle: Any, states: list, exe: Path, rounds: int, repeats: int, model: Any
                ) -> tuple[dict[str, int], float, list[dict[str, float]], list[dict[str, float]],
                           dict[str, float]]:
    """(operation counts, deviation from Python Pinocchio, native seconds per call of each
    quantity of the peer and of ours, one dict per round, and the critical path of each peer
    function in generator/latency.py's model) of the Pinocchio-CasADi peer (bench/peer.py) on
    the oracle's model, compiled with our builds' flags. bench/harness.c times both libraries
    sample by sample in alternation (--against), so that a slow spell of the shared machine
    falls on both sides alike."""
    from generator.casadi_functions import count_operations
    from generator.latency import critical_path
    functions, ops, deviation = peer.peer_results(exe, oracle, states, write_pin_model, count_operations)
    paths = {k: critical_path(f.expand() if f.is_a("MXFunction") else f) for k, f in functions.items()}
    ours_lib = (model.folder / f"lib{model.name}.so").resolve()
    theirs, own = [], []
    with tempfile.TemporaryDirectory() as tmp:
        from generator.toolchain import LARGE_FUNCTION_OPERATIONS, large_function_flags
        lib = peer.peer_library(functions, Path(tmp), compiler(), cflags(), large_function_flags(),
                                LARGE_FUNCTION_OPERATIONS, count_operations)
        for _ in range(rounds):
            text = run([str(our_harness()), "--against", str(lib), "peer", str(ours_lib), model.name,
                        str(repeats), *peer.QUANTITIES])
            times = harness_times(text)
            own.append({k: v for k, v in times.items() if not k.startswith("against:")})
            theirs.append({k[len("against:"):]: v for k, v in times.items() if k.startswith("against:")})
    return ops, deviation, theirs, own, paths


def bench_peer(res: RobotResult, oracle: Any, states: list, exe: Path, rounds: int,
               repeats: int, model: Any) -> None:
    """Operation counts, agreement and native times (ours and the peer's, timed together;
    medians over the rounds) of the Pinocchio-CasADi peer (bench/peer.py) on the oracle's model."""
    from generator.latency import critical_path
    res.peer_ops, res.peer_deviation, theirs, own, paths = peer_native(oracle, states, exe, rounds,
                                                                       repeats, model)
    res.peer_c, res.peer_ours_c = median_of_rounds(theirs), median_of_rounds(own)
    res.peer_paths = {k: (critical_path(model.casadi(k)), v) for k, v in paths.items()}


def bench_robot(robot: str, args: argparse.Namespace, pin_exe: Path | None, pin_note: str,
                peer_exe: Path | None = None, peer_note: str = "") -> RobotResult:
    from oracle import oracle_from_file
    model = generator.load(robot, verbose=False)
    oracle = oracle_from_file(Path(model.manifest.source))
    rng = np.random.default_rng(5)
    res = RobotResult(robot, model.n, model.manifest.kind, model.call_path)
    res.agreement = agreement(model, oracle, rng)
    q, qd, qdd = (rng.uniform(-1, 1, model.n) for _ in range(3))
    ours = {name: timeit.Timer(f"f({ARGS[name]})", timer=args.clock, globals={
        "f": model.functions[name], "q": q, "qd": qd, "qdd": qdd}) for name in ARGS}
    pin_ways = pinocchio_calls(oracle, q, qd, qdd)
    timers = {("ours", k): t for k, t in ours.items()}
    for k, ways in pin_ways.items():
        for label, stmt, g in ways:
            timers[("pin", k, label)] = timeit.Timer(stmt, timer=args.clock, globals=g)
    print(f"  timing {robot} from Python ...", file=sys.stderr, flush=True)
    t = median_per_call(timers, args.repeats, args.target)

    # Natively: our harness and Pinocchio's alternate, and each figure is the median over the
    # rounds, so a slow spell of the machine does not fall on one side only.
    native_rounds: list[dict[str, float]] = []
    pin_rounds: list[dict[str, float]] = []
    states = [tuple(rng.uniform(-1, 1, model.n) for _ in range(3)) for _ in range(64)]
    if pin_exe is None:
        res.native_pin_note = pin_note
    for _ in range(0 if args.no_native else args.native_rounds):
        native_rounds.append(native_ours(model, list(ARGS), args.native_repeats))
        if pin_exe is not None and not res.native_pin_note:
            try:
                times, res.native_pin_deviation = native_pinocchio(pin_exe, oracle, states,
                                                                   args.native_repeats)
                pin_rounds.append(times)
            except (ValueError, RuntimeError) as exc:
                res.native_pin_note = str(exc).splitlines()[0]
    native = median_of_rounds(native_rounds)
    pin_native = median_of_rounds(pin_rounds)
    res.peer_note = peer_note
    if peer_exe is not None:
        print(f"  Pinocchio-CasADi peer for {robot} ...", file=sys.stderr, flush=True)
        try:
            bench_peer(res, oracle, states, peer_exe, 0 if args.no_native else args.native_rounds,
                       args.native_repeats, model)
        except (ValueError, RuntimeError, subprocess.SubprocessError) as exc:
            res.peer_note = str(exc).splitlines()[0]

    if not args.no_batch:
        print(f"  batch {robot} ...", file=sys.stderr, flush=True)
        res.batch_threads, batch = batch_times(robot, "auto", args.batch_repeats)
        _, res.batch_single = batch_times(robot, "1", args.batch_repeats)
    else:
        batch = {}

    ops = model.operations()
    for name in ARGS:
        if name == "all":
            continue
        ways = pin_ways[name]
        pin_best = min(ways, key=lambda w: t[("pin", name, w[0])])
        # natively, too, the fastest of Pinocchio's ways
        native_ways = [pin_native[label] for label, _, _ in ways if label in pin_native]
        pc = min(native_ways) if native_ways else None
        res.rows.append(Row(name, pin_best[0], t[("ours", name)], t[("pin", name, pin_best[0])],
                            native.get(name), pc, batch.get(name), ops.get(name)))
    slowest = max((r for r in res.rows if r.quantity in ("M", "C", "G", "J", "Jdot")),
                  key=lambda r: r.pin_py or 0)
    slowest_c = max((r for r in res.rows if r.quantity in ("M", "C", "G", "J", "Jdot")),
                    key=lambda r: r.pin_c or 0)
    res.fused = {"ours_py": t[("ours", "all")], "pin_slowest_py": slowest.pin_py,
                 "pin_slowest_name": slowest.pin_name, "ours_c": native.get("all"),
                 "pin_slowest_c": slowest_c.pin_c, "batch": batch.get("all"), "ops": ops.get("all")}
    if not args.no_generation:
        print(f"  generating {robot} from scratch ...", file=sys.stderr, flush=True)
        res.generation = time_generation(robot)
    return res


# ---------------------------------------------------------------------------------------------
# Compiler flags


def compare_flags(robot: str, args: argparse.Namespace) -> list[dict[str, Any]]:
    """Compile time, native and Python call times of each flag variant; results vs the default."""
    base = generator.load(robot, verbose=False)
    rng = np.random.default_rng(11)
    states = [(rng.uniform(-1, 1, base.n), rng.uniform(-1, 1, base.n)) for _ in range(50)]
    out = []
    default = " ".join(cflags())        # the builds' flags (before any variant is set)
    old = os.environ.get("ROBOTGEN_CFLAGS")
    try:
        for flags in FLAG_VARIANTS + ([default] if default not in FLAG_VARIANTS else []):
            print(f"  flags {flags} ...", file=sys.stderr, flush=True)
            with tempfile.TemporaryDirectory() as tmp:
                os.environ["ROBOTGEN_CFLAGS"] = flags
                result = generator.generate(robot, out=tmp, force=True, verbose=False)
                model = Model(result.folder)
                diff = 0.0
                for q, qd in states:
                    for a, b in zip(model.all(q, qd), base.all(q, qd)):
                        diff = max(diff, float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))))
                native = native_ours(model, ["M", "C", "G", "J", "Jdot", "all"], args.native_repeats)
                q, qd = states[0]
                py = median_per_call({k: timeit.Timer(f"f({ARGS[k]})", timer=args.clock, globals={
                    "f": model.functions[k], "q": q, "qd": qd}) for k in ("M", "C", "all")},
                    max(5, args.repeats // 2), args.target)
                out.append({"flags": flags, "compile_s": result.manifest.timings_s["compile"],
                            "native": native, "python": py, "max_rel_diff": diff})
    finally:
        if old is None:
            os.environ.pop("ROBOTGEN_CFLAGS", None)
        else:
            os.environ["ROBOTGEN_CFLAGS"] = old
    return out


# ---------------------------------------------------------------------------------------------
# Report


def machine() -> dict[str, str]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import casadi
    try:
        import pinocchio as pin
        pin_version = pin.__version__
    except ImportError:
        pin_version = "not installed"
    try:
        cc = run([compiler(), "--version"]).splitlines()[0]
    except (RuntimeError, OSError):
        cc = "unknown"
    blas = {k: os.environ[k] for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE") if k in os.environ}
    return {"cpu": cpu, "cores": str(os.cpu_count()), "os": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__, "casadi": casadi.__version__,
            "pin": pin_version, "cc": cc, "cflags": " ".join(cflags()),
            "openblas_env": ", ".join(f"{k}={v}" for k, v in blas.items()) or "unset"}


def us(x: float | None, digits: int = 2) -> str:
    return "-" if x is None else f"{x * 1e6:.{digits}f}"


def ratio(a: float | None, b: float | None) -> str:
    return "-" if a is None or b is None or b == 0 else f"{a / b:.2f}"


def table(headers: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]
    line = lambda cells: "  ".join(c.rjust(w) if i else c.ljust(w)  # noqa: E731
                                   for i, (c, w) in enumerate(zip(cells, widths)))
    return "\n".join([line(headers), line(["-" * w for w in widths]), *map(line, rows)])


PIN_SHORT = {"computeJointJacobiansTimeVariation+getFrameJacobianTimeVariation":
             "computeJointJacobiansTimeVariation + getFrameJacobianTimeVariation",
             "computeJointJacobians+getFrameJacobian": "computeJointJacobians + getFrameJacobian"}


def report(results: list[RobotResult], info: dict[str, str], args: argparse.Namespace,
           load: tuple[tuple[float, ...], tuple[float, ...]]) -> str:
    clock = "wall clock" if args.wall else "the thread's CPU time"
    threads = results[0].batch_threads if results else 1
    out = [f"Machine: {info['cpu']}, {info['cores']} cores, {info['os']}; load average "
           f"{load[0][0]:.2f} at the start, {load[1][0]:.2f} at the end",
           f"Python {info['python']}, numpy {info['numpy']}, casadi {info['casadi']}, pin {info['pin']}, "
           f"{info['cc']}, generated C compiled with {info['cflags']}; OPENBLAS_* {info['openblas_env']}",
           f"From Python: median of {args.repeats} interleaved runs ({clock}); natively: median of "
           f"{args.native_repeats} samples of 256 calls (the thread's CPU time), "
           f"median of {args.native_rounds} alternating rounds (bench/harness.c, "
           f"bench/pinocchio_native.cpp);",
           f"batch: {BATCH_STATES:,} states per call, conversions included, median of "
           f"{args.batch_repeats}, on 1 thread (the default; CPU time) and with "
           f"ROBOTGEN_BATCH_THREADS=auto on {threads} (wall clock).",
           "Times in us per call (batch: per state). ratio = ours / Pinocchio: below 1, ours is faster.",
           ""]
    for r in results:
        out.append(f"## {r.robot} ({r.n} joints, {r.kind}; {r.call_path} call path; largest relative "
                   f"difference from Pinocchio {r.agreement:.1e})")
        rows = []
        for row in r.rows:
            issue_c = ISSUE_NATIVE_PIN.get(row.quantity) if r.robot == "panda" else None
            rows.append([row.quantity, us(row.ours_py), us(row.pin_py), ratio(row.ours_py, row.pin_py),
                         us(row.ours_c, 3), us(row.pin_c, 3), ratio(row.ours_c, row.pin_c),
                         "-" if issue_c is None else f"{issue_c:.2f}",
                         us(r.batch_single.get(row.quantity), 3), us(row.batch, 3),
                         "-" if row.ops is None else f"{row.ops:,}",
                         f"{SYMPYBOTICS_OPS[row.quantity]:,}" if row.quantity in SYMPYBOTICS_OPS else "",
                         PIN_SHORT.get(row.pin_name, row.pin_name)])
        f = r.fused
        rows.append(["all (fused)", us(f["ours_py"]), us(f["pin_slowest_py"]),
                     ratio(f["ours_py"], f["pin_slowest_py"]), us(f["ours_c"], 3), us(f["pin_slowest_c"], 3),
                     ratio(f["ours_c"], f["pin_slowest_c"]), "3.80" if r.robot == "panda" else "-",
                     us(r.batch_single.get("all"), 3), us(f["batch"], 3),
                     "-" if f["ops"] is None else f"{f['ops']:,}", "",
                     f"vs the slowest single call: {f['pin_slowest_name']}"])
        out.append(table(["quantity", "ours py", "pin py", "ratio", "ours C", "pin C", "ratio",
                          "pin C issue", "batch 1t", f"batch {threads}t", "ops", "SymPyBotics",
                          "Pinocchio function"], rows))
        if r.native_pin_deviation is not None and r.native_pin_deviation > 1e-9:
            out.append(f"WARNING: native Pinocchio (the oracle's model rebuilt in C++) differs from "
                       f"Python's Pinocchio by {r.native_pin_deviation:.1e}: its column is not comparable")
        elif r.native_pin_deviation is not None:
            out.append(f"native Pinocchio (the oracle's model rebuilt in C++): matches Python's "
                       f"Pinocchio to {r.native_pin_deviation:.1e}")
        elif r.native_pin_note:
            out.append(f"native Pinocchio: not measured ({r.native_pin_note})")
        if r.robot == "panda":
            out.append("issue 5's figures for Pinocchio from Python on this machine class: " +
                       ", ".join(f"{k} {v:g}" for k, v in ISSUE_PYTHON_PIN.items()) +
                       " us (the 'pin py' column is Pinocchio measured here, in this run)")
        out.extend(peer_report(r))
        if r.generation:
            g = r.generation
            parts = ", ".join(f"{k} {g[k]:.2f}" for k in ("kinematics", "dynamics", "casadi",
                                                           "dynamics_joint", "casadi_joint",
                                                           "emit", "compile") if k in g)
            out.append(f"generation in this process (its imports done), with compilation: "
                       f"{g['total']:.1f} s ({parts} s)")
        out.append("")
    out.append(targets(results))
    return "\n".join(out)


def peer_report(r: RobotResult) -> list[str]:
    """The table against Pinocchio-CasADi: operations (both with cse, the project's counter)
    and native times (the same harness and compiler flags)."""
    if not r.peer_ops:
        return [f"Pinocchio-CasADi: not measured ({r.peer_note or 'not built'})"]
    rows = []
    by_name = {row.quantity: row for row in r.rows}
    for name in peer.QUANTITIES:
        row = by_name.get(name)
        ours_ops = row.ops if row else None
        ours_c = r.peer_ours_c.get(name)
        theirs = r.peer_ops.get(name)
        path = r.peer_paths.get(name)
        rows.append([name, "-" if ours_ops is None else f"{ours_ops:,}", f"{theirs:,}",
                     ratio(ours_ops, theirs), us(ours_c, 3), us(r.peer_c.get(name), 3),
                     ratio(ours_c, r.peer_c.get(name)),
                     "-" if path is None else f"{path[0]:.0f} / {path[1]:.0f}"])
    dev = "-" if r.peer_deviation is None else f"{r.peer_deviation:.1e}"
    return [f"against Pinocchio-CasADi (Pinocchio's algorithms on casadi::SX, crba/aba LOCAL, cse; "
            f"largest relative difference from Python Pinocchio {dev}):",
            table(["quantity", "ours ops", "peer ops", "ratio", "ours C", "peer C", "ratio",
                   "critical path"], rows),
            "critical path: the longest chain of dependent operations in generator/latency.py's "
            "model [cycles], ours / the peer's"]


def targets(results: list[RobotResult]) -> str:
    """Issue 5's targets, each with the measured worst case and whether it is met."""
    lines = ["## targets (issue 5)"]

    def check(what: str, worst: float | None, limit: float, unit: str = "") -> None:
        if worst is None:
            lines.append(f"  n/a   {what}: not measured")
        else:
            mark = "ok  " if worst <= limit else "MISS"
            lines.append(f"  {mark}  {what}: worst {worst:.2f}{unit} (limit {limit:g}{unit})")

    single = ("M", "C", "G", "J", "Jdot", "fk", "inverse_dynamics")
    ratios = [row.ours_py / row.pin_py for r in results for row in r.rows
              if row.quantity in single and row.pin_py]
    check("every single call from Python vs Pinocchio's, ratio", max(ratios, default=None), 1.0)
    fused = [r.fused["ours_py"] / r.fused["pin_slowest_py"] for r in results if r.fused.get("pin_slowest_py")]
    check("fused call vs Pinocchio's slowest single call, ratio", max(fused, default=None), 1.0)
    panda = [r for r in results if r.robot == "panda"]  # the issue's native figures are the Panda's
    issue = [row.ours_c / (ISSUE_NATIVE_PIN[row.quantity] * 1e-6) for r in panda for row in r.rows
             if row.quantity in ISSUE_NATIVE_PIN and row.ours_c]
    check("panda C harness vs Pinocchio's native figures of the issue, ratio", max(issue, default=None), 1.0)
    cm = [row.ours_c / (ISSUE_NATIVE_PIN["C"] * 1e-6) for r in panda for row in r.rows
          if row.quantity == "C" and row.ours_c]
    check("panda C harness, Coriolis matrix vs the issue's 3.80 us, ratio", max(cm, default=None), 0.5)
    measured = [row.ours_c / row.pin_c for r in results for row in r.rows
                if row.quantity in ISSUE_NATIVE_PIN and row.ours_c and row.pin_c]
    check("C harness vs Pinocchio measured natively here, ratio", max(measured, default=None), 1.0)
    cmm = [row.ours_c / row.pin_c for r in results for row in r.rows
           if row.quantity == "C" and row.ours_c and row.pin_c]
    check("C harness, Coriolis matrix vs Pinocchio measured natively here, ratio",
          max(cmm, default=None), 0.5)
    for label, key in (("1 thread, the default", "single"), ("ROBOTGEN_BATCH_THREADS=auto", "batch")):
        values = []
        for r in results:
            per = {row.quantity: row.batch for row in r.rows} if key == "batch" else r.batch_single
            if key == "batch":
                per = dict(per, all=r.fused.get("batch"))
            values += [v * 1e6 for q, v in per.items() if v is not None and q in (*single, "all")]
        check(f"batch of {BATCH_STATES:,} states per state ({label}), M ... all", max(values, default=None),
              1.5, " us")
    for name in peer.QUANTITIES:
        worst = [row.ops / r.peer_ops[name] for r in results for row in r.rows
                 if row.quantity == name and row.ops and r.peer_ops.get(name)]
        check(f"{name} operations vs Pinocchio-CasADi (issue 11), ratio", max(worst, default=None), 0.8)
        worst = [r.peer_ours_c[name] / r.peer_c[name] for r in results
                 if r.peer_ours_c.get(name) and r.peer_c.get(name)]
        check(f"{name} native time vs Pinocchio-CasADi (issue 11), ratio", max(worst, default=None), 0.8)
    gen = [r.generation["total"] for r in results if r.generation and r.n >= 7]
    check("generation of a 7-joint arm in this process (imports done)", max(gen, default=None), 30.0, " s")
    return "\n".join(lines) + "\n"


def flags_report(robot: str, variants: list[dict[str, Any]]) -> str:
    rows = []
    for v in variants:
        n, p = v["native"], v["python"]
        rows.append([v["flags"], f"{v['compile_s']:.1f}", *(us(n[k], 3) for k in ("M", "C", "G", "J", "Jdot", "all")),
                     *(us(p[k]) for k in ("M", "C", "all")), f"{v['max_rel_diff']:.1e}"])
    return (f"## compiler flags ({robot}): compile [s], native C and Python call [us], "
            f"max relative difference from the default build\n" +
            table(["flags", "compile", "C:M", "C:C", "C:G", "C:J", "C:Jdot", "C:all", "py:M", "py:C",
                   "py:all", "diff"], rows) + "\n")


def print_sections(args: argparse.Namespace) -> None:
    """The issue-11 sections kept in their own scripts, each run in a fresh process and printed
    after the tables: load time (bench/load.py), the 100,000-state batch (bench/batch.py) and
    the synthetic chains of 2 to 20 joints with fitted exponents (bench/scaling.py)."""
    robot = args.robots[0]
    urdf_robot = "sawyer" if "sawyer" in args.robots else robot     # Pinocchio reads its URDF
    sections = [("load time in a fresh process", not args.no_load, ["load.py", urdf_robot]),
                ("batch at 100,000 states", not args.no_batch_scale, ["batch.py", robot]),
                ("synthetic chains of 2 to 20 joints", not args.no_scaling,
                 ["scaling.py", "--repeats", "9"])]
    for title, wanted, cmd in sections:
        if not wanted:
            continue
        print(f"\n## {title} (bench/{cmd[0]})", flush=True)
        out = subprocess.run([sys.executable, str(BENCH / cmd[0]), *cmd[1:]], capture_output=True,
                             text=True, timeout=3600)
        print(out.stdout.rstrip() if out.returncode == 0 else
              f"  failed (exit {out.returncode}): {out.stderr.strip().splitlines()[-1:]}", flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robots", nargs="*", default=DEFAULT_ROBOTS)
    parser.add_argument("--repeats", type=int, default=31, help="runs per Python timing (median)")
    parser.add_argument("--target", type=float, default=0.004, help="seconds per Python run")
    parser.add_argument("--native-repeats", type=int, default=2001, help="native samples (median)")
    parser.add_argument("--native-rounds", type=int, default=3,
                        help="alternating runs of the two native harnesses (median)")
    parser.add_argument("--batch-repeats", type=int, default=15)
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no generation timing")
    parser.add_argument("--no-native", action="store_true", help="skip the C harnesses")
    parser.add_argument("--no-native-pinocchio", action="store_true")
    parser.add_argument("--no-batch", action="store_true")
    parser.add_argument("--no-peer", action="store_true", help="skip the Pinocchio-CasADi peer")
    parser.add_argument("--no-generation", action="store_true", help="skip timing a fresh build")
    parser.add_argument("--flags", action="store_true",
                        help=f"also compare compiler flags {FLAG_VARIANTS} and the default on the first "
                        "robot")
    parser.add_argument("--wall", action="store_true",
                        help="time Python calls by wall clock (default: the thread's CPU time, "
                             "which other load on the machine does not inflate)")
    parser.add_argument("--json", type=Path, help="also write the results as JSON")
    parser.add_argument("--no-load", action="store_true",
                        help="skip the fresh-process load time (bench/load.py)")
    parser.add_argument("--no-batch-scale", action="store_true",
                        help="skip the 100,000-state batch (bench/batch.py)")
    parser.add_argument("--no-scaling", action="store_true",
                        help="skip the synthetic chains of 2 to 20 joints (bench/scaling.py)")
    parser.add_argument("--batch-worker", metavar="ROBOT", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.batch_worker:
        print(json.dumps(batch_worker(args.batch_worker, args.batch_repeats)))
        return 0
    args.clock = time.perf_counter if args.wall else time.thread_time
    try:
        import pinocchio  # noqa: F401
        import oracle  # noqa: F401  (tests/oracle.py)
    except ImportError as exc:
        print(f"bench/run.py needs the test dependencies ({exc}): pip install -e '.[test]'",
              file=sys.stderr)
        return 2
    if args.quick:
        args.repeats, args.target, args.native_repeats, args.native_rounds = 9, 0.002, 301, 1
        args.batch_repeats, args.no_generation = 3, True
        args.no_load = args.no_batch_scale = args.no_scaling = True
    info = machine()
    load_start = os.getloadavg()
    pin_exe, pin_note = None, "--no-native-pinocchio"
    if not (args.no_native or args.no_native_pinocchio):
        pin_exe, pin_note = pin_native_harness()
    peer_exe, peer_note = None, "--no-peer"
    if not args.no_peer:
        peer_exe, peer_note = peer.peer_generator(pin_prefix(), compile_cached, cache_dir())
        if peer_exe is None:
            print(f"Pinocchio-CasADi peer skipped: {peer_note}", file=sys.stderr, flush=True)
    results = [bench_robot(robot, args, pin_exe, pin_note, peer_exe, peer_note) for robot in args.robots]
    text = report(results, info, args, (load_start, os.getloadavg()))
    variants = compare_flags(args.robots[0], args) if args.flags else None
    if variants:
        text += "\n" + flags_report(args.robots[0], variants)
    print(text)
    print_sections(args)
    if args.json:
        args.json.write_text(json.dumps({"machine": info, "robots": [r.__dict__ | {
            "rows": [row.__dict__ for row in r.rows]} for r in results], "flags": variants},
            indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""What the emitted C's own rewrites buy, natively: the inlined sine and cosine and the
reassociated sums of forward dynamics, each against the same code without it.

    python bench/emitted.py [ROBOT ...] [--chains 2,7,20] [--repeats N] [--sections trig,batch,forms,reassociation]

For each robot (a name in robots/ or a YAML; default panda ur5 sawyer) and each synthetic chain
of bench/scaling.py:

* **trig**: the build's own C files compiled twice with our flags, as built and with
  -DROBOTGEN_TRIG_LIBM (generator/csrc/robotgen_trig.h then calls libm's sin and cos), and
  timed sample by sample in one process (bench/harness.c --against). Prints the change of
  each function's median time, inlined against libm (negative: the inlined version is faster).
* **batch**: every function emitted with the joint angles' sines and cosines computed four per
  vector at entry (robotgen_sincos, emit._batch_trig, whatever the function's size) against the
  same emission with one call per sine and cosine, timed the same way, with each function's
  operation count (emit._BATCH_MAX_OPS, the size up to which builds batch, was chosen from it).
* **J's forms**: the five forms of J the derivation builds (four where no column needs a scale;
  casadi_functions.quickest_index picks one by operations plus critical path), each emitted
  alone and timed paired against the form of fewest operations; with each form's operations
  and critical path.
* **reassociation**: every function emitted from the derivation with and without
  generator/latency.py's pass (otherwise the same emission and flags), timed the same way; with
  the operation counts and the latency model's critical path (latency.critical_path) of both.
  This is what casadi_functions.REASSOCIATED (M and forward dynamics) was chosen from.

Each figure is the median of three harness runs. Speed lives here, not in the tests.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import casadi as ca  # noqa: E402

import generator  # noqa: E402
import run  # noqa: E402  (bench/run.py: the harness and its parser)
import scaling  # noqa: E402
from generator import emit, latency, toolchain  # noqa: E402
from generator.casadi_functions import (REASSOCIATED, build_functions, core_expressions,  # noqa: E402
                                         count_operations, jacobian_forms, quickest_index,
                                         translate_program)
from generator.functions import FUNCTIONS as FUNCTION_DEFS  # noqa: E402
from generator.derive import derive  # noqa: E402

FUNCTIONS = ("M", "C", "G", "J", "Jdot", "inverse_dynamics", "forward_dynamics")
ROUNDS = 3


def paired(lib_a: Path, prefix_a: str, lib_b: Path, prefix_b: str, names: list[str],
           repeats: int) -> tuple[dict[str, float], dict[str, float]]:
    """Median seconds per call of ``names`` in two libraries, timed together (ROUNDS runs)."""
    a_rounds, b_rounds = [], []
    for _ in range(ROUNDS):
        times = run.harness_times(run.run([str(run.our_harness()), "--against", str(lib_b), prefix_b,
                                           str(lib_a), prefix_a, str(repeats), *names]))
        a_rounds.append({k: v for k, v in times.items() if not k.startswith("against:")})
        b_rounds.append({k[len("against:"):]: v for k, v in times.items() if k.startswith("against:")})
    return run.median_of_rounds(a_rounds), run.median_of_rounds(b_rounds)


def library(folder: Path, robot: str, sources: list[str], tag: str, defines: list[str]) -> Path:
    """lib<robot>_<tag>.so: the files ``sources`` of ``folder`` compiled with our flags plus
    ``defines``."""
    cc, flags = toolchain.compiler(), toolchain.cflags()
    objects = [folder / f"{Path(src).stem}_{tag}.o" for src in sources]
    toolchain.run_all([[cc, *flags, *defines, "-fPIC", "-c", "-o", str(obj), str(folder / src)]
                       for src, obj in zip(sources, objects)], robot)
    lib = folder / f"lib{robot}_{tag}.so"
    toolchain.run_all([[cc, *flags, "-shared", "-o", str(lib), *map(str, objects), "-lm"]], robot)
    return lib


def trig_change(model, repeats: int) -> dict[str, float]:
    """{function: inlined time / libm time - 1} for the build of ``model``."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        sources = [f"{model.name}_{name}.c" for name in FUNCTIONS]
        for src in sources:
            (folder / src).write_bytes((model.folder / src).read_bytes())
            header = Path(src).with_suffix(".h").name
            (folder / header).write_bytes((model.folder / header).read_bytes())
        inlined = library(folder, model.name, sources, "inlined", [])
        libm = library(folder, model.name, sources, "libm", ["-DROBOTGEN_TRIG_LIBM"])
        a, b = paired(inlined, model.name, libm, model.name, list(FUNCTIONS), repeats)
    return {k: a[k] / b[k] - 1 for k in FUNCTIONS}


def batch_change(chain, repeats: int) -> dict[str, tuple[float, int]]:
    """{function: (time with the batched sines and cosines / without - 1, operations)}."""
    specs = build_functions(derive(chain))
    specs = {name: specs[name] for name in FUNCTIONS}
    libs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for tag, limit in (("batch", 10**9), ("single", -1)):
            folder = Path(tmp) / tag
            folder.mkdir()
            saved = emit._BATCH_MAX_OPS
            emit._BATCH_MAX_OPS = limit
            try:
                files = emit.write_c(chain.name, specs, folder, "bench/emitted.py")
            finally:
                emit._BATCH_MAX_OPS = saved
            libs[tag] = library(folder, chain.name, [x for x in files if x.endswith(".c")], tag, [])
        a, b = paired(libs["batch"], chain.name, libs["single"], chain.name, list(FUNCTIONS), repeats)
    return {name: (a[name] / b[name] - 1, count_operations(specs[name].function)) for name in FUNCTIONS}


JACOBIAN_FORMS = ("base axes, arms summed", "link 1 axes, arms summed", "base axes, from the tip",
                  "link 1 axes, from the tip", "base axes, scaled columns")


def time_jacobian_forms(chain, repeats: int) -> list[tuple[str, int, float, float, bool]]:
    """[(form, operations, critical path, native time / the fewest-operations form's, chosen)]."""
    dyn = derive(chain)
    kin = dyn.kinematics
    q = ca.SX.sym("q", kin.n)
    env = {kin.q[i]: q[i] for i in range(kin.n)}
    env.update({s: ca.SX.sym(s.name) for s in (*kin.qd, *dyn.qdd, *dyn.rhs)})
    mat = translate_program(dyn, env)
    spec = build_functions(dyn)["J"]
    forms = jacobian_forms(kin, env, mat)
    # where every scale is 1 the scaled form is the base one itself: listed once
    keep = [k for k, y in enumerate(forms) if all(y is not x for x in forms[:k])]
    names = [JACOBIAN_FORMS[k] for k in keep]
    forms = [forms[k] for k in keep]
    functions = [ca.Function(spec.function.name(), [q], [ca.densify(y)], spec.function.name_in(),
                             spec.function.name_out(), {"cse": True}) for y in forms]
    ops = [count_operations(f) for f in functions]
    paths = [latency.critical_path(f) for f in functions]
    choice = quickest_index([q], forms)
    is_chosen = [k == choice for k in range(len(forms))]
    fewest = ops.index(min(ops))
    times = [1.0] * len(functions)
    with tempfile.TemporaryDirectory() as tmp:
        libs = []
        for k, f in enumerate(functions):
            folder = Path(tmp) / f"form{k}"
            folder.mkdir()
            files = emit.write_c(chain.name, {"J": dataclasses.replace(spec, function=f)}, folder,
                                 "bench/emitted.py")
            libs.append(library(folder, chain.name, [x for x in files if x.endswith(".c")], f"form{k}", []))
        for k in range(len(functions)):
            if k != fewest:
                a, b = paired(libs[k], chain.name, libs[fewest], chain.name, ["J"], repeats)
                times[k] = a["J"] / b["J"]
    return [(names[k], ops[k], paths[k], times[k], is_chosen[k]) for k in range(len(functions))]


def reassociation(chain, repeats: int) -> dict[str, tuple[float, int, int, float, float]]:
    """{function: (time with the pass / without - 1, operations without, with, critical paths
    without, with)} of the chain's functions (casadi_functions.REASSOCIATED says which the
    builds reassociate)."""
    dyn = derive(chain)
    specs = build_functions(dyn)
    core = core_expressions(dyn)
    inputs = {name: [core.symbols[a.name] for a in d.inputs] for name, d in
              ((d.name, d) for d in FUNCTION_DEFS if d.name in FUNCTIONS)}
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        libs, versions = {}, {}
        for tag in ("with", "without"):
            for name in FUNCTIONS:
                spec = specs[name]
                plain = ca.Function(spec.function.name(), inputs[name],
                                    [ca.densify(y) for y in core.outputs[name]],
                                    spec.function.name_in(), spec.function.name_out(), {"cse": True})
                versions[tag, name] = latency.reassociate(plain) if tag == "with" else plain
            folder = Path(tmp) / tag
            folder.mkdir()
            files = emit.write_c(chain.name, {name: dataclasses.replace(specs[name], function=versions[tag, name])
                                              for name in FUNCTIONS}, folder, "bench/emitted.py")
            libs[tag] = library(folder, chain.name, [x for x in files if x.endswith(".c")], tag, [])
        a, b = paired(libs["with"], chain.name, libs["without"], chain.name, list(FUNCTIONS), repeats)
    for name in FUNCTIONS:
        plain, re = versions["without", name], versions["with", name]
        out[name] = (a[name] / b[name] - 1, count_operations(plain), count_operations(re),
                     latency.critical_path(plain), latency.critical_path(re))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robots", nargs="*", default=["panda", "ur5", "sawyer"])
    parser.add_argument("--chains", default="2,7,20", help="synthetic chains (bench/scaling.py)")
    parser.add_argument("--repeats", type=int, default=1001, help="harness samples per run")
    parser.add_argument("--sections", default="trig,batch,forms,reassociation",
                        help="which comparisons to run (comma-separated)")
    args = parser.parse_args(argv)
    sections = set(args.sections.split(","))
    with tempfile.TemporaryDirectory() as tmp:
        rows = [(Path(r).stem if r.endswith((".yaml", ".urdf")) else r, r) for r in args.robots]
        for n in [int(x) for x in args.chains.split(",") if x]:
            path = Path(tmp) / f"chain{n}.yaml"
            path.write_text(scaling.chain_yaml(n))
            rows.append((f"chain{n}", path))
        if "trig" in sections:
            print("inlined sin/cos against libm's (the same C files): change of the median native time")
            print(f"{'robot':10s}" + "".join(f"{f:>18s}" for f in FUNCTIONS))
            for label, robot in rows:
                model = generator.load(robot, out=Path(tmp) / "build", verbose=False) \
                    if isinstance(robot, Path) else generator.load(robot, verbose=False)
                change = trig_change(model, args.repeats)
                print(f"{label:10s}" + "".join(f"{100 * change[f]:>17.1f}%" for f in FUNCTIONS), flush=True)
        if "batch" in sections:
            print("\nsines and cosines of the joint angles four per vector at entry against one call each: "
                  f"change of the median native time [operations] (builds batch up to "
                  f"{emit._BATCH_MAX_OPS} operations)")
            print(f"{'robot':10s}" + "".join(f"{f:>18s}" for f in FUNCTIONS))
            for label, robot in rows:
                result = batch_change(generator.read(robot), args.repeats)
                print(f"{label:10s}" + "".join(f"{f'{100 * result[f][0]:.1f}% [{result[f][1]}]':>18s}"
                                               for f in FUNCTIONS), flush=True)
        if "forms" in sections:
            print("\nJ's forms: operations | critical path | native time against the form of fewest "
                  "operations (* the form the build takes)")
            print(f"{'robot':14s}" + "".join(f"{f:>30s}" for f in JACOBIAN_FORMS))
            for label, robot in rows:
                forms = time_jacobian_forms(generator.read(robot), args.repeats)
                print(f"{label:14s}" + "".join(f"{f'{o} | {p:.0f} | {t:.2f}' + ('*' if c else ' '):>30s}"
                                               for _, o, p, t, c in forms), flush=True)
        if "reassociation" in sections:
            print("\nlatency.reassociate applied against not: change of the median native time "
                  f"(the builds apply it to: {', '.join(sorted(REASSOCIATED))})")
            print(f"{'robot':10s}" + "".join(f"{f:>18s}" for f in FUNCTIONS))
            paths = []
            for label, robot in rows:
                result = reassociation(generator.read(robot), args.repeats)
                print(f"{label:10s}" + "".join(f"{100 * result[f][0]:>17.1f}%" for f in FUNCTIONS), flush=True)
                paths.append((label, result))
            print("\noperations | critical path (latency model cycles), without -> with the pass")
            print(f"{'robot':10s}" + "".join(f"{f:>24s}" for f in FUNCTIONS))
            for label, result in paths:
                print(f"{label:10s}" + "".join(f"{f'{r[1]}->{r[2]} | {r[3]:.0f}->{r[4]:.0f}':>24s}"
                                               for r in (result[f] for f in FUNCTIONS)))
    print(f"\nmedians of {ROUNDS} runs of bench/harness.c --against, {args.repeats} samples each; "
          f"flags {' '.join(toolchain.cflags())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Where a build's compile time goes, and what other compiler flags would trade for it.

    python bench/compile.py [ROBOT ...] [--chains 20] [--flags "-O1 -march=native ..."] [--repeats N] [--samples N]

For each robot (a name in robots/ or a description path; default sawyer) and each synthetic
chain of bench/scaling.py named by --chains (none by default), the build's own
translation units (one per function, the C wrapper and the Python extension) are compiled with
the build's flags and with each --flags set, one compiler at a time, each unit REPEATS times:
the table gives each unit's least CPU time (the compiler's user + system time, from the child's
resource usage, so other load on the machine inflates it less than wall time) and their sum.
Then the functions' library is linked from each flag set's objects and timed natively against
the build's flags, sample by sample in one process (bench/harness.c --against, median of three
runs): a ratio above 1 is a slower call than with the build's flags.

The build key's flags are toolchain.cflags() ($ROBOTGEN_CFLAGS replaces them); --flags sets are
compared, never used by a build. Speed lives here, not in the tests.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import generator  # noqa: E402
import run  # noqa: E402  (bench/run.py: the harness and its parser)
import scaling  # noqa: E402
from emitted import paired  # noqa: E402
from generator import emit, toolchain  # noqa: E402
from generator.functions import FUNCTIONS  # noqa: E402

DEFAULT_FLAGS = ["-O1 -march=native -fno-math-errno -fno-semantic-interposition"]


def cpu_time(command: list[str]) -> float:
    """The CPU seconds (user + system) of ``command``, run to completion."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def units(folder: Path, robot: str) -> list[str]:
    """The build's translation units (file stems), the functions first in FUNCTIONS order, then
    the wrappers and the extension's two units (its table, and the machinery every build
    compiles while it derives)."""
    stems = [f"{robot}_{d.name}" for d in FUNCTIONS if (folder / f"{robot}_{d.name}.c").exists()]
    return stems + [s for s in (f"{robot}_wrap", f"{robot}_pyext", "robotgen-pyext")
                    if (folder / f"{s}.c").exists()]


def compile_units(folder: Path, robot: str, flags: list[str], out: Path, repeats: int,
                  large: set[str] | None = None) -> dict[str, float]:
    """{unit: least CPU seconds of its compile with ``flags``}; the objects are left in ``out``.
    ``large``: units that get toolchain.large_function_flags() too (the build's set)."""
    includes = [f"-I{folder}"] + [f"-I{d}" for d in toolchain.python_headers()[0]]
    extra = toolchain.large_function_flags()
    times = {}
    for unit in units(folder, robot):
        cmd = [toolchain.compiler(), *flags, *(extra if unit in (large or ()) else []), "-fPIC",
               *includes, "-c", "-o", str(out / f"{unit}.o"), str(folder / f"{unit}.c")]
        times[unit] = min(cpu_time(cmd) for _ in range(repeats))
    return times


def library(robot: str, objects: Path, flags: list[str], tag: str) -> Path:
    """lib<robot>_<tag>.so from the function units' objects in ``objects``."""
    functions = [str(objects / f"{robot}_{d.name}.o") for d in FUNCTIONS
                 if (objects / f"{robot}_{d.name}.o").exists()]
    lib = objects / f"lib{robot}_{tag}.so"
    subprocess.run([toolchain.compiler(), *flags, "-shared", "-o", str(lib), *functions, "-lm"],
                   check=True)
    return lib


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robots", nargs="*", default=["sawyer"], metavar="ROBOT")
    parser.add_argument("--flags", action="append", default=None,
                        help="a flag set to compare (repeatable; default: "
                        f"{DEFAULT_FLAGS[0]!r})")
    parser.add_argument("--chains", default="", help="synthetic chains of bench/scaling.py, "
                        "e.g. 20 (comma-separated)")
    parser.add_argument("--repeats", type=int, default=3, help="compiles per unit (least kept)")
    parser.add_argument("--samples", type=int, default=501, help="harness samples per run")
    args = parser.parse_args(argv)
    ours = toolchain.cflags()
    sets = [ours] + [s.split() for s in (args.flags or DEFAULT_FLAGS)]
    big = " ".join(toolchain.large_function_flags())
    labels = ["build: " + " ".join(ours) + (f" (and {big} for the functions of at least "
                                            f"{toolchain.LARGE_FUNCTION_OPERATIONS} operations)"
                                            if big else "")] + [" ".join(s) for s in sets[1:]]
    info = run.machine()
    print(f"machine: {info['cpu']}, {info['cores']} cores, load average "
          f"{os.getloadavg()[0]:.2f}; {info['cc']}")
    with tempfile.TemporaryDirectory() as chains:
        robots: list[str | Path] = list(args.robots)
        for n in [int(x) for x in args.chains.split(",") if x]:
            path = Path(chains) / f"chain{n}.yaml"
            path.write_text(scaling.chain_yaml(n))
            robots.append(path)
        for robot in robots:
            model = generator.load(robot, out=Path(chains) / "build", verbose=False) \
                if isinstance(robot, Path) else generator.load(robot, verbose=False)
            report(model, sets, args)
    print("\nsets: " + "; ".join(f"set {k}: {label}" for k, label in enumerate(labels)))
    return 0


def report(model: Any, sets: list[list[str]], args: argparse.Namespace) -> None:
    """Print the compile times and call-time ratios of one build."""
    folder, name = model.folder, model.name
    with tempfile.TemporaryDirectory() as tmp:
        results, libs = [], []
        for k, flags in enumerate(sets):
            out = Path(tmp) / f"set{k}"
            out.mkdir()
            results.append(compile_units(folder, name, flags, out, args.repeats,
                                         emit.large_units(name, model.manifest.functions)
                                         if k == 0 else None))
            libs.append(library(name, out, flags, f"set{k}"))
        names = [d.name for d in FUNCTIONS if f"{name}_{d.name}" in results[0]]
        print(f"\n{name}: compile CPU time of each translation unit [s], least of "
              f"{args.repeats}")
        stems = list(results[0])
        labels = {s: s[len(name) + 1:] if s.startswith(f"{name}_") else s for s in stems}
        width = max(len(label) for label in labels.values()) + 2
        print(f"{'unit':{width}s}" + "".join(f"{'set ' + str(k):>10s}" for k in range(len(sets))))
        for stem in stems:
            print(f"{labels[stem]:{width}s}"
                  + "".join(f"{r[stem]:>10.3f}" for r in results))
        print(f"{'all units':{width}s}" + "".join(f"{sum(r.values()):>10.3f}" for r in results))
        print(f"\n{name}: native call time with each set / with the build's flags "
              f"(bench/harness.c --against, median of three runs of {args.samples} samples)")
        print(f"{'function':{width}s}" + "".join(f"{'set ' + str(k):>10s}" for k in range(1, len(sets))))
        ratios = []
        for k in range(1, len(sets)):
            theirs, base = paired(libs[k], name, libs[0], name, names, args.samples)
            ratios.append({f: theirs[f] / base[f] for f in names})
        for f in names:
            print(f"{f:{width}s}" + "".join(f"{r[f]:>10.2f}" for r in ratios), flush=True)


if __name__ == "__main__":
    sys.exit(main())

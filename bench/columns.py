"""A generated function's native time as its code grows: its first k output columns only.

    python bench/columns.py ROBOT OTHER [--function C|M] [--repeats N]

For k = 1 .. the number of output columns, the emitted C of FUNCTION (default C) of both
robots (names in robots/ or description paths, with as many joints) is
written again without the stores of columns k and later, so that the compiler drops the work
only they need, compiled with the builds' flags (those of the whole function: its large-function
flags at every k), and the two are timed natively against each
other, sample by sample in one process (bench/harness.c --against, median of three runs).
Prints per k the size of each compiled function, the two times and their ratio: a ratio that
grows with the code, where the operation counts grow alike, points at the processor's front end
(instruction cache, decoders) rather than at the arithmetic. A diagnostic: speed lives here,
not in the tests.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import generator  # noqa: E402
import run  # noqa: E402  (bench/run.py: the harness and its parser)
from emitted import paired  # noqa: E402
from generator import emit, toolchain  # noqa: E402

STORE = re.compile(r"^\s*if \(res\[0\]!=0\) res\[0\]\[(\d+)\]=a\d+;$")


def truncated(source: Path, keep: int) -> str:
    """The C of ``source`` with the stores of output entries ``keep`` and later dropped."""
    lines = source.read_text().split("\n")
    return "\n".join(line for line in lines
                     if not ((m := STORE.match(line)) and int(m.group(1)) >= keep))


def function_bytes(lib: Path, name: str) -> int:
    """Bytes of the largest text symbol of ``lib`` whose name contains ``name``'s entry
    (CasADi's casadi_f0, which gcc may rename <name>_f0.isra.0)."""
    out = subprocess.run(["nm", "-S", "--size-sort", str(lib)], check=True, capture_output=True,
                         text=True).stdout.split("\n")
    sizes = [int(p[1], 16) for p in (line.split() for line in out)
             if len(p) == 4 and p[2] in "tT" and (p[3].startswith(name) or p[3] == "casadi_f0")]
    return max(sizes, default=0)


def build(model, function: str, keep: int, folder: Path) -> Path:
    src = model.folder / f"{model.name}_{function}.c"
    copy = folder / f"{model.name}_{function}.c"
    copy.write_text(truncated(src, keep))
    lib = folder / f"lib{model.name}.so"
    large = f"{model.name}_{function}" in emit.large_units(model.name, model.manifest.functions)
    subprocess.run([toolchain.compiler(), *toolchain.cflags(),
                    *(toolchain.large_function_flags() if large else []), "-w", "-fPIC", "-shared",
                    f"-I{model.folder}", "-o", str(lib), str(copy), "-lm"], check=True)
    return lib


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot")
    parser.add_argument("other")
    parser.add_argument("--function", default="C")
    parser.add_argument("--repeats", type=int, default=501, help="harness samples per run")
    args = parser.parse_args(argv)
    a, b = (generator.load(r, verbose=False) for r in (args.robot, args.other))
    if args.function not in ("C", "M") or a.n != b.n:
        parser.error("--function takes C or M (n x n outputs, stored by columns), of two robots "
                     "with as many joints")
    rows = cols = a.n
    info = run.machine()
    print(f"machine: {info['cpu']}, {info['cores']} cores; {info['cc']}; {args.function} of "
          f"{a.name} against {b.name}, its first k of {cols} output columns")
    print(f"{'k':>3} {a.name + ' bytes':>14} {b.name + ' bytes':>14} {a.name + ' ns':>12} "
          f"{b.name + ' ns':>12} {'ratio':>7}")
    for k in range(1, cols + 1):
        with tempfile.TemporaryDirectory() as tmp:
            fa, fb = Path(tmp) / "a", Path(tmp) / "b"
            fa.mkdir()
            fb.mkdir()
            la = build(a, args.function, k * rows, fa)
            lb = build(b, args.function, k * rows, fb)
            ta, tb = paired(la, a.name, lb, b.name, [args.function], args.repeats)
            size_a = function_bytes(la, f"{a.name}_{args.function}")
            size_b = function_bytes(lb, f"{b.name}_{args.function}")
            print(f"{k:>3} {size_a:>14} {size_b:>14} "
                  f"{ta[args.function] * 1e9:>12.1f} {tb[args.function] * 1e9:>12.1f} "
                  f"{ta[args.function] / tb[args.function]:>7.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Generation benchmark (issue 2 targets): for each robot, a fresh `generate` in a subprocess.

Prints per robot: wall time of each stage (the two halves of the dynamics run at once, and
compilation overlaps them) and in all (including C compilation), peak memory (the largest resident
set of any one process of the build: the generating process, its second derivation process,
which shares most of its pages by fork, or a compiler), and arithmetic operations of M, C, G (separately and fused in
one function), against the targets for a 7-joint arm: whole generate < 60 s, < 2 GB, M + C + G
<= 10,000 operations. Reference figures from the issue (same machine class): a naive SymPy
Lagrangian 843 s and ~57,000 operations; SymPyBotics (symbolic parameters) ~22 s, M ~1,400 and
C ~10,300 operations.

    python bench/generation.py [ROBOT ...]      (default: panda sawyer baxter_left puma560 ur5)
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[1])
import generator
def cpu():
    own, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime
t, c = time.perf_counter(), cpu()
result = generator.generate(sys.argv[2], out=sys.argv[3], force=True, verbose=False)
wall, cpu_s = time.perf_counter() - t, cpu() - c
peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
kids_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
from generator.casadi_functions import symbolic_operation_counts
from generator.derive import derive
sym = symbolic_operation_counts(derive(result.chain, symbolic=True))
print(json.dumps({"wall": wall, "cpu": cpu_s, "peak_mb": max(peak_kb, kids_kb) / 1024, "sym": sym,
                  "timings": result.manifest.timings_s, "n": result.chain.n,
                  "ops": {k: v.operations for k, v in result.manifest.functions.items()}}))
"""


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robots", nargs="*", metavar="ROBOT",
                        default=["panda", "sawyer", "baxter_left", "puma560", "ur5"],
                        help="names in robots/ or description paths (default: panda sawyer "
                        "baxter_left puma560 ur5)")
    robots = parser.parse_args(argv).robots
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    head = (f"{'robot':<12} {'n':>2} {'kin s':>6} {'world s':>7} {'joint s':>7} {'compile s':>9} "
            f"{'total s':>7} {'CPU s':>6} {'peak MB':>7} {'ops M':>6} {'ops C':>6} {'ops G':>6} {'M+C+G':>6} {'fused':>6} "
            f"{'symbolic M/C/G':>16}  targets")
    print(head)
    print("-" * len(head))
    ok = True
    with tempfile.TemporaryDirectory() as out:
        for robot in robots:
            proc = subprocess.run([sys.executable, "-c", CHILD, str(ROOT), robot, out],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                print(f"{robot:<12} FAILED: {proc.stderr.strip().splitlines()[-1]}")
                ok = False
                continue
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            t, ops = r["timings"], r["ops"]
            mcg = ops["M"] + ops["C"] + ops["G"]
            world = t.get("dynamics", 0) + t.get("casadi", 0)
            joint = t.get("dynamics_joint", 0) + t.get("casadi_joint", 0)
            meets = r["wall"] < 60 and r["peak_mb"] < 2048 and mcg <= 10000
            ok &= meets or r["n"] < 7
            print(f"{robot:<12} {r['n']:>2} {t.get('kinematics', 0):6.2f} {world:7.2f} {joint:7.2f} "
                  f"{t.get('compile', 0):9.2f} {r['wall']:7.2f} {r['cpu']:6.2f} {r['peak_mb']:7.0f} {ops['M']:6d} {ops['C']:6d} "
                  f"{ops['G']:6d} {mcg:6d} {ops['all']:6d} {'/'.join(str(r['sym'][k]) for k in 'MCG'):>16}  "
                  f"{'met' if meets else 'NOT met'}")
    print("kin: the kinematics' derivation; world and joint: the two halves of the dynamics, "
          "derived and translated at once in two processes (generator/forked.py; one after the "
          "other with one core); compile: from the first compiler's start to the last link, "
          "overlapping the derivation; total: the generate call in a fresh process, with its "
          "imports of SymPy, CasADi and Jinja; CPU: the call's user and system time in every "
          "process of the build (this one, its second derivation process, the compilers)")
    print("ops: numeric parameters (what is emitted); 'symbolic M/C/G': the same derivation with "
          "DH lengths and inertial parameters as symbols, like SymPyBotics")
    print("targets (7 joints): total < 60 s, peak < 2048 MB, M+C+G <= 10000 operations; "
          "SymPyBotics: M ~1400, C ~10300 (symbolic parameters); naive SymPy: ~57000, 843 s")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

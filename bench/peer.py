"""The Pinocchio-CasADi peer: Pinocchio's algorithms on casadi::SX, emitted by CasADi.

A user who wants generated C for an arm has a stronger option than calling the Pinocchio
library: instantiate Pinocchio's templates with Scalar = casadi::SX and let CasADi write the C.
bench/pinocchio_casadi.cpp does that for the model the oracle builds (tests/oracle.py). The pin
wheel ships no `pinocchio.casadi` module but ships the headers; this module compiles the program
against them, Eigen's headers (cmeel-eigen) and the casadi wheel's headers and library, once
(a few minutes on 2 cores), cached in generated/.bench keyed by source, command and versions.

For each robot the peer's Functions are checked against Python Pinocchio, rebuilt with
cse=True as ours are, counted with the project's counter and compiled into one shared library
with the flags of our builds, so the native harness times both sides alike.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any, Callable

import numpy as np

BENCH = Path(__file__).resolve().parent
SOURCE = BENCH / "pinocchio_casadi.cpp"
MODEL_READER = BENCH / "pin_model_file.hpp"   # included by both Pinocchio harnesses
QUANTITIES = ("M", "C", "G", "J", "Jdot", "inverse_dynamics", "forward_dynamics")
INPUTS = {"M": "q", "C": "q qd", "G": "q", "J": "q", "Jdot": "q qd", "inverse_dynamics": "q qd qdd",
          "forward_dynamics": "q qd tau"}


# The Boost.MPL/Fusion limits Pinocchio's headers need (both Pinocchio harnesses of bench/).
BOOST_DEFINES = ("-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
                 "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12")


def peer_generator(pin_prefix: Path | None, compile_cached: Callable[..., Path],
                   cache: Path) -> tuple[Path | None, str]:
    """(the compiled bench/pinocchio_casadi.cpp, "") or (None, why it cannot be built)."""
    import casadi as ca
    import pinocchio as pin
    if pin_prefix is None or not (pin_prefix / "include" / "pinocchio" / "autodiff" / "casadi.hpp").exists():
        return None, "Pinocchio's C++ headers (pinocchio/autodiff/casadi.hpp) not found in the pin wheel"
    eigen = pin_prefix / "include" / "eigen3"
    if not (eigen / "Eigen" / "Core").exists():
        return None, "Eigen's headers not found (pip install cmeel-eigen)"
    casadi_dir = Path(ca.__file__).resolve().parent
    if not (casadi_dir / "include" / "casadi" / "casadi.hpp").exists():
        return None, f"CasADi's C++ headers not found under {casadi_dir / 'include'}"
    cxx = os.environ.get("CXX", "g++")
    if shutil.which(cxx) is None:
        return None, f"C++ compiler {cxx!r} not found"
    # -O1: the program runs once per robot; Pinocchio's joint variant needs larger Boost limits.
    cmd = [cxx, "-std=c++17", "-O1", "-w", *BOOST_DEFINES, f"-I{pin_prefix / 'include'}", f"-I{eigen}",
           f"-I{casadi_dir / 'include'}", f"-DBENCH_VERSIONS=\"pin{pin.__version__}-casadi{ca.__version__}\"",
           str(SOURCE)]
    libs = [f"-L{casadi_dir}", "-lcasadi", f"-Wl,-rpath,{casadi_dir}"]
    note = (f"  compiling bench/pinocchio_casadi.cpp (Pinocchio {pin.__version__} on casadi::SX; "
            f"several minutes, once: cached in {cache})")
    try:
        return compile_cached("pinocchio_casadi", cmd, libs, [SOURCE, MODEL_READER], note), ""
    except (RuntimeError, subprocess.SubprocessError) as exc:
        return None, f"compiling {SOURCE.name} failed: {str(exc).splitlines()[0]}"


def with_cse(f: Any) -> Any:
    """``f`` rebuilt with common subexpression elimination, as the project emits its own."""
    import casadi as ca
    x = f.sx_in()
    return ca.Function(f.name(), x, f.call(x), f.name_in(), f.name_out(), {"cse": True})


def peer_functions(exe: Path, model_file: Path, work: Path) -> dict[str, Any]:
    """The peer's Functions (cse) for the model in ``model_file`` (run.write_pin_model)."""
    import casadi as ca
    out = work / "peer"
    out.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run([str(exe), str(model_file), str(out)], capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed")
    return {k: with_cse(ca.Function.load(str(out / f"{k}.casadi"))) for k in QUANTITIES}


def peer_deviation(functions: dict[str, Any], oracle: Any, states: list[tuple[np.ndarray, ...]]) -> float:
    """Largest relative difference of the peer's Functions from Python Pinocchio."""
    import pinocchio as pin
    m, d, fid = oracle.model, oracle.model.createData(), oracle.tip_frame_id
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    worst = 0.0
    for q, v, a in states:
        qp = oracle.q_pin(q)
        M = pin.crba(m, d, qp)
        ref = {"M": np.triu(M) + np.triu(M, 1).T, "C": pin.computeCoriolisMatrix(m, d, qp, v).copy(),
               "G": pin.computeGeneralizedGravity(m, d, qp).copy(),
               "J": pin.computeFrameJacobian(m, d, qp, fid, lwa).copy(),
               "inverse_dynamics": pin.rnea(m, d, qp, v, a).copy(),
               "forward_dynamics": pin.aba(m, d, qp, v, a).copy()}
        pin.computeJointJacobiansTimeVariation(m, d, qp, v)
        ref["Jdot"] = pin.getFrameJacobianTimeVariation(m, d, fid, lwa).copy()
        values = {"q": qp, "qd": v, "qdd": a, "tau": a}
        for k, r in ref.items():
            got = np.asarray(functions[k](*[values[s] for s in INPUTS[k].split()]), dtype=float)
            worst = max(worst, float(np.abs(got.reshape(r.shape) - r).max() / max(1.0, np.abs(r).max())))
    return worst


def peer_library(functions: dict[str, Any], folder: Path, cc: str, flags: list[str],
                 large_flags: list[str] | None = None, large_operations: int = 0,
                 count: Callable[[Any], int] | None = None) -> Path:
    """One shared library libpeer.so with entry points peer_<quantity> (CasADi's C), one
    translation unit per function as in our builds; the functions of at least
    ``large_operations`` operations (by ``count``) compiled with ``large_flags`` too, the rule
    our builds follow (toolchain.large_function_flags), so that both sides get the same flags."""
    import casadi as ca
    folder.mkdir(parents=True, exist_ok=True)
    objects = []
    for name, f in functions.items():
        stem = f"peer_{name}"
        gen = ca.CodeGenerator(f"{stem}.c", {"with_header": False})
        gen.add(f)
        gen.generate(str(folder) + os.sep)
        counted = f.expand() if f.is_a("MXFunction") else f       # as FunctionSpec.operations
        large = bool(large_flags) and count is not None and count(counted) >= large_operations
        obj = folder / f"{stem}.o"
        subprocess.run([cc, *flags, *(large_flags if large else []), "-fPIC", "-c",
                        str(folder / f"{stem}.c"), "-o", str(obj)],
                       check=True, capture_output=True, text=True)
        objects.append(str(obj))
    lib = folder / "libpeer.so"
    subprocess.run([cc, *flags, "-shared", *objects, "-o", str(lib), "-lm"],
                   check=True, capture_output=True, text=True)
    return lib


def peer_results(exe: Path, oracle: Any, states: list, write_model: Callable[..., None],
                 count: Callable[[Any], int]) -> tuple[dict[str, Any], dict[str, int], float]:
    """(Functions, operation counts, deviation from Python Pinocchio) for one robot."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.txt"
        write_model(oracle, states, path)
        functions = peer_functions(exe, path, Path(tmp))
    ops = {k: count(f) for k, f in functions.items()}
    return functions, ops, peer_deviation(functions, oracle, states[:5])

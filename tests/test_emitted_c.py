"""The emitted C keeps CasADi's calling convention after emit's rewriting of input reads.

emit._hoist_input_checks replaces CasADi's per-element `arg[k]? arg[k][j] : 0` by direct reads
and one null test per function. A null input must still read as zeros, and the rewriting must
still find CasADi's pattern (a newer CasADi that spells it differently would silently lose it).
"""

from __future__ import annotations

import ctypes
import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from generator import emit  # noqa: E402

PER_ELEMENT_READ = re.compile(r"arg\[\d+\]\? arg\[\d+\]\[\d+\] : 0")


def _entry(lib: ctypes.CDLL, symbol: str):
    f = getattr(lib, symbol)
    f.restype = ctypes.c_int
    work = getattr(lib, f"{symbol}_work")
    sizes = [ctypes.c_longlong() for _ in range(4)]
    assert work(*[ctypes.byref(s) for s in sizes]) == 0
    return f, [s.value for s in sizes]


def _call(lib: ctypes.CDLL, symbol: str, inputs: list[np.ndarray | None], out_sizes: list[int]):
    f, (n_arg, n_res, n_iw, n_w) = _entry(lib, symbol)
    arg = (ctypes.c_void_p * max(n_arg, 1))()
    for k, x in enumerate(inputs):
        arg[k] = None if x is None else x.ctypes.data
    outs = [np.full(size, np.nan) for size in out_sizes]
    res = (ctypes.c_void_p * max(n_res, 1))()
    for k, y in enumerate(outs):
        res[k] = y.ctypes.data
    iw = (ctypes.c_longlong * max(n_iw, 1))()
    w = (ctypes.c_double * max(n_w, 1))()
    assert f(arg, res, iw, w, 0) == 0
    return outs


@pytest.mark.parametrize("name, sizes", [("G", ["n"]), ("C", ["nn"]), ("inverse_dynamics", ["n"]),
                                         ("all", ["nn", "nn", "n", "6n", "6n", "16"])])
def test_a_null_input_reads_as_zeros(models, name: str, sizes: list[str]):
    robot = models("panda")
    n = robot.n
    out_sizes = [{"n": n, "nn": n * n, "6n": 6 * n, "16": 16}[s] for s in sizes]
    lib = ctypes.CDLL(str(robot.folder / f"lib{robot.name}.so"))
    rng = np.random.default_rng(3)
    arity = len(robot.manifest.functions[name].inputs)
    given = [rng.uniform(-1, 1, n) for _ in range(arity)]
    for k in range(arity):
        with_null = [None if i == k else x for i, x in enumerate(given)]
        with_zeros = [np.zeros(n) if i == k else x for i, x in enumerate(given)]
        for a, b in zip(_call(lib, f"{robot.name}_{name}", with_null, out_sizes),
                        _call(lib, f"{robot.name}_{name}", with_zeros, out_sizes)):
            np.testing.assert_array_equal(a, b)


def test_the_rewriting_finds_casadis_input_reads(models):
    robot = models("panda")
    for name in robot.manifest.functions:
        text = (robot.folder / f"{robot.name}_{name}.c").read_text()
        assert not PER_ELEMENT_READ.search(text), f"{name}: a per-element input test survived"
        assert re.search(r"arg\[0\]\[\d+\]", text), f"{name}: no direct input read"
        assert "if (!arg[0]" in text, f"{name}: no entry test of the inputs"


def test_rewriting_a_function_without_inputs_changes_nothing():
    source = ("static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
              "casadi_real* w, int mem) {\n  casadi_real a0;\n  a0=1.;\n  if (res[0]!=0) res[0][0]=a0;\n"
              "  return 0;\n}\n")
    assert emit._hoist_input_checks(source) == source


def test_a_function_that_uses_arg_otherwise_is_left_alone():
    """MX code passes arg's slots past the inputs as scratch (arg1 = arg + n_in): the entry test's
    array of just the read inputs would be too short for it, so such a function keeps CasADi's
    per-element tests."""
    source = ("static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
              "casadi_real* w, int mem) {\n  const casadi_real **arg1=arg+1;\n  casadi_real a0;\n"
              "  a0=arg[0]? arg[0][2] : 0;\n  arg1[0]=w;\n  if (res[0]!=0) res[0][0]=a0;\n"
              "  return 0;\n}\n")
    assert emit._hoist_input_checks(source) == source
    plain = source.replace("  const casadi_real **arg1=arg+1;\n", "").replace("  arg1[0]=w;\n", "")
    assert "if (!arg[0])" in emit._hoist_input_checks(plain)


HEAD = ("static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
        "casadi_real* w, int mem) {\n  casadi_real a0, a1, a2, a3;\n")


def _batched(body: str) -> str:
    """``body`` (CasADi-style statements over arg[k]? arg[k][j] : 0) through the emitted rewrites."""
    source = HEAD + body + "  return 0;\n}\n"
    return emit._batch_trig(emit._inline_trig("#include <math.h>\n" + emit._hoist_input_checks(source)))


def test_batched_angles_are_the_inputs_they_were_read_from():
    """Sines and cosines of input elements come from one robotgen_sincos call at entry over the
    range of elements used, each call replaced by the element's slot; a sine of anything else,
    or of a variable reassigned since its read, stays a call."""
    text = _batched("  a0=arg[0]? arg[0][3] : 0;\n  a1=cos(a0);\n  a2=arg[0]? arg[0][1] : 0;\n"
                    "  a3=sin(a2);\n  a1=(a1+a3);\n  a2=(a2+a0);\n  a3=sin(a2);\n  a0=cos(a0);\n"
                    "  if (res[0]!=0) res[0][0]=a1;\n  if (res[0]!=0) res[0][1]=a3;\n")
    code = text.split("casadi_f0(", 1)[1]
    assert "ROBOTGEN_SINCOS(arg[0] + 1, 3, robotgen_c, robotgen_s);" in code
    assert "a1=robotgen_c[2];" in code and "a3=robotgen_s[0];" in code and "a0=robotgen_c[2];" in code
    assert "a3=robotgen_sin(a2);" in code                 # of a2 + a0: a call
    # the call follows the entry test (which may re-enter with zeros), the arrays are declared
    # with the other locals (C89)
    assert code.index("ROBOTGEN_SINCOS(") > code.index("return casadi_f0(given")
    assert code.index("casadi_real robotgen_c[3], robotgen_s[3];") < code.index("if (!arg[0])")


def test_angles_of_two_inputs_are_gathered():
    text = _batched("  a0=arg[0]? arg[0][0] : 0;\n  a1=cos(a0);\n  a2=arg[1]? arg[1][2] : 0;\n"
                    "  a3=sin(a2);\n  a1=(a1*a3);\n  if (res[0]!=0) res[0][0]=a1;\n")
    code = text.split("casadi_f0(", 1)[1]
    assert "robotgen_x[0]=arg[0][0];" in code and "robotgen_x[1]=arg[1][2];" in code
    assert "ROBOTGEN_SINCOS(robotgen_x, 2, robotgen_c, robotgen_s);" in code
    assert "a1=robotgen_c[0];" in code and "a3=robotgen_s[1];" in code


def test_batched_function_computes_each_angles_sine_and_cosine(tmp_path):
    """The rewritten C, compiled with our flags (the batch) and with -DROBOTGEN_TRIG_LIBM (libm's
    calls through the same slots), against NumPy's cos and sin of each input element, on angles
    of every range including the libm fallback: a wrong slot or a swapped array fails."""
    import subprocess
    from generator import toolchain
    body = "".join(f"  a0=arg[0]? arg[0][{j}] : 0;\n  a1=cos(a0);\n  a2=sin(a0);\n"
                   f"  if (res[0]!=0) res[0][{2 * j}]=a1;\n  if (res[0]!=0) res[0][{2 * j + 1}]=a2;\n"
                   for j in range(7))
    source = "typedef double casadi_real;\ntypedef long long casadi_int;\n" + _batched(body)
    assert "ROBOTGEN_SINCOS(arg[0], 7," in source and "=cos(" not in source
    (tmp_path / "f.c").write_text(source.replace("static int casadi_f0", "int casadi_f0", 1))
    libs = {}
    for tag, extra in (("inline", []), ("libm", ["-DROBOTGEN_TRIG_LIBM"])):
        lib = tmp_path / f"lib{tag}.so"
        subprocess.run([toolchain.compiler(), *toolchain.cflags(), *extra, f"-I{emit.CSRC}", "-shared",
                        "-fPIC", "-o", str(lib), str(tmp_path / "f.c"), "-lm"], check=True)
        libs[tag] = ctypes.CDLL(str(lib))
    rng = np.random.default_rng(3)
    for x in (rng.uniform(-4, 4, 7), rng.uniform(-1e5, 1e5, 7),
              np.array([0.1, 9e5, -2.0, np.pi, 1e300, -0.0, 5.0])):
        want = np.empty(14)
        want[0::2], want[1::2] = np.cos(x), np.sin(x)
        for tag, lib in libs.items():
            out = np.zeros(14)
            arg = (ctypes.c_void_p * 1)(x.ctypes.data)
            res = (ctypes.c_void_p * 1)(out.ctypes.data)
            assert lib.casadi_f0(arg, res, None, None, 0) == 0
            np.testing.assert_allclose(out, want, rtol=0, atol=5e-16, err_msg=tag)

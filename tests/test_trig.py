"""The sine and cosine the generated C inlines (generator/csrc/robotgen_trig.h) against libm.

The header is compiled as the generated files are (our compiler flags; also with the flags that
make it fall back to libm), and its results are
compared with Python's math.sin and math.cos (the platform's libm) argument by argument, in
units in the last place of libm's result: random angles over several ranges, the arguments
nearest to multiples of pi/2 (where the range reduction loses most), the fallback range, and
the special values. The emitted files must call it instead of libm.
"""

from __future__ import annotations

import ctypes
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from generator import emit, toolchain  # noqa: E402

WRAPPER = """
#include "robotgen_trig.h"
int inlined(void) { return ROBOTGEN_TRIG_INLINE; }
int batch(void) { return ROBOTGEN_TRIG_BATCH; }
void evaluate(const double* x, double* s, double* c, long n) {
  long i;
  for (i = 0; i < n; ++i) { s[i] = robotgen_sin(x[i]); c[i] = robotgen_cos(x[i]); }
}
/* robotgen_sincos over runs of 1, 2, ..., 9 angles in turn: every tail of the four-lane path */
void evaluate_batch(const double* x, double* s, double* c, long n) {
  long i = 0;
  int m = 1;
  while (i < n) {
    if (m > n - i) m = (int)(n - i);
    robotgen_sincos(x + i, m, c + i, s + i);
    i += m;
    m = m % 9 + 1;
  }
}
"""


VARIANTS = {
    "vector": [],                                   # GCC/Clang compiling C: the vector paths
    "scalar": ["-DROBOTGEN_TRIG_SCALAR"],           # what other compilers and C++ get
    # the four-lane vectors on pairs of SSE registers, without fused multiply-adds, and their
    # lane-by-lane test for far angles (AVX takes one movmsk)
    "vector without AVX": ["-O2", "-fno-math-errno", "-mno-avx"],
    "libm requested": ["-DROBOTGEN_TRIG_LIBM"],     # bench/emitted.py's baseline
    # flags that would break the reduction (plain -O2 with them: without fused multiply-adds
    # gcc folds the rounding shifter away): the header must fall back to libm
    "fast-math": ["-O2", "-ffast-math"],
    "associative-math": ["-O2", "-fassociative-math", "-fno-signed-zeros", "-fno-trapping-math"],
}


@pytest.fixture(scope="module", params=list(VARIANTS))
def trig(request, tmp_path_factory):
    """The header compiled with our flags (plus a variant's) into a small library."""
    folder = tmp_path_factory.mktemp("trig")
    (folder / "wrapper.c").write_text(WRAPPER)
    lib = folder / "libtrig.so"
    obj = folder / "wrapper.o"
    flags = VARIANTS[request.param] if "-O2" in VARIANTS[request.param] else \
        [*toolchain.cflags(), *VARIANTS[request.param]]
    subprocess.run([toolchain.compiler(), *flags, "-fPIC",
                    f"-I{emit.CSRC}", "-c", "-o", str(obj), str(folder / "wrapper.c")], check=True)
    # linked without the variant's flags: a library linked with -ffast-math would switch this
    # whole test process to flushing subnormals to zero (crtfastmath)
    subprocess.run([toolchain.compiler(), "-shared", "-o", str(lib), str(obj), "-lm"], check=True)
    c_lib = ctypes.CDLL(str(lib))
    pointer = ctypes.POINTER(ctypes.c_double)
    c_lib.evaluate.argtypes = [pointer, pointer, pointer, ctypes.c_long]
    c_lib.evaluate_batch.argtypes = [pointer, pointer, pointer, ctypes.c_long]

    def calling(entry):
        def evaluate(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            x = np.ascontiguousarray(x, dtype=float)
            s, c = np.empty_like(x), np.empty_like(x)
            entry(*(a.ctypes.data_as(pointer) for a in (x, s, c)), x.size)
            return s, c
        return evaluate
    evaluate = calling(c_lib.evaluate)
    evaluate.batch = calling(c_lib.evaluate_batch)
    evaluate.variant = request.param
    evaluate.inlined = bool(c_lib.inlined())
    evaluate.lanes = c_lib.batch()
    return evaluate


def both(trig):
    """The one-angle functions and the batch (robotgen_sincos), each as (sin, cos) of x."""
    return (trig, trig.batch)


def test_inlined_with_our_flags_and_libm_with_the_unsafe_ones(trig):
    """The inlined path must be the one our builds get (a guard that turned it off would pass
    every accuracy test with libm's own results), and libm's under the flags that break it."""
    assert trig.inlined == (trig.variant in ("vector", "scalar", "vector without AVX"))
    assert trig.lanes == {"vector": 4, "scalar": 1, "vector without AVX": 4}.get(trig.variant, 0)


def _ulps(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.max(np.abs(got - want) / np.spacing(np.abs(want))))


def _libm(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.array([math.sin(v) for v in x]), np.array([math.cos(v) for v in x])


# where libm takes over (ROBOTGEN_FAR in the header)
FAR = 1.0e5


@pytest.mark.parametrize("scale", [1e-9, 0.78, 3.2, 40.0, 1e4, 0.99 * FAR, 7.9e5])
def test_random_angles_within_2_ulp(trig, scale: float):
    x = np.random.default_rng(int(scale * 10) + 1).uniform(-scale, scale, 20000)
    want_s, want_c = _libm(x)
    for f in both(trig):
        s, c = f(x)
        assert _ulps(s, want_s) <= 2.0
        assert _ulps(c, want_c) <= 2.0


def _nearest_to_multiples_of_half_pi(kmax: int) -> np.ndarray:
    """The doubles nearest to k pi/2 for |k| <= kmax: k pi/2 in x87 long double (pi/2 to 64
    bits: the product's error, under 1e-14 for these k, is far below a double's spacing there),
    rounded to double. Where the reduced angle is tiny, the reduction's own error shows."""
    half_pi = np.longdouble("1.57079632679489661923132169163975144")
    if np.finfo(np.longdouble).nmant < 63:
        pytest.skip("long double is no wider than double here")
    k = np.arange(-kmax, kmax + 1).astype(np.longdouble)
    return (k * half_pi).astype(float)


def test_nearest_to_multiples_of_half_pi(trig):
    """Every k up to the far bound, with each nearest double's two neighbours on each side."""
    centre = _nearest_to_multiples_of_half_pi(int(FAR / (math.pi / 2)))
    centre = centre[np.abs(centre) < FAR]
    below, above = np.nextafter(centre, -np.inf), np.nextafter(centre, np.inf)
    x = np.concatenate([centre, below, above, np.nextafter(below, -np.inf), np.nextafter(above, np.inf)])
    want_s, want_c = _libm(x)
    for f in both(trig):
        s, c = f(x)
        assert _ulps(s, want_s) <= 2.0
        assert _ulps(c, want_c) <= 2.0


@pytest.mark.parametrize("f", ["single", "batch"])
def test_fallback_is_libm_and_special_values(trig, f: str):
    f = trig if f == "single" else trig.batch
    x = np.array([FAR, -FAR, 1e6, -3.5e12, 1e300, np.inf, -np.inf, np.nan])
    s, c = f(x)
    want_s, want_c = _libm(x[:5])
    np.testing.assert_array_equal(s[:5], want_s)
    np.testing.assert_array_equal(c[:5], want_c)
    assert np.isnan(s[5:]).all() and np.isnan(c[5:]).all()
    # in the batch, an angle beyond the reduction among near ones: each lane gets its own
    x = np.array([0.5, 1e6, -2.0, 3.0, 1e300, 0.25, np.nan, -1e7, 0.1, 0.999 * FAR, -FAR])
    s, c = f(x)
    want_s, want_c = _libm(np.nan_to_num(x))
    far = np.abs(x) >= FAR
    np.testing.assert_array_equal(s[far], want_s[far])
    np.testing.assert_array_equal(c[far], want_c[far])
    assert _ulps(s[~far & ~np.isnan(x)], want_s[~far & ~np.isnan(x)]) <= 2.0
    assert _ulps(c[~far & ~np.isnan(x)], want_c[~far & ~np.isnan(x)]) <= 2.0
    assert np.isnan(s[6]) and np.isnan(c[6])
    s, c = f(np.array([0.0, -0.0]))
    np.testing.assert_array_equal(s, [0.0, 0.0])
    np.testing.assert_array_equal(c, [1.0, 1.0])
    # sin(-0) may be +0 (the header says so: keeping the sign cost panda's J 4 %)


@pytest.mark.parametrize("compiler_flags", [["-std=c89"], ["-std=c99", "-pedantic-errors"],
                                            ["-x", "c++", "-std=c++17", "-pedantic-errors"],
                                            # CasADi lets its users change the type
                                            ["-Dcasadi_real=float", "-Werror=incompatible-pointer-types",
                                             "-Werror=psabi"],
                                            ["-O2", "-Wall", "-Werror"]])
def test_emitted_file_compiles_as_c89_c99_and_cpp(models, tmp_path, compiler_flags):
    """C89 gets libm's sin and cos (no inline functions there); C++ the plain path; a casadi_real
    other than double libm's calls; plain -O2 (no AVX) compiles without a warning."""
    source = models("planar2").folder / "planar2_M.c"
    cc = toolchain.compiler()
    if "c++" in compiler_flags:
        cc = "g++"
    proc = subprocess.run([cc, *compiler_flags, "-c", str(source), "-o", str(tmp_path / "m.o")],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "error" not in proc.stderr


def test_emitted_functions_call_it(models):
    text = (models("planar2").folder / "planar2_M.c").read_text()
    assert "#define ROBOTGEN_TRIG_H" in text
    code = text.split("static int casadi_f0(", 1)[1]
    # planar2: M = M(cos q2): computed at entry (q2 alone, read in place), read from there
    assert "ROBOTGEN_SINCOS(arg[0] + 1, 1, robotgen_c, robotgen_s);" in code
    assert "=robotgen_c[0];" in code
    assert emit._TRIG_CALL.search(code) is None and "robotgen_cos(" not in code

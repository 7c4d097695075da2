"""The C/CMake export: the comment escaper, the header, and a real CMake build of panda's export.

The CMake test configures, builds and installs the export into a temporary prefix, runs its
example at stored states, builds a consumer project with find_package (C against the shared
and the static library, C++ against the Eigen header when Eigen3 is found) and compares every
printed number with the Python model to 1e-12. These rows compare two compilations of the same
generated code: they prove the export is complete and wired correctly (storage order, argument
order, sizes), not the dynamics (tests/test_against_pinocchio.py does that).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from generator.c_api import comment_text, render_header, size_macros
from generator.errors import BuildError
from generator.export import export, export_build

ROBOT = "panda"
CMAKE = shutil.which("cmake")
needs_cmake = pytest.mark.skipif(CMAKE is None, reason="cmake not installed (apt-get install "
                                 "cmake; .ci/system-packages installs it): export build not tested")
# Stored states: q, qd, qdd, tau for the 7 joints of the Panda, within its joint ranges.
STATES = [
    [[0.0] * 7, [0.0] * 7, [0.0] * 7, [0.0] * 7],
    [[0.3, -0.7, 0.5, -2.0, 0.4, 1.9, -0.6], [0.5, -0.4, 0.3, 0.8, -0.9, 0.2, 1.1],
     [1.0, -2.0, 0.5, 0.7, -0.3, 1.5, -1.2], [2.0, -30.0, 5.0, 10.0, -1.0, 0.5, 0.2]],
    [[-1.2, 0.9, -2.1, -1.1, 2.3, 3.0, 2.5], [-1.5, 1.2, -0.8, 0.6, 2.0, -1.7, 0.9],
     [0.2, 0.4, -0.6, 0.8, -1.0, 1.2, -1.4], [-5.0, 20.0, -3.0, -8.0, 0.7, -0.4, 0.1]],
]


def test_comment_text_cannot_end_a_comment_or_form_a_trigraph():
    nasty = "a */ b /* c ??= d ??/ e\u00e9\u2014 f\n\tg\x00 h *//*  ??? \\"
    safe = comment_text(nasty)
    assert "*/" not in safe and "/*" not in safe and "??" not in safe
    assert all(32 <= ord(ch) < 127 for ch in safe) and not safe.endswith("\\")
    assert "e\\xe9\\u2014" in safe and "f\\x0a\\x09g" in safe    # escape.c_comment's escapes
    assert comment_text("x" * 50, limit=10) == "x" * 10 + " ..."


def _functions(n: int = 2) -> dict:
    return {"M": {"inputs": [["q", n]], "outputs": [["M", [n, n]]], "vector": [False],
                  "doc": "mass */ matrix"},
            "G": {"inputs": [["q", n]], "outputs": [["G", [n, 1]]], "vector": [True], "doc": "g"}}


def test_header_macros_prototypes_and_escaped_text():
    text = render_header("arm", 2, _functions(), ["j1", "j2"], {"source": "x */ y\u00b2"}, "banner")
    assert "#define ARM_NQ     2" in text and "#define ARM_M_ROWS 2" in text
    assert "int arm_M_eval(const double* in_q, double* out_M);" in text
    assert "int arm_G_batch(long long count, const double* in_q, double* out_G);" in text
    body = text[text.index("/*") + 2:]
    assert body.count("*/") == body.count("/*") + 1       # every comment closes exactly once
    assert "y\\xb2" in text and "column-major" in text and "reentrant" in text


def test_header_refuses_names_that_are_not_c_identifiers_and_size_conflicts():
    bad = _functions()
    bad["M"]["inputs"] = [["q; system()", 2]]
    with pytest.raises(BuildError, match="not a C identifier"):
        size_macros("arm", 2, bad)
    clash = _functions()
    clash["G"]["inputs"] = [["q", 3]]
    with pytest.raises(BuildError, match="ARM_Q_SIZE would be both 2 and 3"):
        size_macros("arm", 2, clash)


def test_export_never_overwrites_a_folder_that_is_not_an_export(tmp_path, planar2):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    with pytest.raises(BuildError, match="not an earlier export"):
        export_build(Path(planar2.folder), mine)
    assert (mine / "notes.txt").read_text() == "keep me"
    first = export_build(Path(planar2.folder), tmp_path / "exp")
    again = export_build(Path(planar2.folder), tmp_path / "exp")          # an export: replaced
    assert first.files == again.files and "include/planar2_dynamics.h" in first.files


# ---------------------------------------------------------------------------------------------
# CMake


def _run(cmd: list[str], cwd: Path | None = None, stdin: str | None = None) -> str:
    out = subprocess.run(cmd, cwd=cwd, input=stdin, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, f"{' '.join(cmd)}:\n{out.stdout}\n{out.stderr}"
    return out.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory, models):
    """panda's export, built and installed with CMake into a temporary prefix."""
    if CMAKE is None:
        pytest.skip("cmake not installed (apt-get install cmake): export build not tested")
    models(ROBOT)                          # the session's build, reused by the export
    tmp = tmp_path_factory.mktemp("export")
    result = export(ROBOT, tmp / "export")
    build, prefix = tmp / "build", tmp / "prefix"
    _run([CMAKE, "-S", str(result.folder), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release"])
    _run([CMAKE, "--build", str(build), "-j", "2"])
    _run([CMAKE, "--install", str(build), "--prefix", str(prefix)])
    return {"export": result.folder, "build": build, "prefix": prefix, "tmp": tmp}


def _parse(text: str) -> dict[str, np.ndarray]:
    """'<name> <rows> <cols> v...' lines (column-major) -> name: (rows, cols) arrays."""
    out = {}
    for line in text.splitlines():
        name, rows, cols, *values = line.split()
        rows, cols = int(rows), int(cols)
        assert len(values) == rows * cols, line[:80]
        out[name] = np.array(values, dtype=float).reshape(cols, rows).T
    return out


def _python_outputs(robot, state) -> dict[str, np.ndarray]:
    """Every function of the Python model at ``state``, keyed '<function>.<output>'."""
    import json
    manifest = json.loads((Path(robot.folder) / "manifest.json").read_text())
    values = dict(zip(("q", "qd", "qdd", "tau"), (np.array(v) for v in state)))
    out = {}
    for name, f in manifest["functions"].items():
        result = getattr(robot, name)(*(values[nm] for nm, _ in f["inputs"]))
        results = tuple(result) if len(f["outputs"]) > 1 else (result,)
        for (out_name, (rows, cols)), value in zip(f["outputs"], results):
            out[f"{name}.{out_name}"] = np.asarray(value).reshape(rows, cols)
    return out


def _close(c: np.ndarray, py: np.ndarray, what: str) -> None:
    err = np.max(np.abs(c - py)) / max(1.0, np.max(np.abs(py)))
    assert err <= 1e-12, f"{what}: C export differs from Python by {err:.2e} (relative)"


@needs_cmake
@pytest.mark.slow
def test_export_example_matches_python_model(installed, models):
    robot = models(ROBOT)
    assert not list(Path(installed["export"]).rglob("*.py"))            # no Python in the export
    for state in STATES:
        printed = _parse(_run([str(installed["build"] / f"{ROBOT}_example"),
                               *(repr(x) for row in state for x in row)]))
        expected = _python_outputs(robot, state)
        assert set(printed) == set(expected) and len(expected) >= 15
        for key, value in expected.items():
            _close(printed[key], value, key)


_CONSUMER_CMAKE = """\
cmake_minimum_required(VERSION 3.14)
project(consumer LANGUAGES C)
include(CheckLanguage)
check_language(CXX)
if(CMAKE_CXX_COMPILER)
  enable_language(CXX)
endif()
find_package({r}_dynamics REQUIRED)
add_executable(consumer_shared consumer.c)
target_link_libraries(consumer_shared PRIVATE {r}_dynamics::{r}_dynamics)
add_executable(consumer_static consumer.c)
target_link_libraries(consumer_static PRIVATE {r}_dynamics::{r}_dynamics_static)
if(TARGET {r}_dynamics::eigen AND CMAKE_CXX_COMPILER)
  add_executable(consumer_eigen consumer.cpp)
  target_link_libraries(consumer_eigen PRIVATE {r}_dynamics::eigen)
endif()
"""
# Reads K states of q, qd (2 * NQ numbers each) from stdin; batch M and G, C at each state.
_CONSUMER_C = """\
#include <stdio.h>
#include "{r}_dynamics.h"
#define K 3
int main(void) {{
    double q[K * {R}_NQ], qd[K * {R}_NQ], M[K * {R}_M_SIZE], G[K * {R}_G_SIZE], C[{R}_C_SIZE];
    int k, i;
    for (k = 0; k < K; ++k) {{
        for (i = 0; i < {R}_NQ; ++i) if (scanf("%lf", &q[k * {R}_NQ + i]) != 1) return 3;
        for (i = 0; i < {R}_NQ; ++i) if (scanf("%lf", &qd[k * {R}_NQ + i]) != 1) return 3;
    }}
    if ({r}_n_joints() != {R}_NQ) return 4;
    if ({r}_M_batch(K, q, M) || {r}_G_batch(K, q, G)) return 5;
    for (k = 0; k < K; ++k) {{
        if ({r}_C_eval(q + k * {R}_NQ, qd + k * {R}_NQ, C)) return 5;
        printf("M%d %d %d", k, {R}_M_ROWS, {R}_M_COLS);
        for (i = 0; i < {R}_M_SIZE; ++i) printf(" %.17g", M[k * {R}_M_SIZE + i]);
        printf("\\nG%d %d %d", k, {R}_G_ROWS, {R}_G_COLS);
        for (i = 0; i < {R}_G_SIZE; ++i) printf(" %.17g", G[k * {R}_G_SIZE + i]);
        printf("\\nC%d %d %d", k, {R}_C_ROWS, {R}_C_COLS);
        for (i = 0; i < {R}_C_SIZE; ++i) printf(" %.17g", C[i]);
        printf("\\n");
    }}
    return 0;
}}
"""
_CONSUMER_CPP = """\
#include <cstdio>
#include <Eigen/Core>
#include "{r}_dynamics.hpp"
static void print(const char* name, int k, const double* v, int rows, int cols) {{
    std::printf("%s%d %d %d", name, k, rows, cols);
    for (int i = 0; i < rows * cols; ++i) std::printf(" %.17g", v[i]);
    std::printf("\\n");
}}
int main() {{
    for (int k = 0; k < 3; ++k) {{
        Eigen::Matrix<double, {r}::nq, 1> q, qd;
        for (int i = 0; i < {r}::nq; ++i) if (std::scanf("%lf", &q[i]) != 1) return 3;
        for (int i = 0; i < {r}::nq; ++i) if (std::scanf("%lf", &qd[i]) != 1) return 3;
        Eigen::MatrixXd M = {r}::M(q);                         // by value
        double g[{R}_G_SIZE];
        {r}::G(q, Eigen::Map<Eigen::Matrix<double, {R}_G_ROWS, 1>>(g));   // into a raw buffer
        Eigen::VectorXd qx = q;                                  // dynamic-size input
        Eigen::Matrix<double, {R}_C_ROWS, {R}_C_COLS> C;
        {r}::C(qx, qd, C);
        print("M", k, M.data(), {R}_M_ROWS, {R}_M_COLS);
        print("G", k, g, {R}_G_ROWS, 1);
        print("C", k, C.data(), {R}_C_ROWS, {R}_C_COLS);
    }}
    return 0;
}}
"""


@pytest.fixture(scope="module")
def consumer(installed) -> Path:
    """A project of its own that finds the installed package with find_package."""
    src = installed["tmp"] / "consumer"
    src.mkdir()
    fmt = {"r": ROBOT, "R": ROBOT.upper()}
    (src / "CMakeLists.txt").write_text(_CONSUMER_CMAKE.format(**fmt))
    (src / "consumer.c").write_text(_CONSUMER_C.format(**fmt))
    (src / "consumer.cpp").write_text(_CONSUMER_CPP.format(**fmt))
    build = installed["tmp"] / "consumer-build"
    _run([CMAKE, "-S", str(src), "-B", str(build), f"-DCMAKE_PREFIX_PATH={installed['prefix']}"])
    _run([CMAKE, "--build", str(build), "-j", "2"])
    return build


def _check_consumer(exe: Path, robot) -> None:
    stdin = "\n".join(" ".join(repr(x) for x in s[0] + s[1]) for s in STATES)
    printed = _parse(_run([str(exe)], stdin=stdin))
    for k, (q, qd, _, _) in enumerate(STATES):
        _close(printed[f"M{k}"], robot.M(np.array(q)), f"M at state {k}")
        _close(printed[f"G{k}"], robot.G(np.array(q)).reshape(-1, 1), f"G at state {k}")
        _close(printed[f"C{k}"], robot.C(np.array(q), np.array(qd)), f"C at state {k}")


@needs_cmake
@pytest.mark.slow
@pytest.mark.parametrize("kind", ["shared", "static"])
def test_find_package_consumer_matches_python_model(consumer, models, kind):
    _check_consumer(consumer / f"consumer_{kind}", models(ROBOT))


@needs_cmake
@pytest.mark.slow
def test_eigen_header_consumer_matches_python_model(consumer, models):
    exe = consumer / "consumer_eigen"
    if not exe.exists():
        pytest.skip("Eigen3 or a C++ compiler not found by CMake (apt-get install libeigen3-dev "
                    "g++): the C++ header is not tested")
    _check_consumer(exe, models(ROBOT))


def test_export_declares_what_the_wrapper_defines(tmp_path, planar2):
    """The library compiles the wrapper after the header: a wrong prototype fails to compile."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    folder = export_build(Path(planar2.folder), tmp_path / "exp").folder
    unity = ["-fsyntax-only", "-I", str(folder / "include"), "-I", str(folder / "src"),
             str(folder / "src" / "planar2_dynamics.c")]
    _run([cc, "-Wall", "-Werror", *unity])
    header = folder / "include" / "planar2_dynamics.h"
    text = header.read_text()
    wrong = text.replace("int planar2_M_eval(const double* in_q,", "int planar2_M_eval(const float* in_q,")
    assert wrong != text
    header.write_text(wrong)
    out = subprocess.run([cc, *unity], capture_output=True, text=True, timeout=120)
    assert out.returncode != 0 and "conflicting types" in out.stderr


def test_export_readme_escapes_names_for_markdown(planar2):
    """Joint names went into the export's README.md as they were: `a<b>&c` an HTML tag there."""
    import json
    from generator.export import render_export
    manifest = json.loads((Path(planar2.folder) / "manifest.json").read_text())
    manifest["joint_names"] = ["a<b>&c", "x_1*[y](z)`"]
    readme = render_export(manifest, Path(planar2.folder))["README.md"].decode("ascii")
    assert r"a\<b\>\&c" in readme and r"x\_1\*\[y\]\(z\)\`" in readme
    assert "<b>" not in readme and "[y](z)" not in readme


def test_export_compiles_its_large_functions_as_the_builds_do(models):
    """The CMake project gives -mforce-drap (gcc, x86) to the functions of
    toolchain.LARGE_FUNCTION_OPERATIONS operations or more, and only to them."""
    import json
    import re
    from generator.export import render_export
    from generator.toolchain import LARGE_FUNCTION_OPERATIONS
    panda = models("panda")
    manifest = json.loads((Path(panda.folder) / "manifest.json").read_text())
    text = render_export(manifest, Path(panda.folder))["CMakeLists.txt"].decode("ascii")
    listed = set(re.search(r"set_source_files_properties\(([^)]*?)\s+PROPERTIES COMPILE_OPTIONS "
                           r"-mforce-drap\)", text, re.S).group(1).split())
    big = {f"src/panda_{n}.c" for n, f in manifest["functions"].items()
           if f["operations"] >= LARGE_FUNCTION_OPERATIONS}
    assert listed == big and "src/panda_C.c" in listed and "src/panda_M.c" not in listed

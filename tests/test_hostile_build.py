"""The build stage under hostile or broken conditions: text that tries to become code, damaged
artifacts, planted links, killed builds, a missing compiler, and odd call arguments."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import generator
from generator.errors import BuildError, GeneratorError
from conftest import processes, start_generate, wait_for
from generator.model import Model

ROOT = Path(__file__).resolve().parent.parent
PLANAR = (ROOT / "robots" / "planar2.yaml").read_text()

# Text built to leave a Python string or comment, a C comment, or a C line (trigraph and
# backslash splices), each trying to create the file PWNED in the current folder.
PAYLOADS = [
    '"""\nopen("PWNED", "w").write("x")\n"""',
    "'''\nopen('PWNED', 'w').write('x')\n'''",
    "*/ int pwned = system(\"touch PWNED\"); /*",
    "??/\nint pwned = 1;",
    "\\\nopen('PWNED','w')",
    "\u2028open('PWNED','w')\u2029",
    "#\x0bopen('PWNED','w')",
]


def _import_everything(model: Model) -> None:
    model.numpy.M(np.zeros(model.n))                  # the generated Python module
    model.M(np.zeros(model.n))                        # the compiled extension
    Model(model.folder, call_path="ctypes").M(np.zeros(model.n))   # the C library


@pytest.mark.parametrize("payload", PAYLOADS, ids=range(len(PAYLOADS)))
def test_text_fields_never_become_code(payload: str, tmp_path: Path, monkeypatch):
    """Source and licence strings and the folder of the description reach generated files
    (banners, docstrings, manifest); none of them may run."""
    monkeypatch.chdir(tmp_path)
    # paths must be printable (robots.resolve refuses control characters); the rest of the
    # payload stays in the folder name, and all of it in the free-text fields
    folder = tmp_path / "".join(ch if ch.isprintable() and ch != "/" else "_" for ch in payload)
    folder.mkdir()
    path = folder / "arm.yaml"
    kept = [line for line in PLANAR.replace("name: planar2", "name: arm").splitlines()
            if not line.startswith(("source:", "licence:", "license:"))]
    text = "\n".join(kept) + f"\nsource: {json.dumps(payload)}\nlicence: {json.dumps(payload)}\n"
    path.write_text(text)
    model = generator.load(path, out=tmp_path / "gen", verbose=False)
    _import_everything(model)
    assert not (tmp_path / "PWNED").exists()
    for name in ("arm_M.c", "arm.h", "arm_M.h", "arm_wrap.c", "arm_numpy.py"):
        body = (model.folder / name).read_text()
        assert body.isascii(), name
        # the text appears only inside the one-line banner, escaped
        assert all(line.startswith(("/* Generated", "# Generated", "'Pure-NumPy"))
                   for line in body.splitlines() if "PWNED" in line), name


@pytest.mark.parametrize("payload", PAYLOADS[:3], ids=range(3))
def test_file_names_never_become_code(payload: str, tmp_path: Path, monkeypatch):
    """A description named by its file (no name: key) is refused or built safely."""
    monkeypatch.chdir(tmp_path)
    stem = "arm.x" + payload.replace("/", "_")
    path = tmp_path / f"{stem}.yaml"
    path.write_text(PLANAR.replace("name: planar2\n", ""))
    try:
        model = generator.load(path, out=tmp_path / "gen", verbose=False)
    except GeneratorError as exc:
        assert str(path.name)[:20] in str(exc) or "name" in str(exc)
    else:
        _import_everything(model)
    assert not (tmp_path / "PWNED").exists()


@pytest.fixture()
def arm(tmp_path: Path) -> Path:
    path = tmp_path / "arm.yaml"
    path.write_text(PLANAR.replace("name: planar2", "name: arm"))
    return path


def test_truncated_extension_is_rebuilt_or_refused(arm: Path, tmp_path: Path):
    out = tmp_path / "gen"
    first = generator.generate(arm, out=out, verbose=False)
    ext = first.folder / first.manifest.python_extension["file"]
    ext.write_bytes(ext.read_bytes()[:1000])
    with pytest.raises(BuildError, match="damaged.*content hash"):
        Model(first.folder)
    again = generator.generate(arm, out=out, verbose=False)
    assert not again.reused
    assert Model(again.folder).call_path == "extension"


@pytest.mark.parametrize("artifact", ["arm_numpy.py", "casadi/M.casadi", "libarm.so"])
def test_edited_artifacts_are_detected(artifact: str, arm: Path, tmp_path: Path):
    result = generator.generate(arm, out=tmp_path / "gen", verbose=False)
    path = result.folder / artifact
    path.write_bytes(path.read_bytes() + b"\n# edited\n")
    model = Model(result.folder) if artifact != "libarm.so" else None
    with pytest.raises(BuildError, match=artifact.replace(".", r"\.")):
        if artifact == "arm_numpy.py":
            model.numpy  # noqa: B018
        elif artifact == "casadi/M.casadi":
            model.casadi("M")
        else:
            Model(result.folder, call_path="ctypes")
    assert not generator.generate(arm, out=tmp_path / "gen", verbose=False).reused


def test_edited_manifest_cannot_shrink_ctypes_buffers(arm: Path, tmp_path: Path):
    result = generator.generate(arm, out=tmp_path / "gen", verbose=False)
    path = result.folder / "manifest.json"
    data = json.loads(path.read_text())
    data["functions"]["M"]["outputs"] = [["M", [1, 1]]]
    path.write_text(json.dumps(data))
    with pytest.raises(BuildError, match="differ from the compiled library"):
        Model(result.folder, call_path="ctypes")


def test_symlinked_lock_is_refused_and_its_target_untouched(arm: Path, tmp_path: Path):
    out = tmp_path / "gen"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (out / ".lock-arm").symlink_to(victim)
    with pytest.raises(BuildError, match="symbolic link"):
        generator.generate(arm, out=out, verbose=False)
    assert victim.read_text() == "precious"
    assert not (out / "arm").exists()


def test_missing_compiler_fails_before_the_derivation(arm: Path, tmp_path: Path, monkeypatch):
    import generator.derive as derive

    def no_derivation(*args, **kwargs):
        raise AssertionError("derivation ran although no compiler exists")

    monkeypatch.setattr(derive, "kinematics", no_derivation)
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(BuildError, match="not found"):
        generator.generate(arm, out=tmp_path / "gen", verbose=False)
    assert not any((tmp_path / "gen").glob("arm*"))


def _processes_mentioning(text: str) -> list[str]:
    tools = ("gcc", "cc1", " as ", "collect2", "/ld", "_reaper.py", os.environ.get("CC", "gcc"))
    return [f"{pid}: {cmdline[:120]}" for pid, _, cmdline in processes()
            if text in cmdline and any(tool in cmdline for tool in tools)]


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc (Linux)")
def test_kill_during_compilation_leaves_no_compiler_and_the_next_build_cleans_up(
        arm: Path, tmp_path: Path):
    out = tmp_path / "gen"
    proc = start_generate(arm, out, "compiling next")
    assert wait_for(lambda: _processes_mentioning(str(out)), 30), "the compilers never started"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert wait_for(lambda: _processes_mentioning(str(out)) == [], 10, 0.05)
    assert list(out.glob(".tmp-arm-*")), "the killed build should have left its temporary folder"
    result = generator.generate(arm, out=out, verbose=False)
    assert not result.reused and not list(out.glob(".tmp-arm-*"))


@pytest.mark.parametrize("call_path", ["extension", "ctypes"])
def test_inputs_that_float_conversion_would_corrupt_are_refused(models, call_path: str):
    model = Model(models("planar2").folder, call_path=call_path)
    with pytest.raises(TypeError, match="complex"):
        model.M(np.array([0.1 + 1j, 0.2]))
    with pytest.raises(TypeError, match="masked"):
        model.M(np.ma.array([0.1, 0.2], mask=[True, False]))
    with pytest.raises(TypeError, match="real numbers"):
        model.M(None)
    with pytest.raises(TypeError, match="complex"):
        model.C.batch(np.zeros((3, 2)), np.zeros((3, 2), complex))
    with pytest.raises(TypeError, match=r"takes 1 argument \(q\), got 0"):
        model.M()
    np.testing.assert_array_equal(model.M([0.1, 0.2]), model.M(np.array([0.1, 0.2])))
    np.testing.assert_array_equal(model.M(np.array([0, 1])), model.M(np.array([0.0, 1.0])))


@pytest.mark.parametrize("call_path", ["extension", "ctypes"])
def test_all_returns_a_named_tuple(models, call_path: str):
    model = Model(models("planar2").folder, call_path=call_path)
    q, qd = np.array([0.3, -0.2]), np.array([0.5, 0.1])
    out = model.all(q, qd)
    assert out._fields == ("M", "C", "G", "J", "Jdot", "T")
    np.testing.assert_allclose(out.C, model.C(q, qd), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out.T, model.fk(q), rtol=1e-12, atol=1e-12)
    batch = model.all.batch(q[None], qd[None])
    assert batch._fields == out._fields
    np.testing.assert_allclose(batch.G[0], model.G(q), rtol=1e-12, atol=1e-12)


def test_extension_functions_have_signatures(models):
    import inspect
    model = models("planar2")
    assert str(inspect.signature(model.C)) == "(q, qd)"
    assert str(inspect.signature(model.inverse_dynamics)) == "(q, qd, qdd)"
    assert model.C.__text_signature__ == "(q, qd)"


PROBE_TABLE = r"""
#include "robotgen-table.h"
/* y = 2 x (a vector), Y = [[x0, x1], [x0 + x1, w]] (a matrix, column-major), where w is the
 * last of the work doubles the table promises (written first: a short work array would fail) */
static int twice(const double** a, double** r, long long int* iw, double* w, int m) {
    (void)iw; (void)m; r[0][0] = 2 * a[0][0]; r[0][1] = 2 * a[0][1]; return 0; }
static int matrix(const double** a, double** r, long long int* iw, double* w, int m) {
    (void)iw; (void)m; w[999] = 7.0;
    r[0][0] = a[0][0]; r[0][1] = a[0][0] + a[0][1]; r[0][2] = a[0][1]; r[0][3] = w[999];
    r[1][0] = -a[0][0]; return 0; }
static const robotgen_function T[] = {
    {"probe", "f", "twice", twice, 1, {"x"}, {2}, 1, {"y"}, {2}, {1}, {1}, "(x)"},
    {"probe", "g", "a matrix", matrix, 1, {"x"}, {2}, 2, {"Y", "z"}, {2, 1}, {2, 1}, {0, 1}, "(x)"},
};
static const robotgen_module MODULE = {"NAME", "probe module", "probe", 2, "tag", T, 2,
                                       1, 2, 1, 1000, SCRATCH};
ROBOTGEN_EXPORT struct _object* PyInit_NAME(void);
ROBOTGEN_EXPORT struct _object* PyInit_NAME(void) { return robotgen_module_init(&MODULE); }
"""


def test_extension_machinery_builds_cleanly_on_its_own(tmp_path: Path):
    """csrc/robotgen-pyext.c (with the Python and NumPy headers) and a two-function table (plain
    C, no Python header) compile with -Wall -Werror and link into a module that works: sizes,
    shapes and the work array all come from the table at run time."""
    import sysconfig
    cc = shutil.which(os.environ.get("CC", "gcc"))
    if cc is None:
        pytest.skip("no C compiler")
    csrc = ROOT / "generator" / "csrc"
    include = sysconfig.get_paths()["include"]
    flags = ["-O2", "-fPIC", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter", "-pthread",
             "-fvisibility=hidden", f"-I{csrc}"]
    machinery = [cc, *flags, f"-I{include}", f"-I{np.get_include()}", "-c",
                 str(csrc / "robotgen-pyext.c"), "-o", str(tmp_path / "machinery.o")]
    commands = [machinery]
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    # probe: the table as the generator writes it; short: scratch for 3 of g's 4 doubles
    for name, scratch in (("probe", 4), ("short", 3)):
        (tmp_path / f"{name}.c").write_text(PROBE_TABLE.replace("NAME", name)
                                            .replace("SCRATCH", str(scratch)))
        commands += [[cc, *flags, "-c", str(tmp_path / f"{name}.c"), "-o",
                      str(tmp_path / f"{name}.o")],
                     [cc, "-shared", "-pthread", str(tmp_path / "machinery.o"),
                      str(tmp_path / f"{name}.o"), "-o", str(tmp_path / f"{name}{suffix}")]]
    for command in commands:
        proc = subprocess.run(command, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    # a table whose sizes would overrun the machinery's arrays is refused at import
    proc = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, sys.argv[1]); "
                           "import short", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 1 and "ImportError: short: invalid function table (scratch " \
        "smaller than a function's matrices); regenerate the build" in proc.stderr, proc.stderr
    code = ("import sys, numpy as np; sys.path.insert(0, sys.argv[1]); import probe; "
            "x = np.array([1.0, 2.0]); Y, z = probe.g(x); b = probe.g.batch(np.array([x, -x])); "
            "print(probe.f(x).tolist(), Y.tolist(), z.tolist(), b.Y[1].tolist(), b.z.shape, "
            "type(probe.f).__name__, type(probe.f).__module__, probe.N_JOINTS, probe.g.outputs)")
    proc = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == (
        "[2.0, 4.0] [[1.0, 2.0], [3.0, 7.0]] [-1.0] [[-1.0, -2.0], [-3.0, 7.0]] (2, 1) "
        "CompiledFunction probe 2 [('Y', (2, 2)), ('z', (1, 1))]").split()


def test_a_robot_may_take_the_name_of_the_extensions_files(tmp_path: Path):
    """robotgen-pyext.c and robotgen-table.h hold a "-", which a robot's name never has: a
    robot called robotgen (whose table is robotgen_pyext.c) builds and loads."""
    description = tmp_path / "robotgen.yaml"
    description.write_text(PLANAR.replace("name: planar2", "name: robotgen"))
    model = generator.load(description, out=tmp_path / "gen")
    assert model.call_path == "extension"
    np.testing.assert_allclose(model.M([0.1, 0.2]), generator.load(
        "planar2", out=tmp_path / "gen2").M([0.1, 0.2]), rtol=1e-14)


def test_extension_capacities_agree_with_the_table_header():
    """render.py refuses what robotgen-table.h cannot hold; the two state the same numbers."""
    import re
    from generator import render
    header = (ROOT / "generator" / "csrc" / "robotgen-table.h").read_text()
    found = {k: int(v) for k, v in re.findall(r"#define ROBOTGEN_MAX_([A-Z]+) (\d+)", header)}
    assert found == {"IN": render.EXTENSION_MAX_IN, "OUT": render.EXTENSION_MAX_OUT,
                     "ARG": render.EXTENSION_MAX_ARG, "RES": render.EXTENSION_MAX_ARG,
                     "WORK": render.EXTENSION_MAX_WORK}


def test_cached_load_imports_no_generator_machinery(models):
    """A cached generator.load pays neither for SymPy, CasADi nor Jinja."""
    folder = models("planar2").folder
    code = (f"import sys; sys.path.insert(0, {str(ROOT)!r}); import generator; "
            f"m = generator.load('planar2', out={str(folder.parent)!r}); m.M([0.1, 0.2]); "
            "print(sorted(k for k in ('sympy', 'casadi', 'jinja2') if k in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]", proc.stdout


def test_cached_load_imports_none_of_the_builds_standard_library(models):
    """Nor for the standard-library modules only a build uses (bench/load.py: about 10 ms of a
    fresh process's start): subprocess, shutil (bz2, lzma), logging (unless the program imported
    it), difflib (an unknown name's suggestions)."""
    folder = models("planar2").folder
    code = (f"import sys; sys.path.insert(0, {str(ROOT)!r}); import numpy, generator; "
            f"m = generator.load('planar2', out={str(folder.parent)!r}); m.M([0.1, 0.2]); "
            "print(sorted(k for k in ('subprocess', 'shutil', 'logging', 'difflib', 'tempfile') "
            "if k in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]", proc.stdout


@pytest.mark.parametrize("call_path", ["extension", "ctypes"])
def test_batch_writes_into_preallocated_outputs(models, call_path: str):
    model = Model(models("planar2").folder, call_path=call_path)
    rng = np.random.default_rng(11)
    Q, QD = rng.uniform(-1, 1, (50, 2)), rng.uniform(-1, 1, (50, 2))
    C = np.empty((50, 2, 2))
    assert model.C.batch(Q, QD, out=C) is C
    np.testing.assert_array_equal(C, model.C.batch(Q, QD))
    outs = tuple(np.empty((50,) + (shape[0],) if vec else (50,) + tuple(shape))
                 for (_, shape), vec in zip(model.manifest.functions["all"].outputs,
                                            model.manifest.functions["all"].vector))
    res = model.all.batch(Q, QD, out=outs)
    assert all(a is b for a, b in zip(res, outs))
    np.testing.assert_allclose(res.M, model.M.batch(Q), rtol=1e-12, atol=1e-12)
    with pytest.raises((ValueError, TypeError)):
        model.C.batch(Q, QD, out=np.empty((49, 2, 2)))
    if call_path == "extension":
        with pytest.raises(ValueError, match="shares memory"):
            model.G.batch(Q, out=Q)

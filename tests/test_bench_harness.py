"""bench/harness.c, the native timing harness: it runs the core and a group's library by their
symbol prefix, and --fixed holds a named input (checked by its size). No timing is asserted
(speed lives in bench/)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from generator.toolchain import compiler

HARNESS = Path(__file__).resolve().parent.parent / "bench" / "harness.c"


@pytest.fixture(scope="module")
def harness(tmp_path_factory) -> Path:
    exe = tmp_path_factory.mktemp("harness") / "harness"
    subprocess.run([compiler(), "-O2", str(HARNESS), "-o", str(exe), "-ldl"], check=True)
    return exe


def _run(exe: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=60)


def _times(out: str) -> dict[str, tuple[float, float]]:
    return {w[0]: (float(w[1]), float(w[2])) for w in (line.split() for line in out.splitlines())}


def test_core_library(harness, planar2):
    got = _run(harness, planar2.folder / "libplanar2.so", "planar2", 5, "M", "forward_dynamics")
    assert got.returncode == 0, got.stderr
    times = _times(got.stdout)
    assert list(times) == ["M", "forward_dynamics"]
    assert all(0 < low <= med for med, low in times.values())


def test_group_library_with_fixed_parameters(harness, planar2, tmp_path):
    group = planar2.group("parameters")
    lib, prefix = group.folder / f"lib{group.manifest.robot}.so", group.manifest.robot
    pi = np.concatenate([planar2.parameters, planar2.joint_parameters])
    good, short = tmp_path / "pi.txt", tmp_path / "short.txt"
    good.write_text(" ".join(f"{x:.17g}" for x in pi))
    short.write_text(" ".join(f"{x:.17g}" for x in pi[:-1]))
    got = _run(harness, "--fixed", "pi", good, lib, prefix, 5, "regressor", "forward_dynamics_pi")
    assert got.returncode == 0, got.stderr
    assert list(_times(got.stdout)) == ["regressor", "forward_dynamics_pi"]
    # the input is found by its name: a file of the wrong size is refused, naming it
    got = _run(harness, "--fixed", "pi", short, lib, prefix, 5, "forward_dynamics_pi")
    assert got.returncode == 2
    assert f"input pi of forward_dynamics_pi has {pi.size} values, its file {pi.size - 1}" in got.stderr
    # a function without that input ignores it
    got = _run(harness, "--fixed", "pi", short, lib, prefix, 5, "regressor")
    assert got.returncode == 0, got.stderr


def test_bad_arguments(harness, planar2, tmp_path):
    lib = planar2.folder / "libplanar2.so"
    got = _run(harness, "--fixed", "pi", tmp_path / "missing.txt", lib, "planar2", 5, "M")
    assert got.returncode == 2 and "cannot open" in got.stderr and "input pi" in got.stderr
    bad = tmp_path / "bad.txt"
    bad.write_text("1.0 2.0 x")
    got = _run(harness, "--fixed", "pi", bad, lib, "planar2", 5, "M")
    assert got.returncode == 2 and "not a number after 2 values" in got.stderr
    got = _run(harness, lib, "planar2", 0, "M")
    assert got.returncode == 2 and "REPEATS" in got.stderr
    got = _run(harness, lib, "planar2", 5, "nonexistent")
    assert got.returncode == 2 and "planar2_nonexistent not found" in got.stderr


def test_against_times_two_libraries_together(harness, planar2, models):
    """--against: the second library's functions are timed in the same process, their lines
    labelled; each library's own symbols are used (a missing one is named)."""
    other_model = models("puma560")
    ours = planar2.folder / "libplanar2.so"
    other = other_model.folder / "libpuma560.so"
    got = _run(harness, "--against", other, "puma560", ours, "planar2", 5, "M", "G")
    assert got.returncode == 0, got.stderr
    times = _times(got.stdout)
    assert list(times) == ["M", "against:M", "G", "against:G"]
    assert all(0 < low <= med for med, low in times.values())
    got = _run(harness, "--against", other, "nosuchprefix", ours, "planar2", 5, "M")
    assert got.returncode == 2 and "nosuchprefix_M not found" in got.stderr


def test_columns_truncation_keeps_the_first_columns(planar2, tmp_path):
    """bench/columns.py's rewrite of C: the kept columns computed as by the full function, the
    stores of the others gone (their entries left as the caller had them)."""
    import ctypes
    import sys
    sys.path.insert(0, str(HARNESS.parent))
    import columns
    lib = columns.build(planar2, "C", planar2.n, tmp_path)       # the first column only
    text = (tmp_path / "planar2_C.c").read_text()
    assert "res[0][0]=" in text and "res[0][1]=" in text and "res[0][2]=" not in text
    f = getattr(ctypes.CDLL(str(lib)), "planar2_C")
    q, qd = np.array([0.3, -0.7]), np.array([1.1, 0.4])
    out = np.full(4, 123.0)
    args = (ctypes.POINTER(ctypes.c_double) * 2)(*(np.ctypeslib.as_ctypes(x) for x in (q, qd)))
    res = (ctypes.POINTER(ctypes.c_double) * 1)(np.ctypeslib.as_ctypes(out))
    assert f(args, res, None, None, 0) == 0
    full = planar2.C(q, qd)
    np.testing.assert_allclose(out[:2], full[:, 0], rtol=0, atol=1e-14)
    assert list(out[2:]) == [123.0, 123.0]

"""The fast call path (generated CPython extension) and the batch path return what the plain paths
return: the generated NumPy module, the serialized CasADi Function and the ctypes fallback.

No timing here: bench/run.py measures speed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import generator
from generator.model import Model

ROBOTS = ["panda", "ur5"]
ROOT = Path(__file__).resolve().parent.parent
RTOL, ATOL = 1e-12, 1e-12


def random_inputs(model, f, rng: np.random.Generator, count: int | None = None) -> list[np.ndarray]:
    shape = lambda size: (size,) if count is None else (count, size)  # noqa: E731
    return [rng.uniform(-2.0, 2.0, shape(size)) for _, size in f.inputs]


def as_tuple(x):
    return x if isinstance(x, tuple) else (x,)


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request, models):
    model = models(request.param)
    assert model.call_path == "extension", "the build should have its Python extension"
    return model


@pytest.fixture(scope="module")
def ctypes_robot(robot):
    return Model(robot.folder, call_path="ctypes")


def test_manifest_names_the_extension(robot):
    info = robot.manifest.python_extension
    assert info["module"] == f"_{robot.name}_{info['tag']}"
    assert robot.extension.BUILD_TAG == info["tag"] and robot.extension.ROBOT == robot.name
    assert Path(robot.extension.__file__).name == info["file"]
    assert robot.extension.BATCH_THREADS >= 1
    assert set(robot.functions) == set(robot.manifest.functions)


def test_same_numbers_as_numpy_module_and_casadi(robot):
    rng = np.random.default_rng(1)
    for name, f in robot.functions.items():
        ref_np = getattr(robot.numpy, name)
        ref_ca = robot.casadi(name)
        for _ in range(5):
            args = random_inputs(robot, f, rng)
            got = as_tuple(f(*args))
            want_np = as_tuple(ref_np(*args))
            want_ca = as_tuple(ref_ca(*args))
            assert len(got) == len(want_np) == len(want_ca) == len(f.outputs)
            for g, a, c, (out, shape) in zip(got, want_np, want_ca, f.outputs):
                expected_shape = (shape[0],) if shape[1] == 1 else tuple(shape)
                assert g.shape == expected_shape, (name, out)
                assert g.dtype == np.float64 and g.flags.c_contiguous
                np.testing.assert_allclose(g, a, rtol=RTOL, atol=ATOL, err_msg=f"{name}.{out}")
                np.testing.assert_allclose(g, np.array(c).reshape(expected_shape, order="C"),
                                           rtol=RTOL, atol=ATOL, err_msg=f"{name}.{out}")


def test_same_numbers_as_ctypes_fallback(robot, ctypes_robot):
    assert ctypes_robot.call_path == "ctypes"
    rng = np.random.default_rng(2)
    for name, f in robot.functions.items():
        args = random_inputs(robot, f, rng)
        for g, c in zip(as_tuple(f(*args)), as_tuple(ctypes_robot.functions[name](*args))):
            np.testing.assert_array_equal(g, c)  # the same compiled C: bit for bit
        batch = random_inputs(robot, f, rng, count=7)
        for g, c in zip(as_tuple(f.batch(*batch)), as_tuple(ctypes_robot.functions[name].batch(*batch))):
            np.testing.assert_array_equal(g, c)


@pytest.mark.parametrize("count", [0, 1, 5, 2500])
def test_batch_equals_single_calls(robot, count):
    rng = np.random.default_rng(3)
    for name, f in robot.functions.items():
        args = random_inputs(robot, f, rng, count=count)
        outs = as_tuple(f.batch(*args))
        for k, (out, shape) in enumerate(f.outputs):
            expected = (count, shape[0]) if shape[1] == 1 else (count, *shape)
            assert outs[k].shape == expected and outs[k].flags.c_contiguous, (name, out)
        for s in range(0, count, max(1, count // 7)):
            single = as_tuple(f(*(a[s] for a in args)))
            for b, g in zip(outs, single):
                np.testing.assert_array_equal(b[s], g)


def test_batch_matches_numpy_module_vectorised(robot):
    rng = np.random.default_rng(4)
    q, qd = rng.uniform(-2, 2, (50, robot.n)), rng.uniform(-2, 2, (50, robot.n))
    np.testing.assert_allclose(robot.C.batch(q, qd), np.moveaxis(robot.numpy.C(q.T, qd.T), -1, 0),
                               rtol=RTOL, atol=ATOL)
    M, C, G, J, Jdot, T = robot.all.batch(q, qd)
    np.testing.assert_allclose(J, np.moveaxis(robot.numpy.J(q.T), -1, 0), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(T, np.moveaxis(robot.numpy.fk(q.T), -1, 0), rtol=RTOL, atol=ATOL)


def test_any_array_like_input_gives_the_same_numbers(robot):
    rng = np.random.default_rng(5)
    n = robot.n
    q, qd = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
    want = robot.C(q, qd)
    wide = np.empty(2 * n)
    wide[::2] = q                                   # a strided (non-contiguous) view
    variants = [q.tolist(), tuple(q), wide[::2], q.astype(">f8"), np.asfortranarray(q),
                q.reshape(1, n)[0]]
    for v in variants:
        np.testing.assert_array_equal(robot.C(v, qd), want)
    q32 = q.astype(np.float32)
    np.testing.assert_array_equal(robot.C(q32, qd), robot.C(q32.astype(np.float64), qd))
    np.testing.assert_array_equal(robot.C(q=q, qd=qd), want)
    np.testing.assert_array_equal(robot.C(q, qd=qd), want)
    np.testing.assert_array_equal(robot.M(np.zeros(n, dtype=int)), robot.M(np.zeros(n)))
    Q, QD = rng.uniform(-2, 2, (4, n)), rng.uniform(-2, 2, (4, n))
    np.testing.assert_array_equal(robot.C.batch(np.asfortranarray(Q), QD.tolist()), robot.C.batch(Q, QD))
    np.testing.assert_array_equal(robot.C.batch(q=Q, qd=QD), robot.C.batch(Q, QD))


def test_wrong_shapes_raise_value_error_naming_the_argument(robot):
    n = robot.n
    good = np.zeros(n)
    for bad in (np.zeros(n + 1), np.zeros(n - 1), np.zeros((n, 1)), np.zeros((1, n)), 0.5, [],
                np.zeros((2, n))):
        with pytest.raises(ValueError, match=rf"M: q must have shape \({n},\), got"):
            robot.M(bad)
        with pytest.raises(ValueError, match=rf"C: qd must have shape \({n},\), got"):
            robot.C(good, bad)
    with pytest.raises(ValueError):
        robot.M(["a"] * n)
    for bad in (np.zeros(n), np.zeros((3, n + 1)), np.zeros((3, n, 1))):
        with pytest.raises(ValueError, match=rf"M.batch: q must have shape \(N, {n}\)"):
            robot.M.batch(bad)
    with pytest.raises(ValueError, match=rf"C.batch: qd must have shape \(N, {n}\) with the same N"):
        robot.C.batch(np.zeros((3, n)), np.zeros((4, n)))


def test_wrong_arguments_raise_type_error(robot):
    q = np.zeros(robot.n)
    with pytest.raises(TypeError, match=r"C\(\) takes 2 arguments \(q, qd\), got 1"):
        robot.C(q)
    with pytest.raises(TypeError, match="takes 1 argument"):
        robot.M(q, q)
    with pytest.raises(TypeError, match="unexpected keyword argument 'x'"):
        robot.M(x=q)
    with pytest.raises(TypeError, match="multiple values for argument 'q'"):
        robot.M(q, q=q)
    with pytest.raises(TypeError):
        robot.C.batch(np.zeros((2, robot.n)))


def test_outputs_never_alias(robot):
    rng = np.random.default_rng(6)
    q, qd = rng.uniform(-2, 2, robot.n), rng.uniform(-2, 2, robot.n)
    for name, f in robot.functions.items():
        args = random_inputs(robot, f, rng)
        first, second = as_tuple(f(*args)), as_tuple(f(*args))
        keep = [a.copy() for a in first]
        for a, b in zip(first, second):
            assert not np.shares_memory(a, b)
            assert all(not np.shares_memory(a, x) for x in args)
            b[...] = np.nan                         # writing into one result changes no other
        for a, k in zip(first, keep):
            np.testing.assert_array_equal(a, k)
        third = as_tuple(f(*args))
        for a, k in zip(third, keep):
            np.testing.assert_array_equal(a, k)
    outs = robot.all.batch(rng.uniform(-2, 2, (3, robot.n)), rng.uniform(-2, 2, (3, robot.n)))
    for i, a in enumerate(outs):
        for b in outs[i + 1:]:
            assert not np.shares_memory(a, b)
    again = robot.all.batch(np.zeros((3, robot.n)), np.zeros((3, robot.n)))
    assert not any(np.shares_memory(a, b) for a in outs for b in again)
    M = robot.M(q)
    M[0, 0] = 1e9
    assert robot.M(q)[0, 0] != 1e9
    assert robot.C(q, qd) is not robot.C(q, qd)


def test_inputs_are_not_modified(robot):
    rng = np.random.default_rng(7)
    q, qd = rng.uniform(-2, 2, robot.n), rng.uniform(-2, 2, robot.n)
    q0, qd0 = q.copy(), qd.copy()
    robot.all(q, qd)
    robot.all.batch(q[None], qd[None])
    np.testing.assert_array_equal(q, q0)
    np.testing.assert_array_equal(qd, qd0)


def test_calls_from_several_threads(robot):
    rng = np.random.default_rng(8)
    states = [rng.uniform(-2, 2, (2, robot.n)) for _ in range(40)]
    want = [robot.C(q, qd) for q, qd in states]
    Q = np.array([s[0] for s in states] * 50)
    QD = np.array([s[1] for s in states] * 50)
    errors: list[str] = []

    def work() -> None:
        for _ in range(20):
            for (q, qd), w in zip(states, want):
                if not np.array_equal(robot.C(q, qd), w):
                    errors.append("single")
        if not np.array_equal(robot.C.batch(Q, QD), np.array(want * 50)):
            errors.append("batch")

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors


def test_function_objects_describe_themselves(robot):
    f = robot.C
    assert f.name == "C" and f.inputs == [("q", robot.n), ("qd", robot.n)]
    assert f.outputs == [("C", (robot.n, robot.n))]
    assert "Coriolis" in f.doc and f.__doc__ == f.doc and "C" in repr(f)
    assert [nm for nm, _ in robot.all.outputs] == ["M", "C", "G", "J", "Jdot", "T"]


def test_ctypes_fallback_validates_like_the_extension(ctypes_robot):
    n = ctypes_robot.n
    with pytest.raises(ValueError, match=rf"M: q must have shape \({n},\)"):
        ctypes_robot.M(np.zeros(n + 1))
    with pytest.raises(ValueError, match=rf"M.batch: q must have shape \(N, {n}\)"):
        ctypes_robot.M.batch(np.zeros(n))
    with pytest.raises(TypeError, match=r"takes 2 arguments \(q, qd\)"):
        ctypes_robot.C(np.zeros(n))
    a, b = ctypes_robot.M(np.zeros(n)), ctypes_robot.M(np.zeros(n))
    assert not np.shares_memory(a, b)


def test_unknown_call_path_is_refused(robot):
    with pytest.raises(ValueError, match="call_path"):
        Model(robot.folder, call_path="fast")


def test_rebuilt_model_in_the_same_process_is_the_new_one(tmp_path):
    """Each build's extension has its own name, so a rebuild is never the stale module."""
    path = tmp_path / "arm2.yaml"
    source = (ROOT / "robots" / "planar2.yaml").read_text().replace("name: planar2", "name: arm2")
    path.write_text(source)
    out = tmp_path / "gen"
    q = np.array([0.3, -0.4])
    before = generator.load(path, out=out, verbose=False)
    M_before = before.M(q)
    path.write_text(source.replace("mass: 1.0", "mass: 2.0"))
    after = generator.load(path, out=out, verbose=False)
    assert after.call_path == "extension"
    assert after.manifest.python_extension["tag"] != before.manifest.python_extension["tag"]
    np.testing.assert_allclose(after.M(q), after.numpy.M(q), rtol=RTOL, atol=ATOL)
    assert not np.allclose(after.M(q), M_before)
    np.testing.assert_array_equal(before.M(q), M_before)   # the old model keeps working


def test_build_without_python_headers_falls_back_to_ctypes(tmp_path, monkeypatch):
    import generator.toolchain as toolchain

    path = tmp_path / "arm3.yaml"
    path.write_text((ROOT / "robots" / "planar2.yaml").read_text().replace("name: planar2", "name: arm3"))
    monkeypatch.setattr(toolchain, "python_headers", lambda: ([], "Python.h not found (test)"))
    model = generator.load(path, out=tmp_path / "gen", verbose=False)
    assert model.manifest.python_extension is None and model.call_path == "ctypes"
    assert model.extension is None
    with pytest.raises(generator.BuildError, match="no Python extension"):
        Model(model.folder, call_path="extension")
    rng = np.random.default_rng(9)
    q, qd = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
    np.testing.assert_allclose(model.C(q, qd), model.numpy.C(q, qd), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(model.C.batch(q[None], qd[None])[0], model.numpy.C(q, qd),
                               rtol=RTOL, atol=ATOL)


def test_native_build_from_another_cpu_is_refused(models, tmp_path):
    source = models("planar2").folder
    copy = tmp_path / "planar2"
    shutil.copytree(source, copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["toolchain"]["cflags"] = "-O2 -march=native"
    manifest["tools"]["cpu"] = "0" * 16
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(generator.BuildError, match="another processor"):
        Model(copy)


def test_threaded_batch_equals_single_calls(robot):
    """ROBOTGEN_BATCH_THREADS (read at import) splits large batches; same numbers, bit for bit."""
    code = (
        "import sys, numpy as np\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "from generator.model import Model\n"
        f"m = Model({str(robot.folder)!r})\n"
        "assert m.extension.BATCH_THREADS == 3, m.extension.BATCH_THREADS\n"
        "rng = np.random.default_rng(10)\n"
        "Q, QD = rng.uniform(-2, 2, (3001, m.n)), rng.uniform(-2, 2, (3001, m.n))\n"
        "outs = m.all.batch(Q, QD)\n"
        "for s in (0, 1000, 1001, 2000, 2001, 3000):\n"
        "    for b, g in zip(outs, m.all(Q[s], QD[s])):\n"
        "        assert np.array_equal(b[s], g), s\n"
        "C = m.C.batch(Q, QD)\n"
        "assert all(np.array_equal(C[s], m.C(Q[s], QD[s])) for s in range(0, 3001, 97))\n"
        "print('ok')\n")
    env = {**os.environ, "ROBOTGEN_BATCH_THREADS": "3"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr

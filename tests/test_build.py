"""Emission and the build folder: artifacts, manifest, reuse, rebuild, atomicity, CLI."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cli
import generator
from generator.errors import BuildError

ROOT = Path(__file__).resolve().parent.parent
PLANAR = ROOT / "robots" / "planar2.yaml"


@pytest.fixture()
def planar_copy(tmp_path: Path) -> Path:
    path = tmp_path / "arm2.yaml"
    path.write_text(PLANAR.read_text().replace("name: planar2", "name: arm2"))
    return path


def test_artifacts_and_manifest(planar_copy: Path, tmp_path: Path):
    out = tmp_path / "gen"
    result = generator.generate(planar_copy, out=out, verbose=False)
    folder = out / "arm2"
    assert result.folder == folder and not result.reused
    for name in ("arm2_M.c", "arm2_C.c", "arm2_all.c", "arm2.h", "arm2_wrap.c", "libarm2.so",
                 "arm2_numpy.py", "manifest.json",
                 "casadi/M.casadi", "casadi/C.casadi", "casadi/all.casadi"):
        assert (folder / name).is_file(), name
    for name in ("arm2_M.c", "arm2.h", "arm2_wrap.c", "arm2_numpy.py"):
        head = (folder / name).read_text()[:400]
        assert "Do not edit" in head and "arm2.yaml" in head, name
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["description_hash"] == generator.read(planar_copy).content_hash()
    assert set(manifest["tools"]) >= {"sympy", "casadi", "numpy", "jinja2", "cc"}
    assert manifest["functions"]["M"]["operations"] > 0
    assert not [p for p in out.iterdir() if p.name.startswith((".tmp-", ".old-"))]


def test_reuse_and_rebuild(planar_copy: Path, tmp_path: Path):
    out = tmp_path / "gen"
    first = generator.generate(planar_copy, out=out, verbose=False)
    again = generator.generate(planar_copy, out=out, verbose=False)
    assert again.reused and again.manifest.description_hash == first.manifest.description_hash
    model = generator.load(planar_copy, out=out, verbose=False)
    M_before = model.M(np.array([0.3, 0.4]))
    # A changed description (heavier link 2) is stale: rebuilt, and the new model differs.
    planar_copy.write_text(planar_copy.read_text().replace("mass: 1.0", "mass: 2.0"))
    rebuilt = generator.generate(planar_copy, out=out, verbose=False)
    assert not rebuilt.reused
    assert rebuilt.manifest.description_hash != first.manifest.description_hash
    M_after = generator.load(planar_copy, out=out, verbose=False).M(np.array([0.3, 0.4]))
    assert not np.allclose(M_before, M_after)


def test_failed_build_leaves_nothing_half_written(planar_copy: Path, tmp_path: Path, monkeypatch):
    out = tmp_path / "gen"
    good = generator.generate(planar_copy, out=out, verbose=False)
    manifest_before = (good.folder / "manifest.json").read_text()
    planar_copy.write_text(planar_copy.read_text().replace("mass: 1.0", "mass: 3.0"))
    monkeypatch.setenv("CC", "false")          # a "compiler" that always fails
    with pytest.raises(BuildError):
        generator.generate(planar_copy, out=out, verbose=False)
    # The previous, complete build is untouched and no temporary folder is left behind.
    assert (good.folder / "manifest.json").read_text() == manifest_before
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".lock")) == ["arm2"]


def test_missing_compiler_is_a_clear_error(planar_copy: Path, tmp_path: Path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    with pytest.raises(BuildError, match="not found"):
        generator.generate(planar_copy, out=tmp_path / "gen", verbose=False)


def test_numpy_module_imports_without_casadi(models):
    model = models("panda")
    path = model.folder / "panda_numpy.py"
    code = (
        "import sys, importlib.util\n"
        "sys.modules['casadi'] = None\n"            # any import of casadi now fails
        f"spec = importlib.util.spec_from_file_location('m', {str(path)!r})\n"
        "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)\n"
        "import numpy as np\n"
        "print(repr(m.M(np.full(7, 0.3)).tolist()))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    values = np.array(eval(proc.stdout))  # our own printed list of floats
    np.testing.assert_allclose(values, model.M(np.full(7, 0.3)), rtol=0, atol=1e-14)


def test_numpy_module_is_vectorised(models):
    model = models("sawyer")
    rng = np.random.default_rng(3)
    Q, QD = rng.uniform(-2, 2, (7, 5)), rng.uniform(-1, 1, (7, 5))
    Cb = model.numpy.C(Q, QD)
    assert Cb.shape == (7, 7, 5)
    for k in range(5):
        np.testing.assert_allclose(Cb[..., k], model.C(Q[:, k], QD[:, k]), rtol=0, atol=1e-12)


def test_model_call_validation(models):
    model = models("planar2")
    with pytest.raises(ValueError, match=r"q must have shape \(2,\)"):
        model.M(np.zeros(3))
    with pytest.raises(ValueError):
        model.M(0.5)
    with pytest.raises(TypeError):
        model.C(np.zeros(2))
    a, b = model.M(np.zeros(2)), model.M(np.ones(2))
    assert not np.shares_memory(a, b) and not np.allclose(a, b)


def test_casadi_function_is_differentiable(models):
    ca = pytest.importorskip("casadi")
    model = models("planar2")
    f = model.casadi("G")
    q = ca.SX.sym("q", 2)
    dG = ca.Function("dG", [q], [ca.jacobian(f(q), q)])
    x = np.array([0.2, -0.7])
    num = np.column_stack([(model.G(x + h) - model.G(x - h)) / 2e-6 for h in np.eye(2) * 1e-6])
    np.testing.assert_allclose(np.array(dG(x)), num, atol=1e-7)


def test_cli_generate_check_list(tmp_path: Path, planar_copy: Path, capsys):
    out = tmp_path / "gen"
    assert cli.main(["generate", str(planar_copy), "--out", str(out)]) == 0
    assert "arm2: 2 joints" in capsys.readouterr().out
    assert cli.main(["check", str(planar_copy), "--out", str(out), "--samples", "5"]) == 0
    text = capsys.readouterr().out
    assert "14 passed, 0 failed" in text and "Christoffel" in text
    assert cli.main(["list"]) == 0
    listing = capsys.readouterr().out
    assert "panda" in listing and "sawyer" in listing and "INVALID" not in listing


def test_cli_as_a_script():
    proc = subprocess.run([sys.executable, str(ROOT / "cli.py"), "list"], capture_output=True, text=True,
                          cwd=ROOT, check=True)
    assert "baxter_left" in proc.stdout


def test_emptied_build_is_rebuilt(planar_copy: Path, tmp_path: Path):
    out = tmp_path / "gen"
    generator.generate(planar_copy, out=out, verbose=False)
    for lib in (out / "arm2").glob("*.so"):
        lib.unlink()
    again = generator.generate(planar_copy, out=out, verbose=False)
    assert not again.reused and any((out / "arm2").glob("*.so"))


def test_base_tip_override_gets_its_own_folder(tmp_path: Path):
    urdf = ROOT / "robots" / "panda" / "panda.urdf"
    out = tmp_path / "gen"
    a = generator.generate(urdf, base="panda_link0", tip="panda_link8", out=out, verbose=False)
    b = generator.generate(urdf, base="panda_link0", tip="panda_link5", out=out, verbose=False)
    assert a.folder != b.folder and a.folder.name == "panda__panda_link0__panda_link8"
    assert generator.generate(urdf, base="panda_link0", tip="panda_link8", out=out, verbose=False).reused


def test_latex_of_a_model_for_notebooks(models):
    from generator.latex import quantity_latex
    text = quantity_latex(models("planar2"), "G", symbolic=True)
    assert text.startswith("\\begin{aligned}") and "G_{1}" in text and "m_{2}" in text
    with pytest.raises(generator.GeneratorError, match="M"):
        quantity_latex(models("planar2"), "no_such_quantity")


def test_cached_load_parses_nothing_and_notices_a_changed_urdf(tmp_path: Path, monkeypatch):
    """generator.load of an up-to-date build compares the description files' hashes instead of
    parsing them; editing the URDF a YAML wrapper names makes it take the full path again."""
    import generator.robots as robots
    folder = tmp_path / "desc"
    (folder / "urdf").mkdir(parents=True)
    shutil.copy(ROOT / "tests" / "data" / "formats" / "xarm.urdf", folder / "urdf" / "xarm.urdf")
    wrapper = folder / "arm.yaml"
    wrapper.write_text("name: arm\nurdf: urdf/xarm.urdf\n")
    out = tmp_path / "gen"
    first = generator.load(wrapper, out=out)
    calls = []
    real = robots.load_yaml
    monkeypatch.setattr(robots, "load_yaml", lambda path: calls.append(path) or real(path))
    again = generator.load(wrapper, out=out)
    assert calls == [] and again.folder == first.folder
    urdf = folder / "urdf" / "xarm.urdf"
    body = urdf.read_text()
    assert '<mass value="1.0"/>' in body
    urdf.write_text(body.replace('<mass value="1.0"/>', '<mass value="1.7"/>', 1))
    changed = generator.load(wrapper, out=out)
    assert calls, "a changed URDF must be read again"
    q = np.full(first.n, 0.3)
    assert not np.allclose(changed.M(q), first.M(q))


@pytest.mark.parametrize("enabled", [True, False])
def test_a_build_leaves_the_garbage_collector_as_it_found_it(tmp_path: Path, enabled: bool,
                                                              monkeypatch):
    """The collector is off while a build runs (build._collector_paused), and after the build,
    a failed one too, it is on again only if it was on before."""
    import gc
    from generator import build, derive
    seen = []
    real = derive.dynamics

    def watched(*args, **kwargs):
        seen.append(gc.isenabled())
        return real(*args, **kwargs)

    monkeypatch.setattr(derive, "dynamics", watched)
    monkeypatch.setenv("ROBOTGEN_FORK", "0")
    was = gc.isenabled()
    try:
        gc.enable() if enabled else gc.disable()
        generator.generate("planar2", out=tmp_path / "ok", force=True)
        assert seen and not any(seen)
        assert gc.isenabled() is enabled
        with pytest.raises(RuntimeError, match="on purpose"):
            with build._collector_paused():
                assert not gc.isenabled()
                raise RuntimeError("on purpose")
        assert gc.isenabled() is enabled
    finally:
        gc.enable() if was else gc.disable()

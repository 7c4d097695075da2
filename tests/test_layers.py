"""The import rule of the pipeline: description < derivation < emission < build < runtime, with
the check, LaTeX and identification stages above. A module may import modules of its own layer
or below (at module level or inside a function), never above; every module of the packages has a
layer, so a new module must be placed here. Heavy libraries stay out of the light layers' module
level, so that a cached load imports none of them."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

LAYERS: dict[str, int] = {}
for layer, modules in enumerate([
    # 0 description: reading and validating robot files; shared light helpers
    ["errors", "escape", "locate", "transforms", "description", "dh", "urdf", "robots", "validate",
     "machine", "joint_law", "functions", "arith", "xacro_input", "mjcf", "urdf_writer",
     "parameters", "argtypes", "arguments", "frames"],
    # 1 derivation (SymPy)
    ["program", "recursions", "derive", "scaled"],
    # 2 emission (CasADi, templates, compiler)
    ["latency", "casadi_functions", "regressor", "base_parameters", "groups", "task_space", "render", "toolchain",
     "emit", "c_api",
     "_reaper", "manifest", "forked"],
    # 3 build: the pipeline in one call
    ["build"],
    # 4 runtime: the loaded model and the package's entry points
    ["model", "__init__", "__main__"],
    # 5 stages above the runtime: check, LaTeX, identification, export
    ["finite_diff", "reference", "check", "latex", "identify", "identify_data", "consistent",
     "identify_report", "identify_experiment", "export"],
]):
    for module in modules:
        LAYERS[module] = layer

# Modules whose module-level imports must not pull in the generator's heavy machinery.
LIGHT = {"errors", "escape", "locate", "transforms", "description", "dh", "urdf", "robots", "validate",
         "machine", "joint_law", "functions", "arith", "manifest", "build", "model",
         "__init__", "toolchain", "forked", "argtypes", "arguments", "frames"}
HEAVY = {"sympy", "casadi", "jinja2", "mujoco", "xacro", "scipy", "matplotlib"}


def _modules() -> list[Path]:
    return sorted(p for p in (ROOT / "generator").rglob("*.py") if "__pycache__" not in p.parts)


def _layer_name(path: Path) -> str:
    rel = path.relative_to(ROOT / "generator")
    return rel.parts[0].removesuffix(".py")


def _imports(path: Path) -> list[tuple[str, bool]]:
    """(imported generator module or top-level package, at module level?) of a file."""
    tree = ast.parse(path.read_text())
    top_level = {id(node) for node in tree.body}
    package = path.relative_to(ROOT).with_suffix("").parts[:-1]
    out = []
    for node in ast.walk(tree):
        level_top = id(node) in top_level
        if isinstance(node, ast.Import):
            out += [(alias.name, level_top) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(package[: len(package) - node.level + 1])
                target = ".".join(base + ([node.module] if node.module else []))
                if node.module is None:       # from .. import x: a module, or a name of the package
                    folder = ROOT.joinpath(*target.split("."))
                    for alias in node.names:
                        is_module = ((folder / f"{alias.name}.py").exists()
                                     or (folder / alias.name).is_dir())
                        out.append((f"{target}.{alias.name}" if is_module else
                                    f"{target}.__init__", level_top))
                else:
                    out.append((target, level_top))
            elif node.module:
                out.append((node.module, level_top))
    return out


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_go_down_the_layers(path: Path):
    name = _layer_name(path)
    assert name in LAYERS, f"{name}: place the new module in a layer of tests/test_layers.py"
    mine = LAYERS[name]
    for target, _ in _imports(path):
        parts = target.split(".")
        if parts[0] != "generator" or len(parts) < 2:
            continue
        other = parts[1]
        if other == name:
            continue
        assert other in LAYERS, f"{path.name} imports unknown generator module {target}"
        assert LAYERS[other] <= mine, (f"{path.relative_to(ROOT)} (layer {mine}) imports {target} "
                                       f"(layer {LAYERS[other]})")


@pytest.mark.parametrize("name", sorted(LIGHT))
def test_light_modules_import_nothing_heavy_at_module_level(name: str):
    path = ROOT / "generator" / f"{name}.py"
    if not path.exists():
        pytest.skip(f"{name}.py not in this tree")
    heavy = [t for t, top in _imports(path) if top and t.split(".")[0] in HEAVY]
    assert heavy == [], f"{name}.py imports {heavy} at module level"


def test_controllers_use_only_the_public_generator_api():
    public = {"generator", "generator.errors", "generator.joint_law", "generator.functions",
              "generator.model", "generator.identify_experiment",   # a documented experiment
              "generator.argtypes"}   # the command line's bounded numbers, shared with cli.py
    for path in sorted((ROOT / "controllers").rglob("*.py")):
        for target, _ in _imports(path):
            if target.startswith("generator"):
                assert target in public, f"{path.relative_to(ROOT)} imports {target}"

"""Export: a robot's build as a self-contained C/CMake project that needs no Python.

``export(robot, out)`` generates (or reuses) the build, then reads the finished build folder
(its manifest's function table and the generated C) and writes into ``out``::

    CMakeLists.txt                       static + shared library, example, install, package config
    cmake/<robot>_dynamicsConfig.cmake.in   find_package(<robot>_dynamics) with imported targets
    include/<robot>_dynamics.h           the documented C header (generator.c_api.render_header)
    include/<robot>_dynamics.hpp         C++ overloads on Eigen types (header-only)
    src/<robot>.c, <robot>.h             CasADi's generated code, copied from the build
    src/<robot>_wrap.c                   the plain entry points, copied from the build
    src/<robot>_dynamics.c               the wrapper compiled after the public header
    examples/example.c                   prints every function at a state from the command line
    README.md, SOURCE.txt, LICENSES/     how to build it; the description's source and licences
    export.json                          function table, description hash, tool versions

The folder is written next to ``out`` first and moved into place, so a failure leaves no
half-written export; an existing folder is replaced only if it is an earlier export.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import jinja2

from ..c_api import comment_text, render_header, size_macros
from ..errors import BuildError
from ..escape import markdown_text

TEMPLATES = Path(__file__).resolve().parent / "templates"
MARKER = ".robot-dyngen-export"
STATE_ROWS = {"q": 0, "qd": 1, "qdd": 2, "tau": 3}    # the example's command-line state
_ENV = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=False,
                          keep_trailing_newline=True, undefined=jinja2.StrictUndefined)


@dataclass(frozen=True)
class ExportResult:
    robot: str
    folder: Path
    files: tuple[str, ...]          # paths relative to folder


def export(robot: str | Path, out: str | Path, base: str | None = None, tip: str | None = None,
           build_out: str | Path | None = None, verbose: bool = False) -> ExportResult:
    """Generate (or reuse) the build of ``robot`` and write its C/CMake export into ``out``.

    robot: a name in robots/ or a description path; base, tip: URDF chain choice;
    build_out: the folder of builds (as ``out`` of generate); verbose: print build progress.
    """
    from ..arguments import folder, path_text
    from ..build import generate
    path_text(out, "export", "out")
    folder(build_out, "export", "build_out")
    result = generate(robot, base=base, tip=tip, out=build_out, verbose=verbose)
    return export_build(result.folder, out, description=Path(result.chain.source))


def export_build(build: Path, out: str | Path, description: Path | None = None) -> ExportResult:
    """Write the export of the finished build folder ``build`` into ``out``."""
    manifest = _manifest(build)
    files = render_export(manifest, build, description)
    target = Path(out)
    if target.exists() and not (target / MARKER).is_file() and any(target.iterdir()):
        raise BuildError(f"{target}: exists and is not an earlier export (no {MARKER}); "
                         "give an empty or new folder")
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-export-{target.name}-", dir=target.parent))
    try:
        for rel, content in files.items():
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(content)
        os.chmod(tmp, 0o755)
        if target.exists():
            shutil.rmtree(target)
        os.rename(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return ExportResult(manifest["robot"], target, tuple(sorted(files)))


def _manifest(build: Path) -> dict[str, Any]:
    """The build's manifest as plain data, after checking that the C files to copy are intact."""
    from .. import manifest as manifest_mod
    manifest = manifest_mod.load(build)
    for name in _c_files(manifest.robot, manifest.artifacts):
        manifest_mod.verify_artifact(build, manifest, name)
    return json.loads(manifest.to_json())


def _c_files(robot: str, artifacts: Mapping[str, str]) -> list[str]:
    """The build's C sources and headers an export needs (not the Python extension's)."""
    skip = {f"{robot}_pyext.c", "robotgen-pyext.c", "robotgen-table.h"}
    return sorted(a for a in artifacts if a.endswith((".c", ".h")) and a not in skip)


def render_export(manifest: Mapping[str, Any], build: Path,
                  description: Path | None = None) -> dict[str, bytes]:
    """Every file of the export as relative path -> content."""
    from .. import __version__
    robot, n, functions = manifest["robot"], int(manifest["n"]), manifest["functions"]
    banner = (f"Exported by robot-dyngen {__version__} from the build of {robot} "
              f"(description {Path(str(manifest.get('source', robot))).name}, hash "
              f"{str(manifest.get('description_hash', ''))[:16]}). Do not edit: re-export with "
              f"`robot-dyngen export {robot} --out DIR`.")
    ctx = {"robot": robot, "PREFIX": robot.upper(), "n": n, "banner": comment_text(banner),
           "version": __version__, "joint_names": [comment_text(j) for j in manifest["joint_names"]]}
    files: dict[str, bytes] = {MARKER: b"robot-dyngen export\n"}
    c_files = _c_files(robot, manifest["artifacts"])
    for name in c_files:
        files[f"src/{name}"] = (build / name).read_bytes()
    ctx["c_sources"] = [name for name in c_files
                        if name.endswith(".c") and name != f"{robot}_wrap.c"]
    from ..toolchain import LARGE_FUNCTION_OPERATIONS
    ctx["large_operations"] = LARGE_FUNCTION_OPERATIONS
    ctx["large_sources"] = [f"{robot}_{name}.c" for name, f in functions.items()
                            if int(f.get("operations", 0)) >= LARGE_FUNCTION_OPERATIONS
                            and f"{robot}_{name}.c" in ctx["c_sources"]]
    text = {
        f"include/{robot}_dynamics.h": render_header(
            robot, n, functions, manifest["joint_names"], manifest.get("info"), banner,
            guard=f"{robot.upper()}_DYNAMICS_H"),
        f"include/{robot}_dynamics.hpp": _ENV.get_template("dynamics.hpp.j2").render(
            functions=_cpp_functions(robot, n, functions), **ctx),
        f"src/{robot}_dynamics.c": _ENV.get_template("unity.c.j2").render(**ctx),
        "examples/example.c": _ENV.get_template("example.c.j2").render(
            functions=_example_functions(robot, n, functions), **ctx),
        "CMakeLists.txt": _ENV.get_template("CMakeLists.txt.j2").render(**ctx),
        f"cmake/{robot}_dynamicsConfig.cmake.in": _ENV.get_template("Config.cmake.in.j2").render(**ctx),
        "README.md": _ENV.get_template("README.md.j2").render(**{
            **ctx, "banner": markdown_text(banner),
            "joint_names": [markdown_text(j) for j in manifest["joint_names"]]}),
        "SOURCE.txt": _source_text(manifest, banner),
        "export.json": json.dumps(_export_json(manifest), indent=2, sort_keys=True) + "\n",
    }
    files.update({k: v.encode("ascii") for k, v in text.items()})
    files.update(_licences(description))
    return files


def _cpp_functions(robot: str, n: int, functions: Mapping[str, Any]) -> list[dict[str, Any]]:
    size_macros(robot, n, functions)      # validates every name
    P = robot.upper()
    out = []
    for name, f in functions.items():
        ins = [(nm, f"{P}_{nm.upper()}_SIZE") for nm, _ in f["inputs"]]
        outs = [(nm, f"{P}_{nm.upper()}_ROWS", f"{P}_{nm.upper()}_COLS") for nm, _ in f["outputs"]]
        in_params = ", ".join(f"const In<{m}>& {nm}" for nm, m in ins)
        out.append({
            "name": name, "doc": comment_text(f.get("doc", ""), 300),
            "in_params": in_params,
            "out_params": ", ".join(f"Mat<{r}, {c}>& {nm}_out" for nm, r, c in outs),
            "map_params": ", ".join(f"Eigen::Map<Mat<{r}, {c}>> {nm}_out" for nm, r, c in outs),
            "in_call": ", ".join(f"{nm}.data()" for nm, _ in ins),
            "call": ", ".join([f"{nm}.data()" for nm, _ in ins] + [f"{nm}_out.data()" for nm, _, _ in outs]),
            "single": f"Mat<{outs[0][1]}, {outs[0][2]}>" if len(outs) == 1 else None,
        })
    return out


def _example_functions(robot: str, n: int, functions: Mapping[str, Any]) -> list[dict[str, Any]]:
    size_macros(robot, n, functions)
    P = robot.upper()
    out = []
    for name, f in functions.items():
        args = []
        for nm, size in f["inputs"]:
            if nm not in STATE_ROWS or int(size) != n:
                raise BuildError(f"export of {robot}: the example knows inputs "
                                 f"{', '.join(STATE_ROWS)} of size n, not {nm!r} [{size}] of {name}")
            args.append(f"state[{STATE_ROWS[nm]}]")
        outs = [{"name": nm, "var": f"out_{nm}", "size_macro": f"{P}_{nm.upper()}_SIZE",
                 "rows_macro": f"{P}_{nm.upper()}_ROWS", "cols_macro": f"{P}_{nm.upper()}_COLS"}
                for nm, _ in f["outputs"]]
        out.append({"name": name, "outputs": outs,
                    "args": ", ".join(args + [o["var"] for o in outs])})
    return out


def _source_text(manifest: Mapping[str, Any], banner: str) -> str:
    lines = [comment_text(banner), "", f"robot: {manifest['robot']} ({manifest['n']} joints, "
             f"{comment_text(manifest.get('kind', ''))})",
             f"description: {comment_text(Path(str(manifest.get('source', ''))).name)}",
             f"description hash (sha256): {comment_text(manifest.get('description_hash', ''))}"]
    for key, value in dict(manifest.get("info") or {}).items():
        lines.append(f"{comment_text(key)}: {comment_text(value)}")
    if not manifest.get("info"):
        lines.append("source/licence: not stated in the description")
    lines.append("licence files of the description (if any): LICENSES/")
    return "\n".join(lines) + "\n"


def _export_json(manifest: Mapping[str, Any]) -> dict[str, Any]:
    keep = ("robot", "n", "joint_names", "kind", "base_link", "tip_link", "gravity", "functions",
            "description_hash", "tools", "info", "limits")
    data = {k: manifest[k] for k in keep if k in manifest}
    data["source"] = Path(str(manifest.get("source", ""))).name     # no machine paths
    return data


def _licences(description: Path | None) -> dict[str, bytes]:
    """LICENSE* and SOURCE* files next to the URDF of the description (a .urdf, or the URDF
    that a .yaml names); a DH table states its source and licence in its own fields (info)."""
    if description is None or not description.is_file():
        return {}
    from ..robots import urdf_file
    urdf = urdf_file(description)
    if urdf is None:
        return {}
    folder = urdf.parent
    paths = sorted(folder.glob("LICENSE*")) + sorted(folder.glob("SOURCE*"))
    return {f"LICENSES/{p.name}": p.read_bytes() for p in paths if p.is_file()}

"""The pipeline in one call: description -> derivation -> emitted, compiled build folder.

A build is reused when its manifest's key (description hash, generator source hash, tool
versions, format) equals the current one and every artifact still has the content hash the
manifest recorded; otherwise it is rebuilt. Builds of the same folder are serialized with a lock
file; each is written to a temporary folder first (see emit.py), and temporary folders that a
killed build left behind are removed by the next build of the same folder.

Deciding that a build is up to date imports no SymPy, CasADi or Jinja: those are imported only
when something is (re)built.
"""

from __future__ import annotations

import errno
import fcntl
import gc
import hashlib
import os
import re
import stat
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator

from . import locate, manifest as manifest_mod, toolchain
from .errors import BuildError, GeneratorError
from .manifest import FORMAT_VERSION, Manifest

if TYPE_CHECKING:                     # the description stage is imported when a build is read
    from .description import Chain

REPO_ROOT = Path(__file__).resolve().parent.parent


def generated_dir() -> Path:
    """The folder that holds builds; $ROBOTGEN_GENERATED_DIR moves it.

    In a source checkout (pyproject.toml next to generator/) it is the repository's generated/;
    an installed package never writes into site-packages but into the per-user cache,
    $XDG_CACHE_HOME/robot-dyngen (an absolute XDG_CACHE_HOME only, as the XDG spec says),
    else ~/.cache/robot-dyngen.
    """
    env = os.environ.get("ROBOTGEN_GENERATED_DIR")
    if env:
        return Path(env)
    if (REPO_ROOT / "pyproject.toml").is_file():
        return REPO_ROOT / "generated"
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    cache = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".cache"
    return cache / "robot-dyngen"


# Modules that do not shape the build folder's content; editing them rebuilds nothing.
_NOT_IN_BUILD = {"__init__.py", "__main__.py", "build.py", "check.py", "errors.py",
                 "finite_diff.py", "model.py", "reference.py", "_reaper.py", "machine.py",
                 "validate.py", "identify.py"}


def generator_hash() -> str:
    """Hash of the generator sources that shape a build: changing them rebuilds every robot."""
    h = hashlib.sha256()
    pkg = Path(__file__).resolve().parent
    sources = [p for p in pkg.glob("*.py") if p.name not in _NOT_IN_BUILD]
    templates = [p for p in (pkg / "templates").glob("*.j2") if not p.name.endswith(".tex.j2")]
    for path in sorted(sources + templates + list((pkg / "csrc").glob("*"))):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def build_key(chain: Chain, group: str = "core") -> dict[str, Any]:
    return {"format_version": FORMAT_VERSION, "description_hash": chain.content_hash(),
            "generator_hash": generator_hash(), "tools": toolchain.tool_versions(), "group": group}


@dataclass(frozen=True)
class BuildResult:
    chain: Chain
    folder: Path
    reused: bool
    manifest: Manifest


class Progress:
    """'[robot] stage ... (time)' lines: to stderr when enabled, always to the logger.

    The library is quiet by default (a controller script that calls generator.load prints
    nothing); the CLI enables it. The same lines go to logging.getLogger("robot_dyngen") at
    level INFO, for applications that route their logs.
    """

    def __init__(self, robot: str, enabled: bool = False) -> None:
        self.robot, self.enabled = robot, enabled

    def __call__(self, message: str) -> None:
        # Only where the program has imported logging: without it no handler can exist, so the
        # line would go nowhere, and a cached load need not pay logging's import (about 4 ms).
        logging = sys.modules.get("logging")
        if logging is not None:
            logging.getLogger("robot_dyngen").info("[%s] %s", self.robot, message)
        if self.enabled:
            print(f"[{self.robot}] {message}", file=sys.stderr, flush=True)


@contextmanager
def _lock(folder: Path, name: str) -> Iterator[None]:
    """An exclusive lock on folder/.lock-<name>, opened without following a symbolic link and
    without truncating (a planted link can neither redirect nor clobber anything)."""
    path = folder / f".lock-{name}"
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise BuildError(f"{path} is a symbolic link; a lock file must be a plain file "
                             "(remove the link)") from None
        raise BuildError(f"cannot open the lock file {path}: {exc.strerror}") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise BuildError(f"{path} is not a regular file; remove it")
        fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def remove_stale_folders(root: Path, name: str) -> list[Path]:
    """Remove the temporary folders a killed build of ``name`` left in ``root``.

    Called with the folder's lock held, so no live build of ``name`` owns any of them.
    """
    removed = []
    for pattern in (f".tmp-{name}-*", f".old-{name}-*"):
        for path in root.glob(pattern):
            if path.is_dir() and not path.is_symlink():
                import shutil
                shutil.rmtree(path, ignore_errors=True)
                removed.append(path)
    return removed


def is_up_to_date(folder: Path, manifest: Manifest | None, key: dict[str, Any]) -> bool:
    """Same key, and every recorded artifact is present with its recorded content hash."""
    if manifest is None or manifest.key() != key:
        return False
    if not manifest.artifacts or set(manifest.functions) != set(_function_names(manifest.group)):
        return False
    return all(manifest_mod.artifact_problem(folder, manifest, name) is None
               for name in manifest.artifacts)


def _function_names(group: str) -> list[str]:
    from .functions import group as functions_of
    return [f.name for f in functions_of(group)]


def folder_name(chain: Chain, base: str | None, tip: str | None) -> str:
    """generated/<robot>, or generated/<robot>__<base>__<tip> when --base/--tip chose the chain."""
    if base is None and tip is None:
        return chain.name
    clean = lambda s: re.sub(r"[^A-Za-z0-9_]", "_", s)[:40]
    return f"{chain.name}__{clean(chain.base_link)}__{clean(chain.tip_link)}"


def check_toolchain(root: Path) -> None:
    """Fail before any derivation when nothing could be compiled or written."""
    toolchain.compiler()
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BuildError(f"cannot create the output folder {root}: {exc.strerror}") from None
    if not os.access(root, os.W_OK | os.X_OK):
        raise BuildError(f"the output folder {root} is not writable; choose another with --out "
                         "or ROBOTGEN_GENERATED_DIR")


def request_of(robot: str | Path, base: str | None, tip: str | None,
               inertia_check: str | None = None, package_paths: dict | None = None,
               xacro: bool = False) -> dict[str, Any]:
    """The build request as recorded in the manifest (what `regenerate with` prints)."""
    return {"robot": str(robot), "base": base, "tip": tip, "inertia_check": inertia_check,
            "package_paths": {str(k): str(Path(v).resolve()) for k, v in (package_paths or {}).items()},
            "xacro": bool(xacro)}


def generate(robot: str | Path, base: str | None = None, tip: str | None = None,
             out: str | Path | None = None, force: bool = False, verbose: bool = False,
             progress: Callable[[str], Any] | None = None,
             inertia_check: str | None = None, package_paths: dict | None = None,
             xacro: bool = False) -> BuildResult:
    """Generate (or reuse) the build of ``robot`` in ``out``/<robot> (default generated/)."""
    from .arguments import build_arguments
    build_arguments("generator.generate", robot, base, tip, out, inertia_check, package_paths,
                    force=force, verbose=verbose, xacro=xacro)
    t0 = time.perf_counter()
    from . import robots
    package_paths, xacro = robots.effective_source_options(package_paths, xacro)
    chain = robots.read(robot, base, tip, check_dynamics=False,   # checked below if we build
                        inertia_check=inertia_check, package_paths=package_paths, xacro=xacro)
    say = progress or Progress(chain.name, verbose)
    root = Path(out) if out is not None else generated_dir()
    target = root / folder_name(chain, base, tip)
    key = build_key(chain)
    existing = manifest_mod.read(target)
    if not force and is_up_to_date(target, existing, key):
        say(f"up to date: {target}")
        return BuildResult(chain, target, True, existing)  # type: ignore[arg-type]
    check_toolchain(root)
    from .emit import check_replaceable, only_documents
    check_replaceable(target)         # never a user's own folder of the robot's name
    from .validate import check_mass_matrix
    check_mass_matrix(chain)          # before anything is written
    with _lock(root, target.name):
        existing = manifest_mod.read(target)    # another process may have built it meanwhile
        if not force and is_up_to_date(target, existing, key):
            say(f"up to date: {target}")
            return BuildResult(chain, target, True, existing)  # type: ignore[arg-type]
        check_replaceable(target)
        for path in remove_stale_folders(root, target.name):
            say(f"removed {path.name}, left by an interrupted build")
        # the documents survive a rebuild of the same description, and the first build after
        # `latex` wrote them into the folder (no manifest yet to compare)
        keep = (existing is not None and existing.description_hash == key["description_hash"]) \
            or (existing is None and target.is_dir() and only_documents(target))
        _build(chain, target, key, request_of(robot, base, tip, inertia_check, package_paths, xacro),
               keep, say, t0)
        return BuildResult(chain, target, False, manifest_mod.load(target))


def _build(chain: Chain, target: Path, key: dict[str, Any], request: dict[str, Any],
           keep_documents: bool, say: Callable[[str], Any], t0: float) -> None:
    """Derive, translate, emit and compile ``chain`` into ``target`` (the lock is held).

    The two halves of the dynamics (derive.PARTS) are derived at once where forked.can_fork
    allows it: the joint-frame recursions (M, G, the inverse and forward dynamics) in a forked
    child, which writes their C files, the base-frame composite bodies (C, the fused call) and
    the kinematics' functions here. Each half's functions start compiling as soon as their
    files are written, while the other half is still being derived."""
    with _collector_paused():
        _build_paused(chain, target, key, request, keep_documents, say, t0)


@contextmanager
def _collector_paused() -> Iterator[None]:
    """The cyclic garbage collector off while a build runs (and on again after, if it was).

    A build makes hundreds of thousands of SymPy and CasADi objects, none of them garbage in
    cycles that would need the collector, and the collector's passes over them (and over
    SymPy's own) cost CPU: bench/generation.py's CPU column (every process of the build), three
    alternating runs in a quiet spell, sawyer 5.53-5.57 s with the collector, 5.39-5.57 s
    without; peak memory unchanged."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _build_paused(chain: Chain, target: Path, key: dict[str, Any], request: dict[str, Any],
                  keep_documents: bool, say: Callable[[str], Any], t0: float) -> None:
    from . import forked
    from .emit import Staging, banner_of
    timings: dict[str, float] = {"read": time.perf_counter() - t0}
    say(f"read: {chain.kind} chain, {chain.n} joints {list(chain.joint_names)} "
        f"({timings['read']:.2f} s)")
    robot, banner = chain.name, banner_of(chain, request)
    with Staging(target) as staging:
        # the extension's machinery compiles while SymPy loads and the kinematics derive
        staging.start_extension()
        from .casadi_functions import PART_FUNCTIONS, build_functions
        from .derive import dynamics, kinematics
        from .functions import FUNCTIONS
        t = time.perf_counter()
        kin = kinematics(chain)
        timings["kinematics"] = time.perf_counter() - t
        say(f"derive kinematics: fk, J, Jdot ({timings['kinematics']:.2f} s)")
        fork = forked.can_fork(toolchain.jobs())
        joint = forked.start(_joint_half, kin, staging.folder, robot, banner, fork, fork=fork)
        try:
            if not fork:          # derived already, here: compile it while the rest derives
                staging.compile_functions(robot, joint.result()["specs"])
            t = time.perf_counter()
            dyn = dynamics(kin, part="world")
            timings["dynamics"] = time.perf_counter() - t
            t = time.perf_counter()
            specs = build_functions(dyn, PART_FUNCTIONS["world"])
            timings["casadi"] = time.perf_counter() - t
            t = time.perf_counter()
            staging.write_functions(robot, specs, banner)
            timings["emit"] = time.perf_counter() - t
            say(f"derive dynamics: C and the fused call from base-frame composite bodies "
                f"({timings['dynamics']:.2f} s), translated ({timings['casadi']:.2f} s); "
                f"compiling next, " + ("while a second process derives M, G and the inverse "
                                      "and forward dynamics" if fork else "with those of M, G "
                                      "and the inverse and forward dynamics, derived first"))
            staging.compile_functions(robot, specs)
        except BaseException:
            joint.cancel()
            raise
        half = joint.result()
        specs.update(half["specs"])
        if fork:
            staging.compile_functions(robot, half["specs"])
        for k, v in half["timings"].items():
            timings[k] = v
        size = len(dyn.program) + half["size"]
        specs = {d.name: specs[d.name] for d in FUNCTIONS}
        ops = {k: specs[k].operations for k in ("M", "C", "G")}
        say(f"joint frames: M, G, inverse and forward dynamics ({timings['dynamics_joint']:.2f} s, "
            f"translated {timings['casadi_joint']:.2f} s); {len(specs)} functions, "
            f"{size} intermediate quantities, operations M {ops['M']}, C {ops['C']}, G {ops['G']}")
        staging.finish(chain, specs, key, timings, size, say, request, keep_documents,
                       data=core_data(chain), inputs=input_hashes(chain, request),
                       bodies=half["bodies"])
    say(f"done: {target} ({time.perf_counter() - t0:.2f} s in all)")


def _joint_half(kin: Any, folder: Path, robot: str, banner: str, serialize: bool) -> dict[str, Any]:
    """The joint-frame half of a build (derive.dynamics part "joint"): derived, translated and
    its functions' files written into ``folder``. Returns the FunctionSpecs (their CasADi
    Functions serialized when this runs in a forked child), the stages' times and the number of
    intermediate quantities it added, and the NumPy module's bodies of its functions."""
    from .casadi_functions import PART_FUNCTIONS, build_functions
    from .derive import dynamics
    from .emit import write_functions
    from .render import numpy_body
    t = time.perf_counter()
    dyn = dynamics(kin, part="joint")
    timings = {"dynamics_joint": time.perf_counter() - t}
    t = time.perf_counter()
    specs = build_functions(dyn, PART_FUNCTIONS["joint"])
    timings["casadi_joint"] = time.perf_counter() - t
    t = time.perf_counter()
    write_functions(robot, specs, folder, banner)
    bodies = {name: numpy_body(spec) for name, spec in specs.items()}
    timings["emit_joint"] = time.perf_counter() - t
    if serialize:
        specs = {name: _Serialized(s) for name, s in specs.items()}  # type: ignore[misc]
    return {"specs": specs, "bodies": bodies, "timings": timings,
            "size": len(dyn.program) - len(kin.program)}


class _Serialized:
    """A FunctionSpec on its way out of the forked child: its CasADi Function as text (CasADi's
    own serialization), rebuilt into a FunctionSpec when unpickled in the parent."""

    def __init__(self, spec: Any) -> None:
        self.spec = spec

    def __reduce__(self) -> tuple:
        s = self.spec
        return (_rebuild_spec, (s.name, s.function.serialize(), s.inputs, s.outputs, s.doc,
                                s.vector))


def _rebuild_spec(name: str, text: str, inputs: Any, outputs: Any, doc: str, vector: Any) -> Any:
    import casadi as ca
    from .casadi_functions import FunctionSpec
    return FunctionSpec(name, ca.Function.deserialize(text), inputs, outputs, doc, vector)


def input_hashes(chain: Chain, request: dict[str, Any]) -> dict[str, str]:
    """The files a plain YAML or URDF description consists of, with their sha256; empty for the
    formats whose inputs cannot be listed without expanding them (xacro, MJCF includes)."""
    source = Path(chain.source)
    if request.get("xacro") or source.suffix.lower() not in (".yaml", ".yml", ".urdf"):
        return {}
    from .robots import urdf_file
    urdf = urdf_file(source)
    files = [source] + ([urdf] if urdf is not None and urdf != source else [])
    return {str(f): manifest_mod.file_hash(f) for f in files}


def cached_build(robot: str | Path, out: str | Path | None = None,
                 inertia_check: str | None = None) -> Path | None:
    """The folder of an up-to-date build of ``robot`` found without parsing its description
    (the fast path of a cached ``generator.load``), or None to take the full path.

    It applies to a robot name or a .yaml/.urdf path without base/tip overrides, whose build
    folder is named after the file: the manifest's description files must have the same
    content hashes, and generator, tools, request and artifacts must match.
    """
    try:
        path = locate.resolve(robot)
    except GeneratorError:
        return None
    if path.suffix.lower() not in (".yaml", ".yml", ".urdf"):
        return None
    folder = (Path(out) if out is not None else generated_dir()) / path.stem
    manifest = manifest_mod.read(folder)
    if manifest is None or str(path) not in manifest.inputs:
        return None
    req = manifest.request
    if (req.get("base") or req.get("tip") or req.get("xacro") or req.get("package_paths")
            or req.get("inertia_check") != inertia_check):
        return None
    if {k: v for k, v in manifest.key().items() if k != "description_hash"} != {
            "format_version": FORMAT_VERSION, "generator_hash": generator_hash(),
            "tools": toolchain.tool_versions(), "group": "core"}:
        return None
    try:
        if any(manifest_mod.file_hash(Path(f)) != h for f, h in manifest.inputs.items()):
            return None
    except OSError:
        return None
    if not all((folder / name).is_file() for name in manifest.artifacts):
        return None
    return folder


def core_data(chain: Chain) -> dict[str, Any]:
    """Numbers the runtime model needs beside the functions: the standard inertial parameters
    (docs/conventions.md order) and the tip frame in the last link frame (for payloads)."""
    from .parameters import parameter_names, standard_parameters
    from .transforms import steps_matrix
    return {"parameters": standard_parameters(chain).tolist(),
            "joint_parameters": standard_parameters(chain, joints=True)[10 * chain.n:].tolist(),
            "parameter_names": list(parameter_names(chain, joints=True)),
            "tool": [list(map(float, row)) for row in steps_matrix(chain.tool)]}


def generate_group(core: Path, group: str, manifest: Manifest, verbose: bool = False,
                   force: bool = False) -> BuildResult:
    """Generate (or reuse) the on-demand function group ``group`` (functions.GROUPS) of the
    core build in ``core``, into ``core``/<group>, from the description the core manifest names.

    Serialized with the core build by the same lock, so a rebuild of the core never races it.
    """
    request = manifest.request or {}
    from . import robots
    chain = robots.read(manifest.source, request.get("base"), request.get("tip"),
                        check_dynamics=False, inertia_check=request.get("inertia_check"),
                        package_paths=request.get("package_paths"),
                        xacro=bool(request.get("xacro")))
    say = Progress(chain.name, verbose)
    target = core / group
    key = build_key(chain, group)
    existing = manifest_mod.read(target)
    if not force and is_up_to_date(target, existing, key):
        return BuildResult(chain, target, True, existing)  # type: ignore[arg-type]
    if key["description_hash"] != manifest.description_hash:
        raise BuildError(f"the description {manifest.source} changed since {core} was built; "
                         f"regenerate the robot first ({manifest_mod.regenerate_command(manifest)})")
    check_toolchain(core.parent)
    from .emit import check_replaceable
    check_replaceable(target)
    with _lock(core.parent, core.name):
        existing = manifest_mod.read(target)
        if not force and is_up_to_date(target, existing, key):
            return BuildResult(chain, target, True, existing)  # type: ignore[arg-type]
        remove_stale_folders(core, group)
        from .emit import write_build
        from .groups import group_specs
        t0 = time.perf_counter()
        say(f"{group}: deriving (first use of these functions; the build is kept in {target})")
        specs, data = group_specs(chain, group, f"{chain.name}_{group}")
        timings = {"derive": time.perf_counter() - t0}
        say(f"{group}: {len(specs)} functions ({timings['derive']:.2f} s); compiling next")
        write_build(chain, specs, target, key, timings, 0, say, request, prefix=f"{chain.name}_{group}",
                    data=data)
        say(f"{group}: done ({time.perf_counter() - t0:.2f} s)")
        return BuildResult(chain, target, False, manifest_mod.load(target))

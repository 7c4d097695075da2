"""The pipeline in one call: description -> derivation -> emitted, compiled build folder.

A build is reused when its manifest's key (description hash, generator source hash, tool
versions, format) equals the current one; otherwise it is rebuilt. Builds of the same robot are
serialized with a lock file, and each is written to a temporary folder first (see emit.py).
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import logging
import os
import re
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator

from . import robots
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
_NOT_IN_BUILD = {"__init__.py", "build.py", "check.py", "errors.py", "finite_diff.py",
                 "model.py", "reference.py"}


def generator_hash() -> str:
    """Hash of the generator sources that shape a build: changing them rebuilds every robot."""
    h = hashlib.sha256()
    pkg = Path(__file__).resolve().parent
    sources = [p for p in pkg.glob("*.py") if p.name not in _NOT_IN_BUILD]
    templates = [p for p in (pkg / "templates").glob("*.j2") if not p.name.endswith(".tex.j2")]
    for path in sorted(sources + templates):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def build_key(chain: Chain) -> dict[str, Any]:
    from .emit import FORMAT_VERSION, tool_versions
    return {"format_version": FORMAT_VERSION, "description_hash": chain.content_hash(),
            "generator_hash": generator_hash(), "tools": tool_versions()}


@dataclass(frozen=True)
class BuildResult:
    chain: Chain
    folder: Path
    reused: bool
    manifest: dict[str, Any]


class Progress:
    """'[robot] stage ... (time)' lines: to stderr when enabled, always to the logger.

    The library is quiet by default (a controller script that calls generator.load prints
    nothing); the CLI enables it. The same lines go to logging.getLogger("robot_dyngen") at
    level INFO, for applications that route their logs.
    """

    def __init__(self, robot: str, enabled: bool = False) -> None:
        self.robot, self.enabled = robot, enabled

    def __call__(self, message: str) -> None:
        logging.getLogger("robot_dyngen").info("[%s] %s", self.robot, message)
        if self.enabled:
            print(f"[{self.robot}] {message}", file=sys.stderr, flush=True)


@contextmanager
def _lock(folder: Path, robot: str) -> Iterator[None]:
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / f".lock-{robot}", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def read_manifest(folder: Path) -> dict[str, Any] | None:
    try:
        return json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError):
        return None


def is_up_to_date(folder: Path, manifest: dict[str, Any] | None, key: dict[str, Any]) -> bool:
    """Same key, and the artifacts are still there (a folder emptied by hand is rebuilt)."""
    if manifest is None or any(manifest.get(k) != v for k, v in key.items()):
        return False
    robot = manifest.get("robot", "")
    needed = [folder / f"{robot}_numpy.py", folder / "casadi"]
    needed += [folder / name for name in manifest.get("files", [])]
    return all(p.exists() for p in needed) and any(folder.glob("*.so"))


def folder_name(chain: Chain, base: str | None, tip: str | None) -> str:
    """generated/<robot>, or generated/<robot>__<base>__<tip> when --base/--tip chose the chain."""
    if base is None and tip is None:
        return chain.name
    clean = lambda s: re.sub(r"[^A-Za-z0-9_]", "_", s)[:40]
    return f"{chain.name}__{clean(chain.base_link)}__{clean(chain.tip_link)}"


def generate(robot: str | Path, base: str | None = None, tip: str | None = None,
             out: str | Path | None = None, force: bool = False, verbose: bool = False,
             progress: Callable[[str], Any] | None = None) -> BuildResult:
    """Generate (or reuse) the build of ``robot`` in ``out``/<robot> (default generated/)."""
    t0 = time.perf_counter()
    chain = robots.read(robot, base, tip, check_dynamics=False)   # checked below if we build
    say = progress or Progress(chain.name, verbose)
    root = Path(out) if out is not None else generated_dir()
    target = root / folder_name(chain, base, tip)
    timings: dict[str, float] = {"read": time.perf_counter() - t0}
    key = build_key(chain)
    manifest = read_manifest(target)
    if not force and is_up_to_date(target, manifest, key):
        say(f"up to date: {target}")
        return BuildResult(chain, target, True, manifest)  # type: ignore[arg-type]
    from .reference import check_mass_matrix
    check_mass_matrix(chain)          # before anything is written
    with _lock(root, target.name):
        manifest = read_manifest(target)      # another process may have built it meanwhile
        if not force and is_up_to_date(target, manifest, key):
            say(f"up to date: {target}")
            return BuildResult(chain, target, True, manifest)  # type: ignore[arg-type]
        timings["read"] = time.perf_counter() - t0
        say(f"read: {chain.kind} chain, {chain.n} joints {list(chain.joint_names)} "
            f"({timings['read']:.2f} s)")
        from .casadi_functions import build_functions
        from .derive import dynamics, kinematics
        from .emit import write_build
        t = time.perf_counter()
        kin = kinematics(chain)
        timings["kinematics"] = time.perf_counter() - t
        say(f"derive kinematics: fk, J, Jdot ({timings['kinematics']:.2f} s)")
        t = time.perf_counter()
        dyn = dynamics(kin)
        timings["dynamics"] = time.perf_counter() - t
        say(f"derive dynamics: M, C, G, {len(dyn.program)} intermediate quantities "
            f"({timings['dynamics']:.2f} s)")
        t = time.perf_counter()
        specs = build_functions(dyn)
        timings["casadi"] = time.perf_counter() - t
        ops = {k: s.operations for k, s in specs.items() if k in ("M", "C", "G")}
        say(f"casadi: {len(specs)} functions, operations M {ops['M']}, C {ops['C']}, "
            f"G {ops['G']} ({timings['casadi']:.2f} s)")
        write_build(chain, specs, target, key, timings, len(dyn.program), say)
        say(f"done: {target} ({time.perf_counter() - t0:.2f} s in all)")
        return BuildResult(chain, target, False, read_manifest(target))  # type: ignore[arg-type]

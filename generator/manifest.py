"""The manifest of a build folder: what was built, from what, with which tools, and the content
hash of every artifact. Read by the build stage (is a build up to date?) and by the runtime
model (how to call it; is an artifact intact?). Imports nothing heavy.

The format has a version: a manifest of another version is treated as no manifest (the build
is rebuilt by ``generator.load``; loading such a folder directly raises a BuildError).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from .errors import BuildError

FORMAT_VERSION = 2
FILE_NAME = "manifest.json"


@dataclass(frozen=True)
class FunctionEntry:
    """One emitted function as the loader sees it (sizes for n joints)."""

    inputs: tuple[tuple[str, int], ...]
    outputs: tuple[tuple[str, tuple[int, int]], ...]
    vector: tuple[bool, ...]
    operations: int
    doc: str

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "FunctionEntry":
        return cls(tuple((str(nm), int(sz)) for nm, sz in data["inputs"]),
                   tuple((str(nm), (int(shape[0]), int(shape[1]))) for nm, shape in data["outputs"]),
                   tuple(bool(v) for v in data["vector"]), int(data["operations"]), str(data["doc"]))


@dataclass(frozen=True)
class Manifest:
    """Everything recorded about one build (manifest.json)."""

    description_hash: str
    generator_hash: str
    tools: dict[str, str]
    robot: str
    kind: str
    source: str
    request: dict[str, Any]          # how the build was asked for: robot, base, tip, inertia_check
    n: int
    joint_names: tuple[str, ...]
    base_link: str
    tip_link: str
    gravity: tuple[float, float, float]
    limits: dict[str, list[float | None]]
    armature: tuple[float, ...]
    viscous: tuple[float, ...]
    coulomb: tuple[float, ...]
    functions: dict[str, FunctionEntry]
    artifacts: dict[str, str]        # file (relative to the folder) -> sha256 of its content
    python_extension: dict[str, str] | None = None   # module, file, tag
    derivation_assignments: int = 0
    timings_s: dict[str, float] = field(default_factory=dict)
    info: dict[str, str] = field(default_factory=dict)
    toolchain: dict[str, str] = field(default_factory=dict)   # compiler version, flags used
    group: str = "core"              # the function group (functions.GROUPS) of this folder
    inputs: dict[str, str] = field(default_factory=dict)     # description files -> sha256
    data: dict[str, Any] = field(default_factory=dict)       # numbers of the group (parameters...)
    format_version: int = FORMAT_VERSION

    def get(self, name: str, default: Any = None) -> Any:
        """A field by name, as dict.get (for scripts written against the JSON manifest)."""
        return getattr(self, name, default) if name in {f.name for f in fields(self)} else default

    def key(self) -> dict[str, Any]:
        """The part that decides whether the build is up to date."""
        return {"format_version": self.format_version, "description_hash": self.description_hash,
                "generator_hash": self.generator_hash, "tools": self.tools, "group": self.group}

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2, sort_keys=True)

    @classmethod
    def from_json(cls, text: str, where: Path | str = FILE_NAME) -> "Manifest":
        """Parse a manifest; BuildError naming the file when it is not one of this format."""
        try:
            data = json.loads(text)
        except ValueError as exc:
            raise BuildError(f"{where}: not a manifest (invalid JSON: {exc})") from None
        if not isinstance(data, dict) or data.get("format_version") != FORMAT_VERSION:
            version = data.get("format_version") if isinstance(data, dict) else None
            raise BuildError(f"{where}: manifest format {version!r}, this generator reads "
                             f"{FORMAT_VERSION}; regenerate the build")
        names = {f.name for f in fields(cls)}
        try:
            kwargs = {k: v for k, v in data.items() if k in names}
            kwargs["functions"] = {k: FunctionEntry.from_json(v) for k, v in data["functions"].items()}
            kwargs["joint_names"] = tuple(str(x) for x in data["joint_names"])
            kwargs["gravity"] = tuple(float(x) for x in data["gravity"])
            for k in ("armature", "viscous", "coulomb"):
                kwargs[k] = tuple(float(x) for x in data[k])
            kwargs["n"] = int(data["n"])
            kwargs["artifacts"] = {str(k): str(v) for k, v in data["artifacts"].items()}
            manifest = cls(**kwargs)
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
            raise BuildError(f"{where}: malformed manifest ({type(exc).__name__}: {exc}); "
                             "regenerate the build") from None
        if len(manifest.joint_names) != manifest.n or len(manifest.armature) != manifest.n:
            raise BuildError(f"{where}: malformed manifest (joint count); regenerate the build")
        return manifest


def read(folder: Path) -> Manifest | None:
    """The manifest of ``folder``, or None when it has none or one of another format."""
    try:
        return Manifest.from_json((folder / FILE_NAME).read_text(), folder / FILE_NAME)
    except (OSError, UnicodeDecodeError, BuildError):
        return None


def load(folder: Path) -> Manifest:
    """The manifest of ``folder``; BuildError when missing or unreadable."""
    path = folder / FILE_NAME
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise BuildError(f"{folder}: not a build folder (cannot read {FILE_NAME}: {exc})") from None
    return Manifest.from_json(text, path)


def file_hash(path: Path) -> str:
    """sha256 of a file's content (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def hash_artifacts(folder: Path, names: list[str]) -> dict[str, str]:
    return {name: file_hash(folder / name) for name in names}


def artifact_problem(folder: Path, manifest: Manifest, name: str) -> str | None:
    """Why artifact ``name`` of the build cannot be trusted, or None when it is intact."""
    expected = manifest.artifacts.get(name)
    if expected is None:
        return f"{name} is not an artifact of this build"
    try:
        actual = file_hash(folder / name)
    except OSError as exc:
        return f"{name} cannot be read ({exc.strerror or exc})"
    if actual != expected:
        return f"{name} differs from what was built (content hash mismatch: truncated or edited)"
    return None


def verify_artifact(folder: Path, manifest: Manifest, name: str) -> None:
    """BuildError naming the file when artifact ``name`` is missing or not what was built."""
    problem = artifact_problem(folder, manifest, name)
    if problem is not None:
        raise BuildError(f"the build in {folder} is damaged: {problem}; regenerate it with "
                         f"{regenerate_command(manifest)}")


def regenerate_command(manifest: Manifest) -> str:
    """The exact command that rebuilds this build (from the recorded request)."""
    return command_for(manifest.request or {"robot": manifest.robot})


def command_for(req: dict[str, Any]) -> str:
    """The command line of a build request (robot, base, tip, inertia_check), shell-quoted."""
    import shlex
    words = ["robot-dyngen", "generate", str(req.get("robot", ""))]
    for flag in ("base", "tip", "inertia_check"):
        if req.get(flag):
            words += [f"--{flag.replace('_', '-')}", str(req[flag])]
    for name, folder in (req.get("package_paths") or {}).items():
        words += ["--package-path", f"{name}={folder}"]
    if req.get("xacro"):
        words.append("--xacro")
    words.append("--force")
    return " ".join(shlex.quote(w) for w in words)

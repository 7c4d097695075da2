"""Finding and reading robot descriptions: a name in robots/ or a path (.yaml, .urdf)."""

from __future__ import annotations

import contextvars
import re
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, Mapping

import yaml

from .description import (URDF_INERTIA_HINT, Chain, check_robot_name, element_name, gravity_vector,
                          inertia_mode, mapping, safe_name_suggestion, snap_tolerance, yaml_inertia_hint)
from .dh import read_dh
from .errors import DescriptionError
from .urdf import chain_from_urdf, joint_extras, parse_urdf

from .locate import REPO_ROOT, SUFFIXES, available, resolve, robots_dir  # noqa: F401 (re-exported)
# The inertia check mode chosen on the command line for the duration of one command (read by
# `read` when no explicit inertia_check= is given); see inertia_check_default.
_INERTIA_CHECK: contextvars.ContextVar[str | None] = contextvars.ContextVar("inertia_check",
                                                                            default=None)


@contextmanager
def inertia_check_default(mode: str | None) -> Iterator[None]:
    """Within the block, `read` uses ``mode`` when its caller passes no inertia_check (the
    CLI's --inertia-check reaches every command this way; None changes nothing)."""
    token = _INERTIA_CHECK.set(mode if mode is not None else _INERTIA_CHECK.get())
    try:
        yield
    finally:
        _INERTIA_CHECK.reset(token)


# Options for other formats chosen on the command line (--package-path, --xacro) for one command.
_SOURCE_OPTIONS: contextvars.ContextVar[tuple[dict[str, str], bool]] = contextvars.ContextVar(
    "source_options", default=({}, False))


@contextmanager
def source_options(package_paths: Mapping[str, str | Path] | None, xacro: bool) -> Iterator[None]:
    """Within the block, `read` uses these when its caller passes none (as inertia_check_default)."""
    token = _SOURCE_OPTIONS.set(({str(k): str(v) for k, v in (package_paths or {}).items()},
                                 bool(xacro)))
    try:
        yield
    finally:
        _SOURCE_OPTIONS.reset(token)


def effective_source_options(package_paths: Mapping[str, str | Path] | None,
                             xacro: bool) -> tuple[dict[str, str], bool]:
    """The package paths and xacro flag a read uses: the caller's, else the command line's."""
    default_paths, default_xacro = _SOURCE_OPTIONS.get()
    paths = default_paths if package_paths is None else {str(k): str(v) for k, v in package_paths.items()}
    return paths, bool(xacro or default_xacro)


URDF_TOP_KEYS = ("name", "urdf", "base", "tip", "gravity", "joints", "source", "licence",
                 "license", "notes", "inertia_check", "snap_angles")


def _link_name(value: Any, path: Path, field: str) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise DescriptionError(path, field, f"expected a link name (a non-empty string), got {value!r:.80}")
    return element_name(value, path, field, "link")


def _info(data: dict[str, Any], path: Path) -> tuple[tuple[str, str], ...]:
    out = []
    for key in ("source", "licence", "license"):
        if key in data:
            if not isinstance(data[key], str):
                raise DescriptionError(path, key, "expected a string (free text)")
            out.append((key, data[key]))
    return tuple(out)


# Nesting of mappings and lists a description may use (a DH joint's inertia sits at depth 4).
# Deeper documents are refused before they are constructed: PyYAML builds values, and the
# messages print them, recursively (a list nested 999 deep was a RecursionError).
YAML_DEPTH_MAX = 32


def _refuse_aliases(root: yaml.Node) -> None:
    """ComposerError at the first node reached twice: an alias (*name) of an anchored node, or
    at the first node nested deeper than YAML_DEPTH_MAX.

    The walk visits each node once, without recursion, so an alias bomb (aliases of aliases)
    costs no more than its text; a self-referencing anchor is reached twice as well.
    """
    seen: set[int] = set()
    stack = [(root, 0)]
    while stack:
        node, depth = stack.pop()
        if id(node) in seen:
            raise yaml.composer.ComposerError(
                None, None, "YAML aliases (*name) are not allowed in robot descriptions, and the "
                "value anchored here is used again by one", node.start_mark)
        seen.add(id(node))
        if depth > YAML_DEPTH_MAX:
            raise yaml.composer.ComposerError(
                None, None, f"mappings and lists nested more than {YAML_DEPTH_MAX} levels deep; "
                "a robot description needs a handful", node.start_mark)
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                stack.extend(((key, depth + 1), (value, depth + 1)))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, depth + 1) for item in node.value)


class _DescriptionLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """safe_load with three changes for robot descriptions.

    Anchors and aliases are refused (an alias bomb cannot expand), duplicate keys are errors
    (the last one would otherwise win silently), and numbers are read by YAML 1.2's core schema
    (below: PyYAML's YAML 1.1 reads 1e-3 as text, 010 as 8 and 1:30 as 90). libyaml's parser
    when PyYAML has it (about 10x faster than the pure-Python one); the checks are on the
    composed node graph, so both behave alike.
    """

    def construct_document(self, node):  # type: ignore[no-untyped-def]
        _refuse_aliases(node)
        return super().construct_document(node)

    def construct_mapping(self, node, deep=False):  # type: ignore[no-untyped-def]
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise yaml.constructor.ConstructorError(
                    None, None, "merge keys (<<) are not supported; write the keys out",
                    key_node.start_mark)
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
            except TypeError:
                raise yaml.constructor.ConstructorError(
                    None, None, f"a mapping key must be a plain value, got {key!r:.60}",
                    key_node.start_mark) from None
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r:.60}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


# Numbers follow YAML 1.2's core schema, not PyYAML's YAML 1.1: 010 is ten (1.1: octal 8),
# 1:30 is text (1.1: sexagesimal 90), 1_000 is text (1.1: 1000), 0b11 is text. Text goes to
# the description's arithmetic (arith.py), which refuses what is not a number, naming the field.
_INT, _FLOAT = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_INT_RE = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT_RE = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                       r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")
_DescriptionLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in (_INT, _FLOAT)]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_DescriptionLoader.add_implicit_resolver(_INT, _INT_RE, list("-+0123456789"))
_DescriptionLoader.add_implicit_resolver(_FLOAT, _FLOAT_RE, list("-+0123456789."))


def _yaml12_int(text: str) -> int:
    """A YAML 1.2 integer (text matching _INT_RE): decimal, 0o octal or 0x hexadecimal."""
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    text = loader.construct_scalar(node)
    if not _INT_RE.match(text):
        raise yaml.constructor.ConstructorError(
            None, None, f"{text!r:.60} is not a YAML 1.2 integer", node.start_mark)
    return _yaml12_int(text)


def _construct_float(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> float:
    text = loader.construct_scalar(node)
    if _INT_RE.match(text):
        return float(_yaml12_int(text))
    if not _FLOAT_RE.match(text):
        raise yaml.constructor.ConstructorError(
            None, None, f"{text!r:.60} is not a YAML 1.2 number", node.start_mark)
    if text.lstrip("+-").lower() in (".inf", ".nan"):
        return float(text.replace(".", "", 1))        # -.inf -> -inf, .NaN -> NaN
    return float(text)


_DescriptionLoader.add_constructor(_INT, _construct_int)
_DescriptionLoader.add_constructor(_FLOAT, _construct_float)


def load_yaml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DescriptionError(path, None, f"cannot read file: {exc}") from None
    try:
        data = yaml.load(text, Loader=_DescriptionLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise DescriptionError(path, None, f"not valid YAML: {where}{problem}") from None
    if not isinstance(data, dict):
        raise DescriptionError(path, None, "expected a YAML mapping at the top level "
                               "(keys such as convention/joints or urdf/base/tip)")
    return data


def described_file(description: Path, text: str, field: str) -> Path:
    """The file ``text`` (a path relative to the YAML file ``description``) names, resolved;
    DescriptionError naming the field when the text cannot be a path (a NUL character, a name
    too long for the file system, a loop of symbolic links) or names no readable file."""
    if "\0" in text or len(text) > 4096:
        raise DescriptionError(description, field, "expected a path of at most 4096 characters "
                               "without NUL characters")
    try:
        path = (description.parent / text).resolve()
        found = path.is_file()
    except (OSError, RuntimeError) as exc:   # RuntimeError: a loop of symbolic links
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise DescriptionError(description, field, f"cannot use the path {text!r:.200}: "
                               f"{reason}") from None
    if not found:
        raise DescriptionError(description, field, f"file {text!r:.200} not found next to the YAML")
    return path


def urdf_file(description: Path) -> Path | None:
    """The URDF file a description reads: the file itself (.urdf), the file a YAML's ``urdf:``
    names (resolved next to the YAML), or None (a DH table, another format). Validation is
    :func:`read`'s; a YAML that cannot be read raises DescriptionError as there."""
    suffix = description.suffix.lower()
    if suffix == ".urdf":
        return description
    if suffix in (".yaml", ".yml"):
        urdf = load_yaml(description).get("urdf")
        if isinstance(urdf, str):
            return described_file(description, urdf, "urdf")
    return None


def read(robot: str | Path, base: str | None = None, tip: str | None = None,
         check_dynamics: bool = True, inertia_check: str | None = None,
         package_paths: Mapping[str, str | Path] | None = None, xacro: bool = False) -> Chain:
    """Read and validate the description of ``robot`` (a name in robots/ or a path).

    base, tip: URDF link names that override the file's choice. inertia_check: "strict" or
    "semidefinite" (see description.check_inertial); it wins over a YAML's ``inertia_check:``
    key; None: the CLI's --inertia-check if one is active, else the file's key, else strict.
    Besides the per-field checks, M(q) and G(q) must be finite and M non-singular (every joint
    moves some mass or inertia); the build runs that check only when it (re)builds
    (check_dynamics=False here).

    Other formats: a ``.xacro`` file (or any file with ``xacro=True``) is expanded by the xacro
    package, which evaluates the file's own expressions: use it only on files you trust;
    ``package_paths`` maps package names to folders for ``$(find NAME)`` and ``package://NAME``.
    An ``.xml`` file is read as MJCF through the mujoco package (bodies as links).
    """
    if inertia_check is None:
        inertia_check = _INERTIA_CHECK.get()
    package_paths, xacro = effective_source_options(package_paths, xacro)
    chain = _read(robot, base, tip, inertia_check, package_paths, xacro)
    if check_dynamics:
        from .validate import check_mass_matrix
        check_mass_matrix(chain)
    return chain


def _read_other_format(path: Path, base: str | None, tip: str | None, inertia_check: str | None,
                       package_paths: Mapping[str, str | Path] | None, xacro: bool) -> Chain:
    """A xacro file (expanded, then read as URDF) or an MJCF file."""
    stem = path.stem.removesuffix(".urdf")
    name = check_robot_name(stem, path, "file name", fix=(
        f"rename the file (e.g. {safe_name_suggestion(stem)}{''.join(path.suffixes)})"))
    mode = inertia_mode({}, path, inertia_check)
    if xacro or path.suffix.lower() == ".xacro":
        from .xacro_input import chain_from_xacro
        folders = {str(k): Path(v) for k, v in (package_paths or {}).items()}
        return chain_from_xacro(path, name, base, tip, folders, inertia_check=mode,
                                inertia_hint=URDF_INERTIA_HINT)
    from .mjcf import chain_from_mjcf
    return chain_from_mjcf(path, name, base, tip, inertia_check=mode)


def _robot_name(data: dict[str, Any], path: Path) -> str:
    """The robot name: the YAML's `name:` when given (the file name is then irrelevant), else
    the file stem, which must then be a valid name itself."""
    if "name" in data:
        return check_robot_name(data["name"], path, "name")
    return check_robot_name(path.stem, path, "name", fix=(
        f"add 'name: {safe_name_suggestion(path.stem)}' to the file (the name names the build "
        "and the generated symbols; the file name is then free)"))


def _read(robot: str | Path, base: str | None, tip: str | None, inertia_check: str | None,
          package_paths: Mapping[str, str | Path] | None = None, xacro: bool = False) -> Chain:
    path = resolve(robot)
    base = _link_name(base, path, "--base")
    tip = _link_name(tip, path, "--tip")
    if xacro or path.suffix.lower() in (".xacro", ".xml"):
        return _read_other_format(path, base, tip, inertia_check, package_paths, xacro)
    if path.suffix.lower() == ".urdf":
        name = check_robot_name(path.stem, path, "file name", fix=(
            f"rename the file (e.g. {safe_name_suggestion(path.stem)}.urdf) or describe it with "
            f"a YAML file holding 'name: {safe_name_suggestion(path.stem)}' and 'urdf: {path.name}'"))
        mode = inertia_mode({}, path, inertia_check)
        return chain_from_urdf(parse_urdf(path), name, base, tip, source=path,
                               inertia_check=mode, inertia_hint=URDF_INERTIA_HINT)
    data = load_yaml(path)
    name = _robot_name(data, path)
    if "urdf" in data:
        mapping(data, path, "", URDF_TOP_KEYS)
        if not isinstance(data["urdf"], str):
            raise DescriptionError(path, "urdf", "expected a path (string) relative to this file")
        urdf_path = described_file(path, data["urdf"], "urdf")
        gravity = gravity_vector(data.get("gravity", [0.0, 0.0, -9.81]), path)
        mode = inertia_mode(data, path, inertia_check)
        return chain_from_urdf(parse_urdf(urdf_path), name,
                               base or _link_name(data.get("base"), path, "base"),
                               tip or _link_name(data.get("tip"), path, "tip"), gravity,
                               joint_extras(data.get("joints"), path), source=path,
                               info=_info(data, path), inertia_check=mode,
                               inertia_hint=yaml_inertia_hint(path),
                               snap_angles=snap_tolerance(data, path))
    if base or tip:
        raise DescriptionError(path, "base/tip", "--base and --tip apply to URDF descriptions only")
    if "convention" not in data:
        raise DescriptionError(path, "convention", "missing; a DH table needs 'convention: standard' "
                               "or 'convention: modified' (or give 'urdf:' for a URDF robot)")
    return read_dh(data, path, name, inertia_check)

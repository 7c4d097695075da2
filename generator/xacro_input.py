"""xacro -> URDF text, through the maintained ``xacro`` package from PyPI (optional extra).

Trust: xacro evaluates the Python expressions written in the file (``${...}``, ``$(eval ...)``)
and reads the files it includes. Only the user's own file, on their explicit request (``--xacro``
or a ``.xacro`` suffix), is expanded; the expanded URDF is then read by the project's safe URDF
parser like any other (defusedxml, no entities).

Without ROS, xacro resolves ``$(find pkg)`` through ament_index_python, which is not there; here
``$(find NAME)`` and ``package://NAME/...`` in include file names resolve through the explicit
``package_paths`` mapping (``--package-path NAME=DIR``) and nothing else. ``package://`` in mesh
file names is left as written (meshes do not enter the dynamics).
"""

from __future__ import annotations

import contextlib
import tempfile
import threading
import xml.parsers.expat
from dataclasses import replace
from pathlib import Path
from typing import Iterator

from .description import Chain
from .errors import ArgumentError, DescriptionError
from .mjcf import OptionalDependencyError
from .urdf import UrdfTree, chain_from_urdf, parse_urdf

EXTRA_HINT = "pip install robot-dyngen[xacro]"
_LOCK = threading.Lock()      # xacro keeps its state in module globals


class _MissingPackage(Exception):
    def __init__(self, package: str) -> None:
        super().__init__(package)
        self.package = package


def _xacro():
    try:
        import xacro
        import xacro.substitution_args as subst
    except ImportError:
        raise OptionalDependencyError(
            f"reading xacro files needs the 'xacro' package: {EXTRA_HINT}") from None
    return xacro, subst


def parse_package_path(text: str) -> tuple[str, Path]:
    """One ``--package-path NAME=DIR`` option -> (NAME, DIR)."""
    name, sep, folder = text.partition("=")
    if not sep or not name.strip() or not folder.strip():
        raise ArgumentError(f"--package-path: expected NAME=DIR, got {text!r:.80}")
    return name.strip(), Path(folder.strip())


@contextlib.contextmanager
def _resolving(package_paths: dict[str, Path]) -> Iterator[None]:
    """xacro's ``$(find)`` and include-file ``package://`` through ``package_paths`` only."""
    xacro, subst = _xacro()

    def find(package: str) -> str:
        if package not in package_paths:
            raise _MissingPackage(package)
        return str(Path(package_paths[package]).resolve())

    def abs_filename(spec: str) -> str:
        if spec.startswith("package://"):
            package, _, rest = spec[len("package://"):].partition("/")
            return str(Path(find(package)) / rest)
        return saved_abs(spec)

    saved_find, saved_dict_find = subst._eval_find, subst._eval_dict.get("find")
    saved_abs = xacro.abs_filename_spec
    with _LOCK:
        subst._eval_find = find
        subst._eval_dict["find"] = find
        xacro.abs_filename_spec = abs_filename
        try:
            yield
        finally:
            subst._eval_find = saved_find
            subst._eval_dict["find"] = saved_dict_find
            xacro.abs_filename_spec = saved_abs


def _missing(exc: BaseException | None) -> str | None:
    """The package name of a _MissingPackage somewhere in the exception's chain."""
    seen = 0
    while exc is not None and seen < 20:
        if isinstance(exc, _MissingPackage):
            return exc.package
        exc = getattr(exc, "exc", None) or exc.__cause__ or exc.__context__
        seen += 1
    return None


def expand(path: Path, package_paths: dict[str, Path], args: dict[str, str] | None = None) -> str:
    """URDF XML text of the xacro file ``path`` (its own expressions evaluated: trusted input).

    package_paths: NAME -> folder for ``$(find NAME)`` and ``package://NAME``; args: xacro
    arguments (``name:=value`` on xacro's command line).
    """
    xacro, _ = _xacro()
    path = Path(path)
    if not path.is_file():
        raise DescriptionError(path, None, "no such xacro file")
    known = ", ".join(sorted(package_paths)) or "none"
    try:
        with _resolving(package_paths):
            doc = xacro.process_file(str(path), mappings=dict(args or {}))
            return doc.toprettyxml(indent="  ")
    except xml.parsers.expat.ExpatError as exc:
        raise DescriptionError(path, None, f"xacro: not well-formed XML: {exc}") from None
    except Exception as exc:  # xacro raises plain exceptions of many kinds; say which
        package = _missing(exc)
        if package is not None:
            raise DescriptionError(path, f"$(find {package})", f"package {package!r} is not known; "
                                   f"give its folder with --package-path {package}=DIR "
                                   f"(known: {known})") from None
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise DescriptionError(path, None, f"xacro failed: {type(exc).__name__}: {text:.400}") from None


def parse_xacro(path: Path, package_paths: dict[str, Path],
                args: dict[str, str] | None = None) -> UrdfTree:
    """The expanded file parsed by the safe URDF parser; errors name the xacro file."""
    text = expand(path, package_paths, args)
    with tempfile.TemporaryDirectory(prefix="robot-dyngen-xacro-") as tmp:
        expanded = Path(tmp) / (Path(path).stem + ".urdf")
        expanded.write_text(text, encoding="utf-8")
        try:
            tree = parse_urdf(expanded)
        except DescriptionError as exc:
            raise DescriptionError(path, exc.field, f"{exc.problem} (in the URDF that xacro "
                                   "expanded)") from None
    return replace(tree, source=Path(path))


def chain_from_xacro(path: Path, name: str, base: str | None = None, tip: str | None = None,
                     package_paths: dict[str, Path] | None = None,
                     args: dict[str, str] | None = None, **kwargs) -> Chain:
    """:func:`generator.urdf.chain_from_urdf` of the expanded xacro file (kwargs passed on)."""
    tree = parse_xacro(path, package_paths or {}, args)
    return chain_from_urdf(tree, name, base, tip, **{"source": Path(path), **kwargs})


__all__ = ["expand", "parse_xacro", "chain_from_xacro", "parse_package_path"]

"""Checks of the arguments of the public entry points (generator.load, generate, read, ...).

A wrong type is an :class:`~generator.errors.ArgumentError` naming the function and the
argument, raised before anything is read or written, never a TypeError from deep inside pathlib
or the build. Light on purpose: no third-party imports.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

from .errors import ArgumentError


def _type_name(value: object) -> str:
    return f"{type(value).__name__} {value!r:.60}"


def path_text(value: Any, function: str, argument: str) -> str:
    """A str or os.PathLike as text: non-empty, without NUL characters."""
    if isinstance(value, (bytes, bytearray)) or not isinstance(value, (str, os.PathLike)):
        raise ArgumentError(f"{function}: {argument} must be a str or os.PathLike, got "
                            f"{_type_name(value)}")
    text = os.fspath(value)
    if not isinstance(text, str):
        raise ArgumentError(f"{function}: {argument} must name a path as text (str), got "
                            f"{_type_name(text)}")
    if not text.strip():
        hint = "" if argument == "robot" else " (it would be the current folder; give '.' for that)"
        raise ArgumentError(f"{function}: {argument} must not be empty{hint}")
    if "\0" in text:
        raise ArgumentError(f"{function}: {argument} contains a NUL character")
    return text


def robot(value: Any, function: str) -> str | Path:
    """The robot argument: a name in robots/ or a path (str or os.PathLike)."""
    path_text(value, function, "robot")
    return value


def folder(value: Any, function: str, argument: str = "out") -> Path | None:
    """An optional output folder: None (the default) or a non-empty str / os.PathLike."""
    if value is None:
        return None
    return Path(path_text(value, function, argument))


def link(value: Any, function: str, argument: str) -> str | None:
    """An optional link name (base, tip): None or a str (its content is the reader's check)."""
    if value is not None and not isinstance(value, str):
        raise ArgumentError(f"{function}: {argument} must be a link name (str) or None, got "
                            f"{_type_name(value)}")
    return value


def flag(value: Any, function: str, argument: str) -> bool:
    """A bool (NumPy's included) or the int 0 or 1; 'no', 2 or None are refused rather than read
    as truth values."""
    numpy_bool = type(value).__module__ == "numpy" and type(value).__name__ in ("bool", "bool_")
    zero_one = type(value) is int and value in (0, 1)
    if not (isinstance(value, bool) or numpy_bool or zero_one):
        raise ArgumentError(f"{function}: {argument} must be True or False (or 1 or 0), got "
                            f"{_type_name(value)}")
    return bool(value)


def package_paths(value: Any, function: str) -> Mapping[str, Any] | None:
    """None or a mapping NAME -> folder (str or os.PathLike)."""
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise ArgumentError(f"{function}: package_paths must be a mapping NAME -> folder or None, "
                            f"got {_type_name(value)}")
    for name, where in value.items():
        if not isinstance(name, str) or not name.strip():
            raise ArgumentError(f"{function}: package_paths: a package name must be a non-empty "
                                f"str, got {_type_name(name)}")
        path_text(where, function, f"package_paths[{name!r:.40}]")
    return value


def inertia_check(value: Any, function: str) -> str | None:
    """None or a str (the reader checks it is strict or semidefinite)."""
    if value is not None and not isinstance(value, str):
        raise ArgumentError(f"{function}: inertia_check must be 'strict', 'semidefinite' or None, "
                            f"got {_type_name(value)}")
    return value


def build_arguments(function: str, robot_: Any, base: Any = None, tip: Any = None, out: Any = None,
                    inertia_check_: Any = None, package_paths_: Any = None, **flags: Any) -> None:
    """The checks of the arguments load, generate and read share (flags: name -> value)."""
    robot(robot_, function)
    link(base, function, "base")
    link(tip, function, "tip")
    folder(out, function)
    inertia_check(inertia_check_, function)
    package_paths(package_paths_, function)
    for name, value in flags.items():
        flag(value, function, name)


__all__ = ["build_arguments", "folder", "flag", "link", "package_paths", "path_text", "robot"]

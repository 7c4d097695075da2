"""Finding a robot's description file: a name in robots/ or a path. Light on purpose (no YAML or
XML parser): a cached ``generator.load`` needs only this to decide whether a build is current."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import UnknownRobotError

REPO_ROOT = Path(__file__).resolve().parent.parent
SUFFIXES = (".yaml", ".yml", ".urdf", ".xacro", ".xml")


def robots_dir() -> Path:
    """The folder of robot descriptions; $ROBOTGEN_ROBOTS_DIR moves it.

    In a source checkout (pyproject.toml next to generator/) it is the repository's robots/;
    in an installed package it is the copy shipped as package data (generator/robot_files/).
    """
    env = os.environ.get("ROBOTGEN_ROBOTS_DIR")
    if env:
        return Path(env)
    if (REPO_ROOT / "pyproject.toml").is_file() and (REPO_ROOT / "robots").is_dir():
        return REPO_ROOT / "robots"
    return Path(__file__).resolve().parent / "robot_files"


def available() -> list[str]:
    """Names of the robots in robots/ (one YAML file each)."""
    return sorted(p.stem for p in robots_dir().glob("*.yaml"))


def resolve(robot: str | Path) -> Path:
    """The description file of a robot name or path."""
    text = os.fspath(robot) if isinstance(robot, os.PathLike) else str(robot)
    path = Path(text)
    if not text.isprintable() or len(text) > 4096:
        raise UnknownRobotError(f"{text!r:.200}: a robot name or path must be printable text "
                                "(no newline or control character) of at most 4096 characters")
    if path.suffix.lower() in SUFFIXES or os.sep in text:
        if path.suffix.lower() not in SUFFIXES:
            raise UnknownRobotError(f"{text!r:.200}: a description file must end in "
                                    f"{', '.join(SUFFIXES)} (got {path.suffix[:40]!r})")
        try:
            if not path.is_file():
                raise UnknownRobotError(f"{text:.300}: no such description file")
            return path.resolve()
        except (OSError, RuntimeError) as exc:   # RuntimeError: a loop of symbolic links
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise UnknownRobotError(f"{text!r:.200}: cannot use this path: {reason}") from None
    candidate = robots_dir() / f"{text}.yaml"
    if candidate.is_file():
        return candidate
    known = available()
    import difflib           # only for an unknown name's suggestions
    close = difflib.get_close_matches(text, known, n=3, cutoff=0.6)
    hint = f"did you mean {' or '.join(repr(c) for c in close)}? " if close else ""
    names = ", ".join(known) or "(none)"
    raise UnknownRobotError(f"unknown robot {text!r}; {hint}robots in {robots_dir()}: {names}; "
                            "or give a path to a .yaml or .urdf file")

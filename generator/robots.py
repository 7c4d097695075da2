"""Finding and reading robot descriptions: a name in robots/ or a path (.yaml, .urdf)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from .description import Chain, check_robot_name, mapping, vector3
from .dh import read_dh
from .errors import DescriptionError, UnknownRobotError
from .urdf import chain_from_urdf, joint_extras, parse_urdf

REPO_ROOT = Path(__file__).resolve().parent.parent
URDF_TOP_KEYS = ("name", "urdf", "base", "tip", "gravity", "joints", "source", "licence",
                 "license", "notes")


def robots_dir() -> Path:
    """The robots/ folder; ROBOTGEN_ROBOTS_DIR moves it."""
    return Path(os.environ.get("ROBOTGEN_ROBOTS_DIR", REPO_ROOT / "robots"))


def available() -> list[str]:
    """Names of the robots in robots/ (one YAML file each)."""
    return sorted(p.stem for p in robots_dir().glob("*.yaml"))


def resolve(robot: str | Path) -> Path:
    """The description file of a robot name or path."""
    text = str(robot)
    path = Path(text)
    if path.suffix.lower() in (".yaml", ".yml", ".urdf") or os.sep in text:
        if not path.is_file():
            raise UnknownRobotError(f"{text}: no such description file")
        return path.resolve()
    candidate = robots_dir() / f"{text}.yaml"
    if candidate.is_file():
        return candidate
    names = ", ".join(available()) or "(none)"
    raise UnknownRobotError(f"unknown robot {text!r}; robots in {robots_dir()}: {names}; "
                            "or give a path to a .yaml or .urdf file")


def load_yaml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DescriptionError(path, None, f"cannot read file: {exc}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise DescriptionError(path, None, f"not valid YAML: {where}{problem}") from None
    if not isinstance(data, dict):
        raise DescriptionError(path, None, "expected a YAML mapping at the top level "
                               "(keys such as convention/joints or urdf/base/tip)")
    return data


def read(robot: str | Path, base: str | None = None, tip: str | None = None) -> Chain:
    """Read and validate the description of ``robot`` (a name in robots/ or a path).

    base, tip: URDF link names that override the file's choice.
    """
    path = resolve(robot)
    if path.suffix.lower() == ".urdf":
        name = check_robot_name(path.stem, path, "file name")
        return chain_from_urdf(parse_urdf(path), name, base, tip, source=path)
    data = load_yaml(path)
    name = data.get("name", path.stem)
    check_robot_name(name, path, "name")
    if "urdf" in data:
        mapping(data, path, "", URDF_TOP_KEYS)
        urdf_path = (path.parent / str(data["urdf"])).resolve()
        if not urdf_path.is_file():
            raise DescriptionError(path, "urdf", f"file {data['urdf']!r} not found next to the YAML")
        gravity = vector3(data.get("gravity", [0.0, 0.0, -9.81]), path, "gravity")
        info = tuple((k, str(data[k])) for k in ("source", "licence", "license") if k in data)
        return chain_from_urdf(parse_urdf(urdf_path), name, base or data.get("base"),
                               tip or data.get("tip"), gravity, joint_extras(data.get("joints"), path),
                               source=path, info=info)
    if base or tip:
        raise DescriptionError(path, "base/tip", "--base and --tip apply to URDF descriptions only")
    if "convention" not in data:
        raise DescriptionError(path, "convention", "missing; a DH table needs 'convention: standard' "
                               "or 'convention: modified' (or give 'urdf:' for a URDF robot)")
    return read_dh(data, path, name)

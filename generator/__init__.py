"""robot-dyngen: DH or URDF -> SymPy derivation -> compiled CasADi C and NumPy dynamics.

    import generator
    robot = generator.load("panda")          # or a path; base=, tip=, out= optional
    robot.M(q); robot.C(q, qd); robot.G(q); robot.J(q); robot.Jdot(q, qd); robot.fk(q)

Stages (each a function of the previous stage's immutable result):
    robots.read -> derive.kinematics -> derive.dynamics -> casadi_functions.build_functions
    -> emit.write_build -> model.Model;  check.run checks a build.
"""

from __future__ import annotations

from pathlib import Path

from .errors import ArgumentError, BuildError, DescriptionError, GeneratorError, UnknownRobotError

__version__ = "0.1.0"
__all__ = ["load", "generate", "read", "available", "GeneratorError", "DescriptionError",
           "UnknownRobotError", "BuildError", "ArgumentError", "__version__"]


def read(robot: str | Path, base: str | None = None, tip: str | None = None,
         inertia_check: str | None = None, package_paths: dict | None = None,
         xacro: bool = False):
    """The validated chain description of ``robot`` (a name in robots/ or a path).

    inertia_check: "strict" or "semidefinite"; wins over a YAML's ``inertia_check:`` key.
    package_paths, xacro: for xacro files (see robots.read).
    """
    from .arguments import build_arguments
    build_arguments("generator.read", robot, base, tip, None, inertia_check, package_paths,
                    xacro=xacro)
    from .robots import read as _read
    return _read(robot, base, tip, inertia_check=inertia_check, package_paths=package_paths,
                 xacro=xacro)


def available() -> list[str]:
    """Names of the robots shipped in robots/."""
    from .robots import available as _available
    return _available()


def generate(robot: str | Path, base: str | None = None, tip: str | None = None,
             out: str | Path | None = None, force: bool = False, verbose: bool = False,
             inertia_check: str | None = None, package_paths: dict | None = None,
             xacro: bool = False):
    """Generate (or reuse) the build of ``robot``; returns a BuildResult (folder, manifest)."""
    from .build import generate as _generate
    return _generate(robot, base=base, tip=tip, out=out, force=force, verbose=verbose,
                     inertia_check=inertia_check, package_paths=package_paths, xacro=xacro)


def load(robot: str | Path, base: str | None = None, tip: str | None = None,
         out: str | Path | None = None, verbose: bool = False, inertia_check: str | None = None,
         package_paths: dict | None = None, xacro: bool = False):
    """Generate or reuse the build of ``robot`` and return its compiled :class:`Model`.

    robot: a name in robots/ (see ``available()``) or a path to a .yaml, .urdf, .xacro (expanded
        by xacro: trusted files only) or MJCF .xml file.
    base, tip: URDF link names overriding the description's choice.
    out: the folder that holds builds (default: generated/ in a source checkout, else the
        per-user cache ~/.cache/robot-dyngen; $ROBOTGEN_GENERATED_DIR moves it).
    verbose: print the build's progress to stderr (it always goes to the logger "robot_dyngen").
    inertia_check: "strict" (default) or "semidefinite"; wins over a YAML's key.
    package_paths: NAME -> folder for a xacro file's $(find NAME) and package://NAME;
    xacro: expand the file with xacro whatever its suffix.
    Arguments of the wrong type (``out=5``, ``out=""``, ``verbose="no"``) raise ArgumentError.
    """
    from .arguments import build_arguments
    build_arguments("generator.load", robot, base, tip, out, inertia_check, package_paths,
                    verbose=verbose, xacro=xacro)
    from .build import Progress, cached_build, generate as _generate
    from .model import Model
    folder = None
    if base is None and tip is None and not package_paths and not xacro:
        folder = cached_build(robot, out, inertia_check)      # no parsing when up to date
        if folder is not None:
            Progress(folder.name, verbose)(f"up to date: {folder}")
    if folder is None:
        folder = _generate(robot, base=base, tip=tip, out=out, verbose=verbose,
                           inertia_check=inertia_check, package_paths=package_paths,
                           xacro=xacro).folder
    return Model(folder, verbose=verbose)

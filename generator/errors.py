"""Exceptions owned by the generator.

Every error a user can provoke with bad input is a :class:`GeneratorError`; callers never see
SymPy, CasADi, YAML or XML internals. Subclasses also derive from the built-in they refine, so
``except ValueError`` keeps working for callers that do not know this module.
"""

from __future__ import annotations

from pathlib import Path


class GeneratorError(Exception):
    """Base class of every error raised on purpose by the generator."""


class DescriptionError(GeneratorError, ValueError):
    """A robot description is malformed or physically invalid.

    The message names the file, the field (e.g. ``joints[2].inertial.mass``) and what would be
    valid.
    """

    def __init__(self, source: str | Path | None, field: str | None, problem: str) -> None:
        self.source = str(source) if source is not None else None
        self.field = field
        self.problem = problem
        where = self.source or "<description>"
        if field:
            where = f"{where}: {field}"
        super().__init__(f"{where}: {problem}")


class UnknownRobotError(GeneratorError, LookupError):
    """A robot name that is neither in robots/ nor a path to a description file."""


class BuildError(GeneratorError, RuntimeError):
    """Generating or compiling code failed (e.g. gcc missing or failing)."""


class ArgumentError(GeneratorError, TypeError, ValueError):
    """An argument of a public function has the wrong type or value (e.g. ``out=5``, ``out=""``).

    The message names the function and the argument and says what is valid. It is a TypeError
    and a ValueError too, so callers that catch either keep working."""

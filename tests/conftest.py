"""Shared fixtures: every robot is derived and compiled at most once per test session.

Builds go to the repository's generated/ folder (an up-to-date build is reused across sessions,
exactly as users get it); tests that write elsewhere use tmp_path.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import generator

DATA = Path(__file__).resolve().parent / "data"
_MODELS: dict[str, object] = {}


def load_model(robot: str | Path):
    key = str(robot)
    if key not in _MODELS:
        _MODELS[key] = generator.load(robot, verbose=False)
    return _MODELS[key]


@pytest.fixture(scope="session")
def models():
    """models(name_or_path) -> the compiled Model, built once per session."""
    return load_model


@pytest.fixture(scope="session")
def planar2(models):
    """The compiled planar2 model."""
    return models("planar2")


@pytest.fixture(scope="session")
def sawyer(models):
    """The compiled sawyer model."""
    return models("sawyer")

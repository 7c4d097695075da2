"""Shared fixtures: every robot is derived and compiled at most once per test session.

Builds go to the repository's generated/ folder (an up-to-date build is reused across sessions,
exactly as users get it); tests that write elsewhere use tmp_path.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

import pytest

import generator

DATA = Path(__file__).resolve().parent / "data"
ROOT = Path(__file__).resolve().parent.parent


def start_generate(robot: str | Path, out: Path, until: str) -> subprocess.Popen:
    """``generator.generate(robot, out=out, verbose=True)`` in a new Python process, returned
    once its progress has printed a line containing ``until`` (for tests that kill a build)."""
    code = (f"import sys; sys.path.insert(0, {str(ROOT)!r}); import generator; "
            f"generator.generate({str(robot)!r}, out={str(out)!r}, verbose=True)")
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    for line in proc.stderr:
        if until in line:
            break
    return proc


def wait_for(condition: Callable[[], Any], timeout: float, step: float = 0.02) -> Any:
    """Poll ``condition`` until it is true or ``timeout`` seconds pass; its last value."""
    deadline = time.monotonic() + timeout
    value = condition()
    while not value and time.monotonic() < deadline:
        time.sleep(step)
        value = condition()
    return value
_MODELS: dict[str, object] = {}


def processes() -> list[tuple[int, int, str]]:
    """(pid, parent pid, command line with spaces) of every process /proc lists now (Linux);
    those that end while being read are left out."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            ppid = int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except (OSError, IndexError, ValueError):
            continue
        found.append((int(proc.name), ppid, cmdline))
    return found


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

"""The README's complete controller example runs as printed and its two loops agree."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parent.parent / "README.md"


def _example() -> str:
    text = README.read_text()
    match = re.search(r"<!-- example: controllers[^>]*-->\s*```python\n(.*?)```", text, re.S)
    assert match, "README: the controllers example block is missing"
    return match.group(1)


def test_readme_controller_example_runs(capsys):
    namespace: dict[str, object] = {}
    exec(compile(_example(), str(README) + ":controllers-example", "exec"), namespace)  # our own README
    metrics = namespace["metrics"]
    error = namespace["error"]
    # The hand-written loop and simulate() run the same plant, controller and reference.
    np.testing.assert_allclose(max(error), metrics["max_position_error"], rtol=1e-9)
    assert 1e-4 < metrics["max_position_error"] < 5e-2      # the payload makes the tip sag
    out = capsys.readouterr().out
    assert "by hand: max tip error" in out and "simulate: max tip error" in out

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


def _block(name: str) -> str:
    match = re.search(rf"<!-- example: {name} [^>]*-->\s*```python\n(.*?)```", README.read_text(), re.S)
    assert match, f"README: the {name} example block is missing"
    return match.group(1)


def test_readme_use_and_parameter_examples_run(planar2):
    """The "Use" block and the parameters block after it run as printed, on planar2 instead of
    panda (the same calls; planar2's groups build in seconds): every name they use is defined."""
    code = _block("use").replace('generator.load("panda")', 'generator.load("planar2")')
    assert 'generator.load("planar2")' in code
    namespace: dict[str, object] = {}
    exec(compile(code, str(README) + ":use-example", "exec"), namespace)          # our own README
    exec(compile(_block("parameters"), str(README) + ":parameters-example", "exec"), namespace)
    robot, q, qd, qdd = (namespace[k] for k in ("robot", "q", "qd", "qdd"))
    # planar2 has no armature or friction: the rigid torques are the inverse dynamics
    np.testing.assert_allclose(namespace["Y"] @ robot.parameters, robot.inverse_dynamics(q, qd, qdd),
                               rtol=1e-9, atol=1e-12)
    assert namespace["Ms"].shape == (100, robot.n, robot.n)


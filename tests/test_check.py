"""The check step passes on correct models and fails on wrong ones."""

from __future__ import annotations

import numpy as np
import pytest

import generator
from generator.check import run


class Perturbed:
    """A loaded model with one quantity deliberately wrong (what the check must catch)."""

    def __init__(self, model, name: str, fn):
        self._model, self._name, self._fn = model, name, fn

    def __getattr__(self, attr):
        value = getattr(self._model, attr)
        if attr == self._name:
            return lambda *args: self._fn(value(*args), *args)
        return value


@pytest.mark.parametrize("robot", ["planar2", "ur5", "baxter_right"])
def test_check_passes(robot, models):
    report = run(models(robot), generator.read(robot), samples=4)
    assert report.passed, report.table()
    assert len(report.rows) == 14


@pytest.mark.parametrize("name, fn, failing", [
    ("C", lambda C, q, qd: C + 1e-3 * np.eye(len(q)), {"C qd", "C Christoffel", "Mdot - 2C skew"}),
    # C^T qd-form: right C qd? no, transposed C breaks the Christoffel form and skew property
    ("C", lambda C, q, qd: C.T, {"C Christoffel"}),
    ("G", lambda G, q: 1.001 * G, {"G"}),
    ("M", lambda M, q: M + 1e-4, {"M"}),
    ("J", lambda J, q: J[[3, 4, 5, 0, 1, 2]], {"J"}),
    ("Jdot", lambda Jd, q, qd: 0 * Jd, {"Jdot"}),
    ("fk", lambda T, q: T @ np.diag([1, 1, 1, 1.0]) + np.pad(np.eye(3), ((0, 1), (0, 1))) * 1e-6, {"fk"}),
])
def test_check_catches_wrong_quantities(name, fn, failing, models):
    robot = "planar2" if name != "J" else "puma560"
    model = models(robot)
    report = run(Perturbed(model, name, fn), generator.read(robot), samples=3)
    failed = {r.name for r in report.rows if not r.passed}
    assert failing <= failed, report.table()


def test_check_passes_on_a_single_joint_robot(models):
    from conftest import DATA
    path = DATA / "pendulum.yaml"
    model = models(str(path))
    assert model.M([0.3]).shape == (1, 1) and model.J([0.3]).shape == (6, 1)
    assert model.G([0.3]).shape == (1,) and model.numpy.M([0.3]).shape == (1, 1)
    assert model.M.batch([[0.3], [0.4]]).shape == (2, 1, 1)
    report = run(model, generator.read(path), samples=4)
    assert report.passed, report.table()


@pytest.mark.parametrize("robot", ["planar2", "puma560"])
def test_check_of_the_groups_passes(robot, models):
    report = run(models(robot), generator.read(robot), samples=4,
                 groups=("parameters", "derivatives"))
    assert report.passed, report.table()
    assert {"regressor", "Slotine-Li regressor", "base regressor", "inverse dynamics derivatives",
            "forward dynamics derivatives", "step Jacobians"} <= {r.name for r in report.rows}


@pytest.mark.parametrize("name, fn, failing", [
    ("regressor", lambda Y, *a: Y * 1.001, {"regressor", "base regressor"}),
    ("inverse_dynamics_derivatives", lambda d, *a: (d[0], 1.01 * d[1]), {"inverse dynamics derivatives"}),
    ("forward_dynamics_derivatives", lambda d, *a: (d[0].T, d[1], d[2]), {"forward dynamics derivatives"}),
    ("step_jacobians", lambda ab, *a: (ab[0] + 1e-5, ab[1]), {"step Jacobians"}),
])
def test_check_catches_wrong_group_functions(name, fn, failing, models):
    report = run(Perturbed(models("planar2"), name, fn), generator.read("planar2"), samples=3,
                 groups=("parameters", "derivatives"))
    failed = {r.name for r in report.rows if not r.passed}
    assert failing <= failed, report.table()

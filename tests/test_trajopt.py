"""Point-to-point trajectory optimisation (controllers/trajopt.py), checked on the plant.

The check is independent of the optimiser: the optimised torques are simulated open loop
on TorquePlant (compiled forward dynamics, finer RK4) and must land on the goal at rest.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("casadi")

from controllers.discrete import OptimalControlError
from controllers.trajopt import TrajoptOptions, optimise


def test_min_torque_reaches_the_goal_on_the_plant(planar2):
    res = optimise(planar2, np.array([0.5, 0.5]), np.array([1.1, -0.1]), TrajoptOptions(mode="min-torque"))
    assert res.status == "Solve_Succeeded"
    assert res.final_position_error < 1e-4, res.metrics()       # [rad], after 1 s open loop
    assert np.max(np.abs(res.simulated[2:, -1])) < 1e-3         # at rest [rad/s]
    assert np.all(np.abs(res.U) <= res.limits.effort[:, None] + 1e-6)


def test_min_time_is_faster_and_saturates(planar2):
    """Minimum time: shorter than the 1 s min-torque move, bang-bang on a torque limit."""
    res = optimise(planar2, np.array([0.5, 0.5]), np.array([1.1, -0.1]), TrajoptOptions(mode="min-time"))
    assert res.duration < 1.0
    assert res.metrics()["max_torque_over_limit"] > 0.999
    assert res.final_position_error < 1e-4 and res.final_error < 1e-3


def test_same_integrator_on_both_sides_is_exact(planar2):
    """With the plant's substeps equal to the model's, the only difference left is round-off."""
    res = optimise(planar2, np.array([0.5, 0.5]), np.array([0.9, 0.2]),
                   TrajoptOptions(intervals=20, substeps=2, check_substeps=2))
    assert res.final_error < 1e-8


def test_goal_outside_the_limits_is_a_clear_error(planar2):
    from controllers.discrete import Limits
    lim = Limits(np.array([-1.0, -1.0]), np.array([1.0, 1.0]), np.full(2, 3.0), np.full(2, 50.0))
    with pytest.raises(OptimalControlError, match=r"q_goal: joint 1 at 1.5000 is outside its limits \[-1.0, 1.0\]"):
        optimise(planar2, np.array([0.5, 0.5]), np.array([1.5, 0.0]), limits=lim)
    with pytest.raises(OptimalControlError, match="mode: expected one of min-torque, min-time"):
        TrajoptOptions(mode="fast")


def test_cli_trajopt(tmp_path, planar2):
    import json
    from cli import main
    out = tmp_path / "t"
    assert main(["trajopt", "planar2", "--mode", "min-time", "--intervals", "20", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["mode"] == "min-time" and m["final_position_error"] < 1e-3
    assert (out / "trajopt.png").stat().st_size > 0 and (out / "trajopt_torques.png").stat().st_size > 0

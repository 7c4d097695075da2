"""The tracking MPC (controllers/mpc.py) and its dynamics providers (controllers/discrete.py).

References are independent of the code under test: the plant's RK4 on the compiled
forward dynamics (TorquePlant), finite differences of it, and a circle whose size is
known. Short horizons and few steps keep each test to a few seconds.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

ca = pytest.importorskip("casadi")

from controllers.discrete import (CompiledStep, Limits, OptimalControlError, ProviderUnavailable, RK4Graph,
                                  provider)
from controllers.mpc import MPCOptions, MPCSolveError, TrackingMPC, run_mpc
from controllers.simulation import TorquePlant


def _state(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return rng.uniform(-1.5, 1.5, n), rng.uniform(-2.0, 2.0, n), rng.uniform(-10.0, 10.0, n)


def test_graph_step_matches_the_plant(planar2):
    """RK4 on the serialized graph equals the plant's RK4 on the compiled forward dynamics."""
    rng = np.random.default_rng(3)
    plant, dyn = TorquePlant(planar2), RK4Graph(planar2, substeps=3)
    for _ in range(5):
        q, qd, tau = _state(rng, 2)
        ref = (q, qd)
        for _ in range(3):
            ref = plant.step(*ref, tau, 0.01)
        got = np.array(dyn.step(np.concatenate((q, qd)), tau, 0.03)).ravel()
        np.testing.assert_allclose(got, np.concatenate(ref), rtol=0, atol=1e-10)


class _WithoutDerivatives:
    """planar2 as a model that has no derivatives group (e.g. a build of an older generator)."""

    def __init__(self, robot):
        self._robot = robot

    def casadi(self, name):
        if name.startswith("step_"):
            raise KeyError(f"no function {name!r}")
        return self._robot.casadi(name)

    def __getattr__(self, name):
        return getattr(self._robot, name)


def test_compiled_provider_unavailable_is_a_clear_error(planar2):
    with pytest.raises(ProviderUnavailable, match="step_rk4.*graph"):
        provider(_WithoutDerivatives(planar2), "compiled")
    with pytest.raises(OptimalControlError, match="unknown dynamics provider 'fast'; known: graph, compiled"):
        provider(planar2, "fast")


def test_compiled_provider_jacobian_matches_finite_differences(planar2):
    """CasADi's Jacobian of the compiled provider's step is the given one and agrees with
    central differences of the plant."""
    robot = planar2      # step_rk4 and its Jacobians from the build's derivatives group
    dyn = CompiledStep(robot)
    x, u, h = ca.MX.sym("x", 4), ca.MX.sym("u", 2), 0.02
    jac = ca.Function("j", [x, u], [ca.jacobian(dyn.step(x, u, h), ca.vertcat(x, u))])
    plant = TorquePlant(planar2)

    def f(z):
        return np.concatenate(plant.step(z[:2], z[2:4], z[4:], h))

    z = np.array([0.4, -0.7, 1.1, -0.3, 3.0, -2.0])
    fd = np.column_stack([(f(z + e) - f(z - e)) / 2e-6 for e in 1e-6 * np.eye(6)])
    np.testing.assert_allclose(np.array(jac(z[:4], z[4:])), fd, rtol=0, atol=1e-7)


def test_mpc_tracks_a_circle_on_planar2(planar2, tmp_path):
    """Half a lap of a 0.1 m circle in 0.5 s (tip speed up to 1.3 m/s): rms tip error < 1 mm."""
    opts = MPCOptions(horizon=8, dt=0.02)
    run = run_mpc(planar2, steps=25, options=opts, radius=0.1, lap=1.0)
    m = run.metrics()
    travel = np.linalg.norm(run.tip_ref[-1] - run.tip_ref[0])
    assert travel > 0.15                      # the reference really moved (half a lap: 0.2 m)
    assert m["rms_tip_error_mm"] < 1.0 and m["max_tip_error_mm"] < 2.0, m
    assert m["max_torque_over_limit"] <= 1.0 + 1e-9
    assert m["max_velocity_over_limit"] <= 1.0 + 1e-3
    assert run.tau.shape == (25, 2) and run.solve_time.shape == (25,)
    assert 0.0 <= m["fraction_met_period"] <= 1.0 and m["solve_time_max_ms"] >= m["solve_time_median_ms"] > 0
    json.dumps(m)


def test_mpc_with_compiled_provider_gives_the_same_torque(planar2):
    """Same problem, same answer whether the step's Jacobian comes from AD or from outside."""
    x0 = np.array([0.5, 0.5, 0.2, -0.1])
    p = np.asarray(planar2.fk(x0[:2]))[:3, 3]
    P = p[:, None] + np.outer([0.0, 0.01, 0.0], np.linspace(0, 1, 7))
    V = np.zeros((3, 7))
    opts = MPCOptions(horizon=6, dt=0.02, tol=1e-10, max_iter=200)
    graph = TrackingMPC(planar2, opts).solve(x0, P, V)
    compiled = TrackingMPC(planar2, opts, dynamics=CompiledStep(planar2))
    sol = compiled.solve(x0, P, V)
    np.testing.assert_allclose(sol.U, graph.U, rtol=0, atol=1e-5)


def test_shifted_warm_start():
    from controllers.mpc import MPCSolution
    X, U = np.arange(12.0).reshape(2, 6), np.arange(5.0).reshape(1, 5)
    s = MPCSolution(X, U, 0.1, 0.01, 3, "ok", np.zeros(0)).shifted()
    np.testing.assert_array_equal(s.X, np.hstack((X[:, 1:], X[:, -1:])))
    np.testing.assert_array_equal(s.U, [[1.0, 2.0, 3.0, 4.0, 4.0]])


def test_infeasible_limits_fail_with_a_clear_error(planar2):
    """Gravity pulls the arm faster than 1e-3 rad/s can hold with 0.1 N m: IPOPT must fail,
    and the error names its status and the limits."""
    lim = Limits(np.full(2, -np.inf), np.full(2, np.inf), np.full(2, 1e-3), np.full(2, 0.1))
    mpc = TrackingMPC(planar2, MPCOptions(horizon=5, dt=0.02, max_iter=200), limits=lim)
    x0 = np.array([0.5, 0.5, 0.0, 0.0])
    P = np.tile(np.asarray(planar2.fk(x0[:2]))[:3, 3:4], (1, 6))
    with pytest.raises(MPCSolveError, match="IPOPT failed with status .*Infeasible.*limits cannot all hold") as e:
        mpc.solve(x0, P, np.zeros((3, 6)))
    assert "Infeasible" in e.value.status


def test_bad_limits_are_rejected():
    with pytest.raises(OptimalControlError, match=r"lower must be < upper; joint\(s\) 2 have lower \[1\.\] and upper \[0\.5\]"):
        Limits(np.array([-1.0, 1.0]), np.array([1.0, 0.5]), np.ones(2), np.ones(2))
    with pytest.raises(OptimalControlError, match="limits.effort: must be > 0"):
        Limits(-np.ones(2), np.ones(2), np.ones(2), np.array([1.0, 0.0]))
    with pytest.raises(OptimalControlError, match="horizon: expected an integer >= 1"):
        MPCOptions(horizon=0)


def test_cli_mpc_writes_metrics_and_figures(tmp_path, planar2):
    from cli import main
    out = tmp_path / "mpc"
    assert main(["mpc", "planar2", "--horizon", "5", "--steps", "4", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["steps"] == 4 and m["horizon"] == 5 and m["limits"]["defaulted"] == ["velocity", "effort"]
    assert all((out / f).stat().st_size > 0 for f in ("mpc_path.png", "mpc_errors.png", "mpc_torques.png"))
    # the build's compiled step and Jacobians (derivatives group) drive the same problem
    assert main(["mpc", "planar2", "--steps", "2", "--provider", "compiled", "--out", str(out)]) == 0

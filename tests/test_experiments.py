"""The seeds' experiments: every controller on every trajectory, the servo course, the commands.

Tracking runs use a 250 Hz control loop (the commands default to 1 kHz) so that the whole
matrix stays fast; the bounds below hold at 250 Hz and are about twice the largest error
measured over all seven trajectories on sawyer, baxter_left and baxter_right.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
import pytest

from controllers.base import ControllerError
from controllers.commands import add_commands
from controllers.experiments import (CONTROLLERS, TRAJECTORIES, format_table, make_controller, make_trajectory,
                                     run_comparison, run_servo, run_tracking)
from controllers.simulation import PlantOptions

RATE = 250.0

# controller: (max tip position error [m], max orientation error [rad]); measured maxima
# over the seven trajectories and three arms at 250 Hz in the comments.
BOUNDS = {
    "computed_torque": (5e-5, 3e-4),              # 0.029 mm, 0.156 mrad
    "computed_torque_mls": (5e-5, 3e-4),          # 0.029 mm, 0.156 mrad
    "computed_torque_no_coriolis": (7e-4, 1.7e-3),  # 0.351 mm, 0.844 mrad (no Coriolis term)
    "pd_gravity": (1.2e-3, 5e-3),                 # 0.576 mm, 2.47 mrad (no feed-forward)
    "resolved_acceleration": (5e-5, 3e-4),        # 0.029 mm, 0.156 mrad
    "joint_velocity_pd": (1e-4, 2.5e-4),          # 0.046 mm, 0.106 mrad
    "joint_velocity_ff": (1e-3, 1.6e-3),          # 0.456 mm, 0.769 mrad (open loop, Euler-integrated arm)
    "workspace_velocity": (1e-4, 2.5e-4),         # 0.046 mm, 0.106 mrad
}
FINAL = 5e-6  # final tip error of every run [m]; measured at most 0.7 um (open loop)


def _check(runs) -> None:
    failures = []
    for run in runs:
        pos, ori = BOUNDS[run.controller]
        m = run.metrics
        if not (m["max_position_error"] < pos and m["max_orientation_error"] < ori and m["final_position_error"] < FINAL):
            failures.append(f"{run.robot} {run.controller} {run.trajectory}: max {m['max_position_error']:.3g} m "
                            f"(bound {pos:g}), ori {m['max_orientation_error']:.3g} rad (bound {ori:g}), "
                            f"final {m['final_position_error']:.3g} m")
    assert not failures, "\n".join(failures)


def test_bounds_cover_every_controller():
    assert set(BOUNDS) == set(CONTROLLERS)


@pytest.mark.parametrize("trajectory", TRAJECTORIES)
def test_every_controller_tracks_every_trajectory_on_sawyer(models, trajectory):
    runs = run_comparison(models("sawyer"), trajectory, options=PlantOptions(rate=RATE))
    assert [r.controller for r in runs] == list(CONTROLLERS)
    _check(runs)


@pytest.mark.parametrize("robot", ["baxter_left", "baxter_right"])
@pytest.mark.parametrize("trajectory", ["line", "circle", "arbitrary"])
def test_every_controller_tracks_seed_002_trajectories_on_baxter(models, robot, trajectory):
    _check(run_comparison(models(robot), trajectory, options=PlantOptions(rate=RATE)))


def test_under_realistic_errors_feedback_beats_open_loop(models):
    """Sawyer on the circle with sensor noise, a 20 ms velocity loop and an unmodelled 1 kg
    payload. Measured max errors: joint velocity PD 0.50 mm, workspace 0.51 mm, open loop
    2.7 mm; torque controllers 8.2-8.4 mm (the payload's weight is not in their model and
    PD feedback leaves a steady sag; the velocity-controlled arm's inner loop is ideal
    and does not see it). Resolved acceleration's self-motion drifts 0.40 rad under the
    payload and is held there by its posture term (bound 1 rad)."""
    opts = PlantOptions(rate=RATE, payload=1.0, q_noise=1e-4, qd_noise=1e-3, velocity_lag=0.02, seed=4)
    m = {r.controller: r.metrics for r in run_comparison(models("sawyer"), "circle", options=opts)}
    ff = m["joint_velocity_ff"]["max_position_error"]
    for name in ("joint_velocity_pd", "workspace_velocity"):
        assert m[name]["max_position_error"] < ff / 3
    for name in ("computed_torque", "computed_torque_mls", "computed_torque_no_coriolis", "pd_gravity",
                 "resolved_acceleration"):
        assert 1e-3 < m[name]["max_position_error"] < 2e-2
        assert m[name]["max_joint_error"] < 1.0  # resolved acceleration's self-motion stays bounded


def test_visual_servo_follows_the_marker_through_seven_segments(models):
    """Seed 001 experiment 3 at 100 Hz with a 30 Hz camera (one frame late, 0.5 mm noise).
    The camera latency dominates: measured rms errors 1.8 mm (workspace velocity, joint
    velocity PD) and 3.3 mm (open loop); every segment is followed (per-segment rms at
    most 1.9 mm and 3.8 mm)."""
    runs = run_servo(models("sawyer"), ["workspace_velocity", "joint_velocity_pd", "joint_velocity_ff"],
                     options=PlantOptions(rate=100.0))
    m = {r.controller: r.metrics for r in runs}
    for name in ("workspace_velocity", "joint_velocity_pd"):
        assert m[name]["rms_position_error"] < 3e-3
        assert max(m[name]["segment_rms_position_error"]) < 4e-3
    assert m["joint_velocity_ff"]["rms_position_error"] > m["workspace_velocity"]["rms_position_error"]
    assert max(m["joint_velocity_ff"]["segment_rms_position_error"]) < 8e-3
    assert all(len(r.metrics["segment_rms_position_error"]) == 7 for r in runs)


def test_unknown_names_list_the_known_ones(models):
    robot = models("planar2")
    with pytest.raises(ControllerError, match="known: computed_torque, "):
        make_controller("lqr", robot)
    with pytest.raises(ControllerError, match="known: line, circle, "):
        make_trajectory("spiral", robot, np.zeros(2))


def test_format_table_in_mm():
    table = format_table([{"controller": "x", "rms_position_error": 0.0012, "max_position_error": 0.002,
                           "final_position_error": 0.0, "max_orientation_error": 0.001, "saturated_ticks": 3}])
    assert "| x | 1.200 | 2.000 | 0.000 | 1.000 | 3 |" in table


# --- commands -------------------------------------------------------------------------------

def _main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="cli.py")
    sub = parser.add_subparsers(dest="command", required=True)
    add_commands(sub)
    args = parser.parse_args(argv)
    return args.func(args)


class _Stdin:
    def __init__(self, tty: bool, text: str = ""):
        self._tty, self._lines = tty, iter(text.splitlines(keepends=True))

    def isatty(self) -> bool:
        return self._tty

    def readline(self) -> str:
        return next(self._lines, "")


def test_demo_command_writes_both_paths(tmp_path, capsys):
    assert _main(["demo", "planar2", "--control", "task", "--out", str(tmp_path)]) == 0
    for name in ("task.png", "paths.png", "metrics.json"):
        assert (tmp_path / name).stat().st_size > 0
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert data["runs"]["task"]["max_line_deviation"] < 1e-3 < data["runs"]["joint"]["max_line_deviation"]
    assert "task space" in capsys.readouterr().out


def test_demo_without_control_and_terminal_names_the_flag(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=False))
    assert _main(["demo", "planar2", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--control joint" in err and "--control task" in err
    assert not (tmp_path / "metrics.json").exists()


def test_demo_asks_on_a_terminal(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=True, text="1\n"))
    assert _main(["demo", "planar2", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Select feedback signal\n1: Joint Space\n2: Task Space\n")
    assert (tmp_path / "joint.png").exists() and json.loads((tmp_path / "metrics.json").read_text())["control"] == "joint"
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=True, text="3\n"))
    assert _main(["demo", "planar2", "--out", str(tmp_path)]) == 2
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=True, text=""))      # end of input: no answer
    assert _main(["demo", "planar2", "--out", str(tmp_path)]) == 2
    assert "--control joint|task" in capsys.readouterr().err


def test_track_command_writes_figures_and_metrics(models, tmp_path, capsys):
    models("sawyer")
    out = tmp_path / "track"
    assert _main(["track", "sawyer", "--controller", "computed_torque", "--trajectory", "line",
                  "--rate", "250", "--out", str(out)]) == 0
    for name in ("tip_position_velocity.png", "tip_errors.png", "orientation_error.png", "joint_errors.png", "path.png"):
        assert (out / name).stat().st_size > 0, name
    m = json.loads((out / "metrics.json").read_text())
    for key in ("rms_position_error", "max_position_error", "final_position_error", "max_orientation_error"):
        assert isinstance(m[key], float) and m[key] < BOUNDS["computed_torque"][0]
    assert (m["controller"], m["trajectory"], m["robot"]) == ("computed_torque", "line", "sawyer")
    captured = capsys.readouterr()
    assert "| computed_torque |" in captured.out
    assert "t =" in captured.err  # progress goes to stderr


def test_track_command_default_folder_and_task_controller(models, tmp_path, monkeypatch):
    models("planar2")
    monkeypatch.chdir(tmp_path)
    assert _main(["track", "planar2", "--controller", "workspace_velocity", "--trajectory", "circle", "--rate", "100"]) == 0
    out = tmp_path / "out" / "planar2" / "workspace_velocity_circle"
    assert (out / "metrics.json").exists() and not (out / "joint_errors.png").exists()


def test_compare_and_servo_commands(models, tmp_path, capsys):
    models("planar2")
    assert _main(["compare", "planar2", "--trajectory", "line", "--rate", "100", "--out", str(tmp_path / "c")]) == 0
    table = capsys.readouterr().out
    assert all(f"| {name} |" in table for name in CONTROLLERS)
    rows = json.loads((tmp_path / "c" / "metrics.json").read_text())
    assert [r["controller"] for r in rows] == list(CONTROLLERS)
    assert (tmp_path / "c" / "comparison.png").exists() and (tmp_path / "c" / "table.md").exists()

    assert _main(["servo", "planar2", "--controllers", "workspace_velocity,joint_velocity_ff", "--rate", "50",
                  "--out", str(tmp_path / "s")]) == 0
    assert (tmp_path / "s" / "servo.png").stat().st_size > 0
    assert len(json.loads((tmp_path / "s" / "metrics.json").read_text())) == 2


def test_commands_report_bad_input_in_one_line(models, tmp_path, capsys):
    import cli

    models("planar2")
    assert cli.main(["servo", "planar2", "--controllers", "pid", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: unknown controllers pid; known: computed_torque") and err.count("\n") == 1
    with pytest.raises(SystemExit):
        cli.main(["track", "planar2", "--controller", "nope", "--trajectory", "line"])
    assert "invalid choice: 'nope'" in capsys.readouterr().err


def test_run_tracking_reports_saturation(models):
    """The 10 s circle run 20 times faster asks for more than the effort limits (measured:
    29 clipped ticks, 47 mm error); at normal speed nothing is clipped."""
    fast = run_tracking(models("sawyer"), "computed_torque", "circle", PlantOptions(rate=RATE), time_scale=0.05)
    assert fast.metrics["saturated_ticks"] > 0 and fast.metrics["max_position_error"] > 1e-2
    assert fast.summary()["controller_space"] == "joint"


@pytest.mark.parametrize("controller", ["computed_torque", "resolved_acceleration"])
def test_torque_controllers_settle_against_coulomb_friction(controller, models):
    """PUMA 560 declares Coulomb friction; compensating it from the desired joint velocity lets
    the arm settle (compensating from the measured velocity left ~4 mm and growing at rest).
    Measured at 250 Hz: max 0.28 mm, at the end 0.28 mm; bound 0.6 mm."""
    run = run_tracking(models("puma560"), controller, "line", PlantOptions(rate=250.0))
    m = run.metrics
    assert m["max_position_error"] < 0.6e-3, m
    assert m["final_position_error"] < 0.6e-3, m

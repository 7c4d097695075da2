"""The experiments: every controller on every trajectory, the servo course, the commands.

Tracking runs use a 250 Hz control loop (the commands default to 1 kHz) so that the whole
matrix stays fast; velocity controllers drive the default velocity-controlled arm (inner PI
loop of 10 Hz bandwidth at 1 kHz on the rigid-body plant). The bounds below hold at 250 Hz
and are about twice the largest error measured over the seven trajectories on sawyer and
line, circle and arbitrary on baxter_left and baxter_right.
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
    "computed_torque": (5e-5, 3e-4),              # 0.023 mm, 0.153 mrad
    "computed_torque_mls": (5e-5, 3e-4),          # 0.023 mm, 0.153 mrad
    "computed_torque_no_coriolis": (7e-4, 1.7e-3),  # 0.298 mm, 0.612 mrad (no Coriolis term)
    "pd_gravity": (1.2e-3, 5e-3),                 # 0.502 mm, 2.47 mrad (no feed-forward)
    "resolved_acceleration": (5e-5, 3e-4),        # 0.023 mm, 0.156 mrad
    "joint_velocity_pd": (3e-4, 1.5e-3),          # 0.147 mm, 0.734 mrad (inner velocity loop lag)
    "joint_velocity_ff": (7e-4, 5.5e-3),          # 0.351 mm, 2.67 mrad (open loop)
    "workspace_velocity": (3e-4, 1.6e-3),         # 0.156 mm, 0.774 mrad
}
FINAL = 5e-6  # final tip error of every run [m]; measured at most 0.84 um (open loop)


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


def test_every_controller_feels_an_unmodelled_payload(models):
    """Sawyer on the circle with sensor noise and an unmodelled 1 kg payload, velocity
    controllers on the inner PI velocity loop (10 Hz) of the rigid-body arm. Measured max /
    final tip errors at 250 Hz: torque controllers 8.2-8.4 / 7.9-8.1 mm (the payload's weight
    is not in their model and PD feedback leaves a steady sag); joint velocity PD 1.38 /
    0.015 mm and workspace velocity 1.45 / 0.015 mm (the outer feedback removes the sag the
    inner loop lets through while its integral builds up); open loop 2.09 / 1.70 mm: that
    sag is never recovered. Without the payload every controller is below 0.4 mm.
    Resolved acceleration's self-motion drifts 0.40 rad and is held by its posture term."""
    opts = PlantOptions(rate=RATE, payload=1.0, q_noise=1e-4, qd_noise=1e-3, seed=4)
    m = {r.controller: r.metrics for r in run_comparison(models("sawyer"), "circle", options=opts)}
    for name in CONTROLLERS:
        assert m[name]["max_position_error"] > 1e-3, name          # every controller feels it
    ff = m["joint_velocity_ff"]
    assert ff["final_position_error"] > 1e-3                     # the open loop never recovers
    for name in ("joint_velocity_pd", "workspace_velocity"):
        assert m[name]["max_position_error"] < ff["max_position_error"]
        assert m[name]["final_position_error"] < 1e-4
    for name in ("computed_torque", "computed_torque_mls", "computed_torque_no_coriolis", "pd_gravity",
                 "resolved_acceleration"):
        assert 5e-3 < m[name]["max_position_error"] < 2e-2
        assert m[name]["max_joint_error"] < 1.0  # resolved acceleration's self-motion stays bounded


def test_visual_servo_follows_the_marker_through_seven_segments(models):
    """Visual servoing at 100 Hz with a 30 Hz camera (one frame late, 0.5 mm noise).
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
    for name in ("task.png", "paths.png", "series.png", "arm.png", "demo.gif", "series.npz", "metrics.json"):
        assert (tmp_path / name).stat().st_size > 0
    with np.load(tmp_path / "series.npz") as series:
        assert {"joint/t", "joint/q", "task/pose", "task/torque"} <= set(series.files)
        assert series["task/q"].shape == (len(series["task/t"]), 2)
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert data["runs"]["task"]["max_line_deviation"] < 1e-3 < data["runs"]["joint"]["max_line_deviation"]
    assert "task space" in capsys.readouterr().out


def test_demo_without_control_and_terminal_names_the_flag(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=False))
    assert _main(["demo", "planar2", "--no-gif", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--control joint" in err and "--control task" in err
    assert not (tmp_path / "metrics.json").exists()


def test_demo_asks_on_a_terminal(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=True, text="1\n"))
    assert _main(["demo", "planar2", "--no-gif", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Select feedback signal\n1: Joint Space\n2: Task Space\n")
    assert (tmp_path / "joint.png").exists() and json.loads((tmp_path / "metrics.json").read_text())["control"] == "joint"
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=True, text="3\n2\n"))  # a wrong answer is asked again
    assert _main(["demo", "planar2", "--no-gif", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.count("Select feedback signal") == 2 and "please answer 1 or 2" in out
    assert json.loads((tmp_path / "metrics.json").read_text())["control"] == "task"
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=True, text="3\n"))     # then end of input: no answer
    assert _main(["demo", "planar2", "--no-gif", "--out", str(tmp_path)]) == 2
    assert "--control joint|task" in capsys.readouterr().err


def test_demo_reads_a_piped_answer(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=False, text="2\n"))
    assert _main(["demo", "planar2", "--no-gif", "--out", str(tmp_path)]) == 0
    assert json.loads((tmp_path / "metrics.json").read_text())["control"] == "task"
    monkeypatch.setattr(sys, "stdin", _Stdin(tty=False, text="3\n2\n"))  # piped: one chance only
    assert _main(["demo", "planar2", "--no-gif", "--out", str(tmp_path)]) == 2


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
    for name in ("comparison.png", "tip_errors.png", "torques.png", "table.md", "series.npz"):
        assert (tmp_path / "c" / name).stat().st_size > 0, name
    assert rows[0]["plant"]["rate"] == 100.0 and rows[0]["plant"]["velocity_loop"] == "arm"
    assert "100 Hz, velocity loop 10 Hz, no payload, exact model" in table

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


def test_track_command_options_reach_the_run(models, tmp_path, capsys):
    """--kp/--kv, --time-scale, --q0 and the plant options end up in the run and metrics.json."""
    models("planar2")
    out = tmp_path / "t"
    assert _main(["track", "planar2", "--controller", "joint_velocity_pd", "--trajectory", "quintic", "--rate", "100",
                  "--kp", "5,6", "--kv", "0.1", "--time-scale", "0.5", "--q0=-0.3,1.5", "--payload", "0.2",
                  "--model-error", "0.1", "--command-delay", "1", "--measurement-delay", "2", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["duration"] == pytest.approx(2.5 + 1.0)
    plant = m["plant"]
    assert (plant["payload"], plant["model_error"], plant["command_delay"], plant["measurement_delay"]) == (0.2, 0.1, 1, 2)
    assert plant["model_scale"] != 1.0
    with np.load(out / "series.npz") as series:
        np.testing.assert_allclose(series["joint_velocity_pd/q"][0], [-0.3, 1.5])
        assert series["joint_velocity_pd/torque"].shape == series["joint_velocity_pd/q"].shape
    assert "payload 0.2 kg" in capsys.readouterr().out


def test_gain_options_are_checked(models, tmp_path, capsys):
    import cli

    models("planar2")
    assert cli.main(["track", "planar2", "--controller", "joint_velocity_pd", "--trajectory", "quintic",
                     "--kp", "5,6,7", "--out", str(tmp_path)]) == 2
    assert "Kp: expected a scalar, a vector of 2" in capsys.readouterr().err
    assert cli.main(["track", "planar2", "--controller", "joint_velocity_pd", "--trajectory", "quintic",
                     "--kp", "fast", "--out", str(tmp_path)]) == 2
    assert "--kp: expected a number" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["servo", "planar2", "--camera-rate", "0"], "--camera-rate: must be > 0"),
    (["servo", "planar2", "--camera-rate", "nan"], "--camera-rate: must be > 0"),
    (["servo", "planar2", "--camera-rate", "-5"], "--camera-rate: must be > 0"),
    (["track", "planar2", "--rate", "1e12"], "--rate: must be > 0 and <= 100000"),
    (["track", "planar2", "--substeps", "100000000"], "--substeps: must be a whole number >= 1 and <= 1,000"),
    (["track", "planar2", "--substeps", "2.5"], "--substeps: expected a whole number"),
    (["track", "planar2", "--payload", "1e300"], "--payload: must be >= 0 and <= 10000"),
    (["track", "planar2", "--model-error", "1.5"], "--model-error: must be >= 0 and <= 0.9"),
    (["compare", "planar2", "--q-noise", "inf"], "--q-noise: must be >= 0"),
    (["track", "planar2", "--command-delay", "-1"], "--command-delay: must be a whole number >= 0"),
    (["track", "planar2", "--seed", "-1"], "--seed: must be a whole number >= 0"),
    (["track", "planar2", "--seed", "0.5"], "--seed: expected a whole number")])
def test_simulation_options_out_of_range_are_usage_errors(argv, message, capsys):
    """A rate of 0 divided by zero, nan reached int(), 1e12 asked for terabytes: each option of
    the simulated arm is a bounded number, and a value outside is argparse's one-line error."""
    with pytest.raises(SystemExit) as info:
        _main(argv)
    assert info.value.code == 2 and message in capsys.readouterr().err

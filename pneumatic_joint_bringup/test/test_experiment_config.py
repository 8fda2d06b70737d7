"""Controller gain overrides of an experiment: validated up front, the same for every mode."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import pytest

from pneumatic_joint_bringup.demo import main as demo_main
from pneumatic_joint_bringup.experiment import aborted_note, foreign_note, key_value, parse_args
from pneumatic_joint_bringup.experiment_config import ExperimentConfig, trial_entry
from pneumatic_joint_bringup.joint_config import joint_gains
from pneumatic_joint_bringup.stack import write_gains
from pneumatic_joint_control.joint_controller import ControllerGains, load_gains


@pytest.mark.parametrize("gains, message", [
    ({"kii": 0.0}, "unknown gain key"),
    ({"ki": -1.0}, "kp, ki and kd must be >= 0"),
    ({"kp": "stiff"}, "must be a finite number"),
    ({"kp": 0.0}, "kp must be > 0"),
    (["ki", 0.0], "gains must be a mapping"),
])
def test_bad_overrides_are_refused_with_the_key(gains, message):
    with pytest.raises(ValueError, match=message):
        ExperimentConfig(gains=gains)


def test_overrides_apply_on_the_joints_own_gains():
    config = ExperimentConfig(profile="hand_axis", law="feedback", gains={"ki": 0.0})
    hand = config.controller_gains("hand_axis")
    assert hand == dataclasses.replace(joint_gains("hand_axis"), ki=0.0)
    assert hand.kp != ControllerGains().kp  # the hand axis' kp, not the default joint's


def test_the_gains_file_of_the_nodes_reads_back_as_the_offline_gains(tmp_path):
    config = ExperimentConfig(profile="hand_axis", law="feedback", gains={"ki": 0.0, "kd": 0.1})
    path = write_gains(config, tmp_path)
    assert load_gains(path, "hand_axis") == config.controller_gains("hand_axis")
    other = write_gains(ExperimentConfig(profile="hand_axis", law="feedback",
                                         gains={"ki": 0.0}), tmp_path)
    assert other != path and load_gains(path, "hand_axis").kd == 0.1  # none overwritten
    # The nodes know only the built-in gains: the hand axis' own reach them through the file,
    # under its profile.
    hand = write_gains(ExperimentConfig(profile="hand_axis"), tmp_path)
    assert load_gains(hand, "hand_axis") == joint_gains("hand_axis") != ControllerGains()


def test_cli_gain_option():
    config, _ = parse_args(["--law", "p", "--gain", "ki=0", "--gain", "kd=0.8"])
    assert config.gains == {"ki": 0, "kd": 0.8}
    with pytest.raises(SystemExit):
        parse_args(["--gain", "ki"])


def test_demo_refuses_a_bad_gain_before_it_starts_anything(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        demo_main(["--gain", "kii=1", "--runs", str(tmp_path / "runs")])
    assert stop.value.code == 2
    assert "unknown gain key(s) ['kii']" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("argv, message", [
    (["--trajectory", "no_such_file.yaml"], "no_such_file.yaml"),
    (["--gains-file", "no_such_gains.yaml"], "no_such_gains.yaml"),
])
def test_the_demo_takes_the_trajectory_and_gains_files_it_is_given(tmp_path, capsys, argv,
                                                                  message):
    """--trajectory and --gains-file reach the demo's experiment: a missing file is named."""
    with pytest.raises(SystemExit) as stop:
        demo_main([*argv, "--runs", str(tmp_path / "runs")])
    assert stop.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("param, message", [
    ("gainz=1", "unknown ILC parameter(s) ['gainz']"),
    ("gain=3", "fails the convergence check"),  # the bound is named, not just "bad"
])
def test_demo_and_cli_refuse_a_bad_law_parameter_before_they_start_anything(
        tmp_path, capsys, param, message):
    with pytest.raises(SystemExit) as stop:
        demo_main(["--law-param", param, "--runs", str(tmp_path / "runs")])
    assert stop.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()
    with pytest.raises(ValueError, match="learning law"):  # in the config: nothing started
        parse_args(["--mode", "lockstep", "--law", "feedback", "--law-param", param])
    with pytest.raises(ValueError, match="learning law"):  # the node starts with it anyway
        ExperimentConfig(law="feedback", learning=False, law_params=dict([key_value(param)]))
    # the stiction-damped loop's law (README, Results) passes
    assert parse_args(["--law", "feedback", "--gain", "kd=3", "--gain", "pressure_gain=500",
                       "--law-param", "gain=0.5"])[0].law_params == {"gain": 0.5}


def test_watchdog_option_of_cli_and_demo(tmp_path, capsys):
    config, _ = parse_args(["--mode", "realtime", "--watchdog-ms", "100"])
    assert config.watchdog_timeout == pytest.approx(0.1)
    assert parse_args([])[0].watchdog_timeout is None  # the controller's default
    with pytest.raises(SystemExit) as stop:  # 0.5 ms: below the controller's 2 ms floor
        demo_main(["--mode", "realtime", "--watchdog-ms", "0.5", "--runs", str(tmp_path / "r")])
    assert stop.value.code == 2
    assert "watchdog_timeout must be within [0.002, 1.0], got 0.0005" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_whole_numbers_for_real_law_parameters_become_floats():
    """The ILC node declares q_cutoff_hz a double and refuses an integer; the offline law
    takes either: the config makes them agree (integers stay integers where declared so)."""
    config, _ = parse_args(["--law", "feedback", "--law-param", "q_cutoff_hz=20",
                            "--law-param", "delay=8", "--law-param", "gain=1"])
    assert config.law_params == {"q_cutoff_hz": 20.0, "delay": 8, "gain": 1.0}
    assert [type(v) for v in config.law_params.values()] == [float, int, float]


def test_an_aborted_run_is_named_with_where_to_look(tmp_path):
    assert aborted_note(20, 20, tmp_path) is None
    note = aborted_note(0, 20, tmp_path / "logs")
    assert "only 0 of 20 trials ran" in note and str(tmp_path / "logs") in note
    assert "--watchdog-ms" in note


def test_the_messages_constants_are_the_cores_strings():
    """The ROS-free cores speak the interfaces' constants without importing them."""
    from pneumatic_joint_control import sequencer, trajectory_request
    from pneumatic_joint_msgs.action import RunTrajectory as RunTrajectoryAction
    from pneumatic_joint_msgs.msg import TrialResult
    from pneumatic_joint_msgs.srv import RunTrajectory

    assert (TrialResult.TABLE_NONE, TrialResult.TABLE_MATCHED, TrialResult.TABLE_PREVIOUS) \
        == (sequencer.TABLE_NONE, sequencer.TABLE_MATCHED, sequencer.TABLE_PREVIOUS)
    presets = (trajectory_request.PRESET_REST_MOVE, trajectory_request.PRESET_SINE,
               trajectory_request.PRESET_WAYPOINTS)
    for interface in (RunTrajectory.Request, RunTrajectoryAction.Goal):
        constants = (interface.PRESET_REST_MOVE, interface.PRESET_SINE,
                     interface.PRESET_WAYPOINTS)
        assert constants == presets


def test_trials_that_saw_foreign_traffic_are_named_in_the_note():
    """A result's foreign_messages (messages without the stack's MAC its controller ignored)
    reach the trial's row only when there were some; the note names those trials."""
    def result(trial: int, foreign: int):
        return SimpleNamespace(trial=trial, e_max=0.01, e_rms=0.005, complete=True,
                               start_angle_error=0.0, start_velocity=0.0,
                               table_source="matched", foreign_messages=foreign)

    rows = [trial_entry(result(1, 0), 0.0), trial_entry(result(2, 17), 0.0)]
    assert "foreign_messages" not in rows[0] and rows[1]["foreign_messages"] == 17
    note = foreign_note(rows)
    assert note is not None and "trial 2 (17)" in note and "trial 1" not in note
    assert foreign_note(rows[:1]) is None

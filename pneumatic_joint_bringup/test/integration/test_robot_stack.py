"""A whole robot through three processes: plant, controller and ilc serving all its joints
(their parameter ``robot``)."""

from __future__ import annotations

import json
import math
import signal
from pathlib import Path

import pytest
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient

from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_bringup.report import cli as report_cli
from pneumatic_joint_bringup.report.bag_reader import load_trials_from_bag
from pneumatic_joint_bringup.stack import JointStack, StackClient, run_request, run_stack
from pneumatic_joint_msgs.action import RunTrajectory
from pneumatic_joint_msgs.msg import RunEvent, TrialSample
from pneumatic_joint_runtime.topic_qos import TRIAL_QOS

pytestmark = pytest.mark.integration

CONFIG = Path(__file__).resolve().parents[2] / "config"
WAVE = str(CONFIG / "trajectories" / "cobot6_wave.yaml")
SHORT = """\
name: short_pick_and_place
preset: waypoints
start: {angle_deg: 0.0, hold: 0.3}
segments:
  - {angle_deg: 40.0, move_time: 0.5, hold: 0.5}
  - {angle_deg: 0.0, move_time: 0.5, hold: 0.4}
"""


def test_six_joints_learn_in_lockstep_as_offline_and_persist_per_joint(ros_domain, tmp_path):
    """cobot6 (gravity on four of its joints): every joint's per-trial figures through DDS
    and three processes are the offline path's to 1e-9 rad, and every joint learns."""
    config = ExperimentConfig(mode="lockstep", robot="cobot6", trajectory=WAVE, trials=3)
    tables = tmp_path / "tables"
    tid, trials = run_stack(config, tmp_path / "logs", table_dir=tables, timeout=300,
                            bag=tmp_path / "bag")
    offline = run_offline(config)
    assert tid == offline["trajectory_id"]
    assert len(trials) == 3
    for joint, off in enumerate(offline["joints"]):
        ros = [trial[joint] for trial in trials]
        for r, o in zip(ros, off["trials"], strict=True):
            assert r["complete"] and o["complete"]
            for key in ("e_max_deg", "e_rms_deg", "start_error_deg"):
                assert abs(math.radians(r[key] - o[key])) < 1e-9, (off["name"], key, r, o)
        assert ros[2]["e_max_deg"] < 0.7 * ros[0]["e_max_deg"], off["name"]
        # Each joint's table, learned from trial 3, persisted under its own name.
        stored = json.loads((tables / off["name"] / f"{tid}.json").read_text())
        assert stored["trial"] == 4 and len(stored["history"]) == 3
        # The bag holds every joint's samples: read back per joint (rosbags), they give the
        # results' figures.
        recorded = load_trials_from_bag(tmp_path / "bag", joint=joint)
        assert [t.series.samples for t in recorded.trials] == [t.expected_samples
                                                              for t in recorded.trials]
        for t, r in zip(recorded.trials, ros, strict=True):
            assert t.series.e_max == pytest.approx(math.radians(r["e_max_deg"]), abs=1e-12)
    # The report command: one joint of the robot's bag; without a joint, the reason.
    assert report_cli.main(["--bag", str(tmp_path / "bag"), "--joint", "5", "--output",
                            str(tmp_path / "hand_roll")]) == 0
    assert (tmp_path / "hand_roll" / "fig7a_tracking.png").stat().st_size > 10_000
    assert report_cli.main(["--bag", str(tmp_path / "bag"), "--output",
                            str(tmp_path / "none")]) == 2


def test_a_robot_of_one_joint_is_the_single_joint(ros_domain, tmp_path):
    """The nodes serving a robot description of one joint give the numbers of the joint its
    parameters describe, to the bit."""
    robot_file = tmp_path / "one.yaml"
    robot_file.write_text("name: one\njoints:\n  - {name: joint, profile: default_joint}\n")
    trajectory = tmp_path / "short.yaml"
    trajectory.write_text(SHORT)
    config = ExperimentConfig(mode="lockstep", robot=str(robot_file),
                              trajectory=str(trajectory), trials=3)
    tid, trials = run_stack(config, tmp_path / "logs", table_dir=tmp_path / "tables",
                            timeout=300)
    single = run_offline(ExperimentConfig(trajectory=str(trajectory), trials=3))
    assert tid == single["trajectory_id"]
    for (ros,), off in zip(trials, single["joints"][0]["trials"], strict=True):
        for key in ("e_max_deg", "e_rms_deg", "start_error_deg", "complete", "table_source"):
            assert ros[key] == off[key], (key, ros, off)
    # Its table is where every robot's ILC keeps a joint's: under the joint's name.
    assert (tmp_path / "tables" / "joint" / f"{tid}.json").is_file()


@pytest.mark.serial
def test_six_joints_learn_in_realtime(ros_domain, tmp_path):
    """cobot6 at 1 kHz wall clock: every joint's error falls over 4 trials."""
    config = ExperimentConfig(mode="realtime", robot="cobot6", trajectory=WAVE, trials=4)
    _, trials = run_stack(config, tmp_path / "logs", table_dir=tmp_path / "tables",
                          timeout=300)
    assert len(trials) == 4
    for joint in range(6):
        assert trials[-1][joint]["e_max_deg"] < 0.5 * trials[0][joint]["e_max_deg"], joint


@pytest.mark.serial
def test_a_robot_plant_gone_in_realtime_trips_the_watchdog_and_nothing_is_learned(
        ros_context, tmp_path):
    """The plant of a robot is killed in trial 1 of a realtime learning run: the controller's
    watchdog aborts the run, the trial is not learned from, the tables stay unwritten."""
    tables = tmp_path / "tables"
    stack = JointStack(ExperimentConfig(mode="realtime", robot="cobot6", trajectory=WAVE),
                       tmp_path / "logs", table_dir=tables)
    client = StackClient(ros_context)
    try:
        client.wait_ready(check=stack.check_running)
        # The samples' subscription is matched before the run starts: one matched later
        # would first see a later trial of the 3 s ones.
        samples: list = []
        subscription = client.node.create_subscription(
            TrialSample, "trial_sample", samples.append, TRIAL_QOS)
        client.spin_until(lambda: subscription.get_publisher_count() > 0, 30,
                          "the controller's samples matched", stack.check_running)
        request = run_request(ExperimentConfig(robot="cobot6", trajectory=WAVE, trials=3))
        response = client.start_run(request, check=stack.check_running)
        assert response.accepted, response.message
        client.spin_until(lambda: any(s.k_first > 300 for s in samples), 30, "trial 1 under way",
                          stack.check_running)
        assert samples[-1].trial == 1, "the plant must be killed in trial 1"
        plant = next(p for p in stack.processes if p.name == "plant")
        assert plant.stop(signal.SIGKILL) == -signal.SIGKILL
        client.spin_until(lambda: any(e.event == RunEvent.ABORTED for e in client.events), 10,
                          "the watchdog's abort")
        client.spin_until(lambda: any(not r.complete for r in client.results), 5,
                          "the cut trial's result")
    finally:
        client.destroy()
        codes = stack.stop()
    assert codes["controller"] == 0 and codes["ilc"] == 0, codes
    aborted = next(e for e in client.events if e.event == RunEvent.ABORTED)
    assert "watchdog" in aborted.message
    assert [r.trial for r in client.results] == [1]  # no trial before the cut one
    cut = client.results[-1]
    assert not cut.complete and "watchdog" in cut.abort_reason
    ilc = next(p for p in stack.processes if p.name == "ilc").output()
    assert "trial 1 not learned from" in ilc
    assert not any(tables.rglob("*.json"))


def test_the_robot_controller_runs_goals_with_per_joint_tolerances(ros_context, tmp_path):
    """The run_trajectory action of a robot's controller: every joint's results as feedback
    and result, a tolerance per joint judged on each, a tolerance of the wrong size rejected."""
    robot_file = tmp_path / "two.yaml"
    robot_file.write_text("name: two\njoints:\n  - {name: a, profile: default_joint}\n"
                          "  - {name: b, profile: default_joint}\n")
    stack = JointStack(ExperimentConfig(mode="lockstep", robot=str(robot_file), rest_time=0.3),
                       tmp_path / "logs", ilc=False)
    client = StackClient(ros_context, key_file=stack.key_file)
    action = ActionClient(client.node, RunTrajectory, "run_trajectory")
    try:
        client.wait_ready(ilc=False, check=stack.check_running)
        assert action.wait_for_server(timeout_sec=30)

        def goal(goal_tolerance):
            return RunTrajectory.Goal(preset="rest_move", repetitions=2,
                                      parameters=[0.4, 0.3, 0.0, 0.4, 0.4],
                                      goal_tolerance=goal_tolerance)

        sent = action.send_goal_async(goal([0.1, 0.2, 0.3]))  # three values for two joints
        client.spin_until(sent.done, 30, "the goal's answer")
        assert not sent.result().accepted
        sent = action.send_goal_async(goal([1.0, 1e-9]))  # joint b's bound cannot be met
        client.spin_until(sent.done, 30, "the goal's answer")
        done = sent.result().get_result_async()
        client.spin_until(done.done, 120, "the goal's result", stack.check_running)
        assert done.result().status == GoalStatus.STATUS_ABORTED
        result = done.result().result
        assert result.error_code == RunTrajectory.Result.GOAL_TOLERANCE_VIOLATED
        assert "joint 1" in result.error_string
        assert [list(t.name) for t in result.trials] == [["a", "b"], ["a", "b"]]
        published = [r for r in client.results if r.trajectory_id == result.trajectory_id]
        assert [list(r.e_max) for r in published] == [list(t.e_max) for t in result.trials]
    finally:
        action.destroy()
        client.destroy()
        assert all(code == 0 for code in stack.stop().values())

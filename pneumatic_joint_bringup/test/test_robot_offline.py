"""The offline path of a robot: every joint learns; a robot of one joint is the single joint."""

from __future__ import annotations

import json
from pathlib import Path

from pneumatic_joint_bringup import experiment, robot_suite
from pneumatic_joint_bringup.experiment_config import ExperimentConfig
from pneumatic_joint_bringup.offline import run_offline
from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_description.robot import GravityLoad, Robot, RobotJoint

SHORT = """\
name: short
preset: waypoints
start: {angle_deg: 0.0, hold: 0.2}
segments:
  - {angle_deg: 30.0, move_time: 0.4, hold: 0.3}
"""


def test_a_robot_of_one_joint_gives_the_single_joints_numbers(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(SHORT)
    config = ExperimentConfig(trajectory=str(path), trials=4)
    robot = Robot("one", (RobotJoint("joint", load_profile("default_joint")),))
    single = run_offline(config)
    together = run_offline(config, robot=robot)
    assert together["trajectory_id"] == single["trajectory_id"]
    for a, b in zip(together["joints"][0]["trials"], single["joints"][0]["trials"], strict=True):
        assert {k: v for k, v in a.items() if k != "elapsed_s"} == \
            {k: v for k, v in b.items() if k != "elapsed_s"}


def test_two_joints_with_a_load_learn_together(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_text("name: pair\njoints:\n"
                    "  - {name: shoulder, profile: default_joint, load: {mass: 0.6, length: "
                    "0.25}}\n  - {name: hand, profile: hand_axis}\n")
    trajectory = tmp_path / "pair_moves.yaml"
    section = "\n".join("    " + line for line in SHORT.splitlines()[1:])
    trajectory.write_text(f"joints:\n  shoulder:\n{section}\n  hand:\n{section}\n")
    config = ExperimentConfig(robot=str(path), trajectory=str(trajectory), trials=6)
    robot = config.joint_robot()
    assert robot.joints[0].load == GravityLoad(0.6, 0.25, 0.0)
    result = run_offline(config)
    for joint in result["joints"]:
        trials = joint["trials"]
        assert all(t["complete"] for t in trials)
        assert trials[-1]["e_max_deg"] < 0.5 * trials[0]["e_max_deg"], joint["name"]


def test_the_readmes_robot_block_and_robot_md_are_rendered_from_robot_json():
    root = Path(__file__).resolve().parents[2]
    runs = json.loads((root / "docs" / "results" / "robot.json").read_text())["runs"]
    assert robot_suite.readme_block(runs) in (root / "README.md").read_text()
    assert (root / "docs" / "results" / "robot.md").read_text() == robot_suite.markdown(runs)
    # Every joint of the committed run, on every case, learned from every trial it ran.
    assert {case["case"] for case in runs} == set(robot_suite.CASES)
    for case in runs:
        assert all(j["robot"]["complete"] == case["trials"] for j in case["joints"])


def test_the_robot_suites_figures_are_those_of_a_run_now():
    """One case of the committed robot suite, the robot's run again: its figures to 1e-9°."""
    root = Path(__file__).resolve().parents[2]
    runs = json.loads((root / "docs" / "results" / "robot.json").read_text())["runs"]
    committed = next(r for r in runs if r["case"] == "trajectories/cobot6_wave.yaml")
    now = robot_suite.robot_figures(committed["robot"], committed["case"], committed["trials"])
    for figures, joint in zip(now, committed["joints"], strict=True):
        for key in ("e_max_first_deg", "e_max_last_deg"):
            assert abs(figures[key] - joint["robot"][key]) < 1e-9, (joint["joint"], key)


def test_the_experiment_command_runs_a_robot_offline(tmp_path):
    trajectory = tmp_path / "short.yaml"
    trajectory.write_text(SHORT)
    robot = tmp_path / "one.yaml"
    robot.write_text("name: one\njoints:\n  - {name: wrist, profile: hand_axis}\n")
    output = tmp_path / "report.json"
    assert experiment.main(["--robot", str(robot), "--trajectory", str(trajectory),
                            "--trials", "2", "--output", str(output)]) == 0
    document = json.loads(output.read_text())
    assert document["robot"] == "one" and [j["name"] for j in document["joints"]] == ["wrist"]
    assert len(document["joints"][0]["trials"]) == 2
    assert experiment.main(["--robot", str(tmp_path / "missing.yaml"), "--trials", "2"]) == 2

"""Every YAML file and text the stack reads goes through the one bounded loader.

A "billion laughs" document (nested aliases), a FIFO under a file's name and a file over the
size bound are refused by each reader with its own error, naming the reason, and at once.
"""

import os

import pytest

from pneumatic_joint_bringup.suite import load_suite
from pneumatic_joint_control.joint_controller import GainsError, load_gains
from pneumatic_joint_control.robot_trajectory import load_robot_trajectory_file
from pneumatic_joint_control.trajectory import TrajectoryError
from pneumatic_joint_control.trajectory_file import load_trajectory_file, parse_trajectory_text
from pneumatic_joint_description.bounded_input import MAX_YAML_BYTES
from pneumatic_joint_description.profile import ProfileError, load_profile
from pneumatic_joint_description.robot import RobotError, load_robot
from pneumatic_joint_ilc.law_tuning import TuningError, joint_law_defaults
from pneumatic_joint_runtime.parameter_schema import SchemaError, load_schema

#: 428 bytes: 9 levels of 9 aliases (9^9 strings once expanded), as a top-level mapping.
BOMB = "a0: &a0 [lol]\n" + "".join(
    f"a{i}: &a{i} [{','.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 10))

READERS = {
    "joint profile": (load_profile, ProfileError),
    "robot": (load_robot, RobotError),
    "gains": (load_gains, GainsError),
    "law tuning": (lambda path: joint_law_defaults("default_joint", "p", path), TuningError),
    "parameter schema": (load_schema, SchemaError),
    "suite": (load_suite, ValueError),
    "trajectory file": (load_trajectory_file, TrajectoryError),
    "robot trajectory file": (lambda path: load_robot_trajectory_file(
        path, load_robot("cobot6"), 1e-3, 60.0), TrajectoryError),
}


@pytest.mark.parametrize("kind", sorted(READERS))
def test_a_billion_laughs_file_is_refused_by_every_reader(tmp_path, kind):
    read, error = READERS[kind]
    path = tmp_path / "bomb.yaml"
    path.write_text(BOMB)
    with pytest.raises(error, match=r"an anchor .* aliases and anchors are not read"):
        read(path)


@pytest.mark.timeout(60)  # a FIFO opened for reading blocks until a writer comes: never here
@pytest.mark.parametrize("kind", sorted(READERS))
def test_a_fifo_is_refused_by_every_reader_without_blocking(tmp_path, kind):
    read, error = READERS[kind]
    os.mkfifo(tmp_path / "fifo.yaml")
    with pytest.raises(error, match=r"is not a regular file \(a FIFO\)"):
        read(tmp_path / "fifo.yaml")


@pytest.mark.parametrize("kind", sorted(READERS))
def test_a_file_over_the_size_bound_is_refused_by_every_reader(tmp_path, kind):
    read, error = READERS[kind]
    path = tmp_path / "huge.yaml"
    path.write_text("#" * (MAX_YAML_BYTES + 1))
    with pytest.raises(error, match=f"more than {MAX_YAML_BYTES}"):
        read(path)


def test_a_definition_of_nested_aliases_is_refused_before_it_is_expanded():
    assert len(BOMB) < 450
    with pytest.raises(TrajectoryError, match="trajectory definition: an anchor"):
        parse_trajectory_text(BOMB)
    name_bomb = "preset: sine\nfrequency: 1\ncycles: 2\namplitude: 0.1\nname: " + BOMB.replace(
        "\n", ", ").replace("a0: ", "{a0: ", 1).rstrip(", ") + "}\n"
    with pytest.raises(TrajectoryError, match="aliases and anchors are not read"):
        parse_trajectory_text(name_bomb)

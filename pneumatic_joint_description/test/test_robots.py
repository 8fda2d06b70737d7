"""Robot descriptions: the shipped cobot6, the one-joint robot, and what a bad file gets."""

import math
import os

import pytest
import yaml

from pneumatic_joint_description.profile import default_profile, load_profile
from pneumatic_joint_description.robot import (
    GRAVITY,
    MAX_JOINT_NAME,
    MAX_LOAD_SHARE,
    GravityLoad,
    RobotError,
    load_robot,
    robot_from_dict,
    single_joint_robot,
)


def test_cobot6_has_six_named_joints_the_hand_axes_last_and_loads_they_can_carry():
    robot = load_robot("cobot6")
    assert robot.joint_names == ["base_yaw", "shoulder_pitch", "elbow_pitch", "wrist_pitch",
                                 "hand_pitch", "hand_roll"]
    assert [j.profile.name for j in robot.joints] == ["default_joint"] * 4 + ["hand_axis"] * 2
    assert robot.joints[0].load is None and robot.joints[5].load is None  # vertical, own axis
    for joint in robot.joints:
        if joint.load is not None:
            assert 0 < joint.load.peak <= MAX_LOAD_SHARE * joint.profile.max_torque
    shoulder = robot.joints[1].load
    assert shoulder.peak == pytest.approx(0.6 * GRAVITY * 0.25)
    assert robot.joints[2].load.offset == pytest.approx(math.radians(20.0))


def test_a_gravity_load_is_minus_mgl_sin_of_the_link_angle():
    load = GravityLoad(mass=2.0, length=0.5, offset=0.3)
    assert load.torque(-0.3) == pytest.approx(0.0)
    assert load.torque(math.pi / 2 - 0.3) == pytest.approx(-2.0 * GRAVITY * 0.5)
    assert load.torque(-math.pi / 2 - 0.3) == pytest.approx(2.0 * GRAVITY * 0.5)


def test_a_single_joint_is_a_robot_of_one_joint_without_a_load():
    robot = single_joint_robot(default_profile())
    assert robot.joint_names == ["joint"] and robot.joints[0].load is None
    assert robot.joints[0].profile == load_profile("default_joint")


def joint(name="a", profile="default_joint", **extra) -> dict:
    return {"name": name, "profile": profile, **extra}


@pytest.mark.parametrize(("data", "reason"), [
    ([], "mapping of 'name' and 'joints'"),
    ({"name": "r", "joints": []}, "non-empty list"),
    ({"name": "r", "joints": [joint(), joint()]}, "unique"),
    ({"name": "r", "joints": [joint(name="1st")]}, "is not a name"),
    ({"name": "r", "joints": [joint(profile="no_such_joint")]}, "no joint profile"),
    ({"name": "r", "joints": [joint(colour="red")]}, "optional 'load'"),
    ({"name": "r", "joints": [joint(load={"mass": 1.0})]}, "'mass' (kg), 'length' (m)"),
    ({"name": "r", "joints": [joint(load={"mass": -1.0, "length": 0.1})]}, "> 0"),
    ({"name": "r", "joints": [joint(load={"mass": float("nan"), "length": 0.1})]}, "finite"),
    # 10 kg at 0.2 m: 19.6 N m on a 6 N m drive.
    ({"name": "r", "joints": [joint(load={"mass": 10.0, "length": 0.2})]}, "could not move"),
])
def test_a_bad_robot_is_refused_with_the_reason(data, reason):
    with pytest.raises(RobotError, match=reason.replace("(", r"\(").replace(")", r"\)")):
        robot_from_dict(data)


def test_a_robot_file_is_read_by_path_and_an_unknown_name_lists_the_known(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump({"name": "arm", "joints": [joint("j1"), joint("j2")]}))
    assert load_robot(str(path)).joint_names == ["j1", "j2"]
    with pytest.raises(RobotError, match="cobot6"):
        load_robot("no_such_robot")


def test_a_joint_name_longer_than_a_file_name_is_refused_at_load(tmp_path):
    longest, over = "j" * MAX_JOINT_NAME, "j" * (MAX_JOINT_NAME + 1)
    assert os.pathconf(tmp_path, "PC_NAME_MAX") >= MAX_JOINT_NAME  # it names a directory
    assert robot_from_dict({"name": "r", "joints": [joint(longest)]}).joint_names == [longest]
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump({"name": "arm", "joints": [joint("a"), joint("j" * 300)]}))
    with pytest.raises(RobotError, match=f"joint 2: joint name j{{40}}... \\(300 characters\\) "
                                         f"has 300 characters, more than {MAX_JOINT_NAME}"):
        load_robot(str(path))
    with pytest.raises(RobotError, match="more than"):
        robot_from_dict({"name": "r", "joints": [joint(over)]})

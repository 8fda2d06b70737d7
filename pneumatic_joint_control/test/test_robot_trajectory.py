"""Robot trajectories: the file with a section per joint, the common time base, requests."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pneumatic_joint_control import robot_trajectory
from pneumatic_joint_control.robot_trajectory import (
    RobotTrajectory,
    load_robot_trajectory_file,
    robot_trajectory_from_mapping,
    robot_trajectory_of_request,
)
from pneumatic_joint_control.trajectory import TrajectoryError
from pneumatic_joint_control.trajectory_generators import DEFAULT_REST_MOVE, rest_move
from pneumatic_joint_control.trial_cycle import hold_to
from pneumatic_joint_description.profile import default_profile
from pneumatic_joint_description.robot import load_robot, single_joint_robot

DT = 1e-3
PROFILE = default_profile()
ROOT = Path(__file__).resolve().parents[2]
SUITE = ROOT / "pneumatic_joint_bringup" / "trajectories"
WAVE = ROOT / "pneumatic_joint_bringup" / "config" / "trajectories" / "cobot6_wave.yaml"
COBOT = load_robot("cobot6")
ONE = single_joint_robot(PROFILE, "joint")


def _point(t, positions, velocities=()):
    stamp = SimpleNamespace(sec=int(t), nanosec=round((t % 1) * 1e9))
    return SimpleNamespace(positions=list(positions), velocities=list(velocities),
                           time_from_start=stamp)


def _request(points=(), names=(), definition="", preset="", parameters=()):
    return SimpleNamespace(joint_trajectory=SimpleNamespace(points=list(points),
                                                            joint_names=list(names)),
                           definition=definition, preset=preset, parameters=list(parameters),
                           waypoint_times=[], waypoint_angles=[], repetitions=1,
                           learning=False)


def _move(angle_deg, move_time=0.5, hold=0.2):
    return {"preset": "rest_move", "move_time": move_time,
            "plateaus": [{"hold": hold, "angle_deg": 0}, {"hold": hold, "angle_deg": angle_deg},
                         {"hold": hold, "angle_deg": 0}]}


def _cobot_file(**sections):
    """A cobot6 file: a small move for each joint, ``sections`` replacing some."""
    moves = {name: _move(10 + 5 * i) for i, name in enumerate(COBOT.joint_names)}
    return {"joints": {**moves, **sections}}


def _joint(robot, name):
    """The trajectory of joint ``name`` of robot trajectory ``robot``."""
    return robot.joints[robot.joint_names.index(name)]


def _same(traj, other):
    assert traj.trajectory_id == other.trajectory_id
    for key in ("angle", "velocity", "acceleration", "jerk"):
        np.testing.assert_array_equal(getattr(traj, key), getattr(other, key))


@pytest.mark.parametrize(("request_", "reason"), [
    (_request(), "names no trajectory"),
    (_request(names=["joint"]), "names joints but has no points")])
def test_a_request_must_say_what_to_run(request_, reason):
    """No default behind an empty request (an empty action goal ran the default move)."""
    with pytest.raises(TrajectoryError, match=reason):
        robot_trajectory_of_request(request_, ONE, DT, 60.0)


def test_a_one_joint_robot_takes_a_robot_file_too():
    text = "name: mine\njoints:\n  joint: {preset: rest_move}\n"
    robot = robot_trajectory_of_request(_request(definition=text), ONE, DT, 60.0)
    assert robot.name == "mine"
    single = robot_trajectory_of_request(_request(definition="preset: rest_move\n"), ONE, DT,
                                         60.0)
    _same(robot.joints[0], single.joints[0])
    assert single.name == single.joints[0].name == "trajectory"  # a single file's default
    assert robot.trajectory_id == DEFAULT_REST_MOVE.trajectory_id  # the one joint's own id
    with pytest.raises(TrajectoryError, match=r"joint 'joint': .*unknown key"):
        robot_trajectory_from_mapping({"preset": "sine", "speed": 1}, ONE, DT, 60.0)


def test_a_cobot_file_puts_every_joint_on_one_time_base():
    data = _cobot_file(elbow_pitch=_move(-40, move_time=1.0, hold=0.5))
    robot = robot_trajectory_from_mapping(data, COBOT, DT, 60.0)
    assert robot.name == "cobot6" and robot.joint_names == tuple(COBOT.joint_names)
    elbow = _joint(robot, "elbow_pitch")
    _same(elbow, rest_move([(0.5, 0.0), (0.5, math.radians(-40)), (0.5, 0.0)], 1.0, DT))
    assert robot.samples == elbow.samples == round(3.5 / DT) + 1
    assert robot.duration == pytest.approx(3.5)
    base = _joint(robot, "base_yaw")
    own = rest_move([(0.2, 0.0), (0.2, math.radians(10)), (0.2, 0.0)], 0.5, DT)
    n = own.samples
    for key in ("angle", "velocity", "acceleration", "jerk"):  # its own motion, then a hold
        np.testing.assert_array_equal(getattr(base, key)[:n], getattr(own, key))
    assert np.all(base.angle[n:] == own.end_angle)
    for key in ("velocity", "acceleration", "jerk"):
        assert not np.any(getattr(base, key)[n:])
    assert base.tracked_samples is None


def test_each_joint_is_validated_against_its_own_profile():
    fast = _move(90, move_time=0.2)  # 1.57 rad in 0.2 s: 17 rad/s, over every profile's 6
    with pytest.raises(TrajectoryError, match=r"joint 'hand_pitch'.*over the limit.*hand_axis"):
        robot_trajectory_from_mapping(_cobot_file(hand_pitch=fast), COBOT, DT, 60.0)
    long = _move(10, move_time=1.0, hold=3.0)
    with pytest.raises(TrajectoryError, match=r"joint 'wrist_pitch'.*longer than"):
        robot_trajectory_from_mapping(_cobot_file(wrist_pitch=long), COBOT, DT, 10.0)
    with pytest.raises(TrajectoryError, match=r"joint 'base_yaw'.*unknown key"):
        robot_trajectory_from_mapping(_cobot_file(base_yaw={"preset": "sine", "speed": 1}),
                                      COBOT, DT, 60.0)


def test_a_missing_or_unknown_joint_is_refused():
    data = _cobot_file()
    del data["joints"]["elbow_pitch"]
    with pytest.raises(TrajectoryError, match=r"\['elbow_pitch'\].*no section"):
        robot_trajectory_from_mapping(data, COBOT, DT, 60.0)
    with pytest.raises(TrajectoryError, match=r"\['knee'\] are no joints of robot 'cobot6'"):
        robot_trajectory_from_mapping(_cobot_file(knee=_move(5)), COBOT, DT, 60.0)
    for bad in ([1, 2], {"joints": []}, {"joints": {}, "speed": 2}, {"name": "x"}):
        with pytest.raises(TrajectoryError, match="joints"):
            robot_trajectory_from_mapping(bad, COBOT, DT, 60.0)
    with pytest.raises(TrajectoryError, match="not valid YAML"):
        robot_trajectory_of_request(_request(definition="joints: [unclosed\n"), COBOT, DT, 60.0)


def test_padding_holds_the_end_at_rest_and_leaves_the_longest_alone():
    short = rest_move([(0.1, 0.0), (0.1, 0.3)], 0.3, DT, name="short")
    longest = rest_move([(0.2, 0.0), (0.3, -0.2), (0.2, 0.0)], 0.4, DT)
    padded, same = (hold_to(traj, longest.samples) for traj in (short, longest))
    assert same is longest
    assert padded.samples == longest.samples and padded.name == "short"
    assert padded.tracked_samples is None
    np.testing.assert_array_equal(padded.angle[:short.samples], short.angle)
    assert np.all(padded.angle[short.samples:] == 0.3)
    assert not np.any(padded.velocity[short.samples:])
    assert not np.any(padded.acceleration[short.samples:])
    assert not np.any(padded.jerk[short.samples:])
    assert hold_to(short, short.samples) is short
    with pytest.raises(ValueError, match="more than"):
        hold_to(longest, short.samples)


def test_a_robot_trajectory_needs_one_time_base():
    a = rest_move([(0.1, 0.0), (0.1, 0.3)], 0.3, DT)
    b = rest_move([(0.2, 0.0), (0.2, 0.3)], 0.3, DT)
    with pytest.raises(TrajectoryError, match="sample count"):
        RobotTrajectory("x", ("a", "b"), (a, b))
    with pytest.raises(TrajectoryError, match="sample period"):
        RobotTrajectory("x", ("a", "b"), (a, rest_move([(0.1, 0.0), (0.1, 0.3)], 0.3, 2e-3)))
    with pytest.raises(TrajectoryError, match="one trajectory per joint"):
        RobotTrajectory("x", ("a", "b"), (a,))
    with pytest.raises(TrajectoryError, match="one trajectory per joint"):
        RobotTrajectory("x", (), ())
    with pytest.raises(TrajectoryError, match="repeat"):
        RobotTrajectory("x", ("a", "a"), (a, a))
    common = (hold_to(a, b.samples), b)
    both = RobotTrajectory("x", ("a", "b"), common)
    swapped = RobotTrajectory("x", ("b", "a"), common)
    assert len(both.trajectory_id) == 16 and both.trajectory_id != swapped.trajectory_id
    assert both.trajectory_id not in (a.trajectory_id, b.trajectory_id)


def test_joint_trajectory_columns_map_to_the_robots_order():
    names = list(reversed(COBOT.joint_names))
    angles = [0.05 * (i + 1) for i in range(len(names))]
    points = [_point(0.0, [0.0] * 6), _point(1.0, angles), _point(2.0, [0.0] * 6)]
    robot = robot_trajectory_of_request(_request(points, names), COBOT, DT, 60.0)
    assert robot.joint_names == tuple(COBOT.joint_names)
    for name, angle in zip(names, angles, strict=True):
        assert _joint(robot, name).angle[1000] == pytest.approx(angle)
    assert robot.samples == 2001


@pytest.mark.parametrize("names, points, match", [
    (["base_yaw"], [[0.0], [0.1]], "names joints"),
    ([], [[0.0] * 6, [0.1] * 6], "names joints"),
    ([*COBOT.joint_names[:5], "base_yaw"], [[0.0] * 6, [0.1] * 6], "names joints"),
    ([*COBOT.joint_names, "knee"], [[0.0] * 7, [0.1] * 7], "names joints"),
    (COBOT.joint_names, [[0.0] * 6, [0.1] * 5],
     r"point 1 must have one position per joint of \[.*\] \(6\)"),
])
def test_mismatched_joint_trajectories_are_refused(names, points, match):
    request = _request([_point(float(i), p) for i, p in enumerate(points)], names)
    with pytest.raises(TrajectoryError, match=match):
        robot_trajectory_of_request(request, COBOT, DT, 60.0)


def test_joint_trajectory_velocities_for_all_joints_or_none():
    still = [0.0] * 6
    some = _request([_point(0.0, still, still), _point(1.0, still, [0.0] * 3)],
                    COBOT.joint_names)
    with pytest.raises(TrajectoryError, match="one velocity per joint or none"):
        robot_trajectory_of_request(some, COBOT, DT, 60.0)
    mixed = _request([_point(0.0, still, still), _point(1.0, still)], COBOT.joint_names)
    with pytest.raises(TrajectoryError, match="velocities for every point"):
        robot_trajectory_of_request(mixed, COBOT, DT, 60.0)
    fast = _request([_point(0.0, still), _point(0.1, [0.0] * 4 + [1.5, 0.0]),
                     _point(0.2, still)], COBOT.joint_names)
    with pytest.raises(TrajectoryError, match=r"joint 'hand_pitch'.*over the limit"):
        robot_trajectory_of_request(fast, COBOT, DT, 60.0)


def test_a_cobot_request_by_preset_or_definition():
    robot = robot_trajectory_of_request(_request(preset="sine", parameters=[0.3, 1.0, 2.0]),
                                        COBOT, DT, 60.0)
    ids = {traj.trajectory_id for traj in robot.joints}
    assert len(robot.joints) == 6 and len(ids) == 1
    by_text = robot_trajectory_of_request(_request(definition=WAVE.read_text()), COBOT, DT, 60.0)
    assert by_text.trajectory_id == load_robot_trajectory_file(WAVE, COBOT, DT,
                                                               60.0).trajectory_id
    with pytest.raises(TrajectoryError, match="one of"):
        robot_trajectory_of_request(_request(definition=WAVE.read_text(), preset="sine"), COBOT,
                                    DT, 60.0)
    with pytest.raises(TrajectoryError, match="mapping of 'joints'"):  # a single joint's file
        robot_trajectory_of_request(_request(definition="preset: rest_move\n"), COBOT, DT, 60.0)
    with pytest.raises(TrajectoryError, match="more than"):
        robot_trajectory_of_request(_request(definition="#" * 1_000_001), COBOT, DT, 60.0)


def test_the_shipped_cobot6_wave_loads():
    robot = load_robot_trajectory_file(WAVE, COBOT, DT, 60.0)
    assert robot.name == "cobot6_wave" and robot.joint_names == tuple(COBOT.joint_names)
    assert robot.duration <= 3.0 + 1e-9
    angles = {name: np.max(np.abs(_joint(robot, name).angle)) for name in robot.joint_names}
    assert len({round(a, 6) for a in angles.values()}) == len(angles)  # amplitudes differ
    for traj in robot.joints:  # rest to rest, back where it started
        assert traj.start_angle == traj.end_angle == 0.0


def test_unreadable_or_bad_robot_files_name_the_file(tmp_path):
    with pytest.raises(TrajectoryError, match="cannot read"):
        load_robot_trajectory_file(tmp_path / "missing.yaml", COBOT, DT, 60.0)
    bad = tmp_path / "bad.yaml"
    bad.write_text("joints: {}\n")
    with pytest.raises(TrajectoryError, match=r"bad\.yaml.*no section"):
        load_robot_trajectory_file(bad, COBOT, DT, 60.0)


def test_a_robot_joint_trajectory_longer_than_allowed_is_refused_before_it_is_built(
        monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("built before its duration was checked")

    monkeypatch.setattr(robot_trajectory, "from_joint_trajectory", never)
    points = [_point(600.0 * i / 9_999, [0.0] * len(COBOT.joints)) for i in range(10_000)]
    with pytest.raises(TrajectoryError, match="joint_trajectory lasts 600 s, longer than the "
                                              "allowed 60 s"):
        robot_trajectory_of_request(_request(points, COBOT.joint_names), COBOT, DT, 60.0)


def test_a_robot_trajectory_name_is_bounded():
    with pytest.raises(TrajectoryError, match="'name' has 101 characters, more than 100"):
        robot_trajectory_from_mapping({"name": "n" * 101, **_cobot_file()}, COBOT, DT, 60.0)

"""The trajectory file format, JointTrajectory points and the RunTrajectory request."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pneumatic_joint_control import robot_trajectory
from pneumatic_joint_control.robot_trajectory import robot_trajectory_of_request
from pneumatic_joint_control.trajectory import MAX_POINTS, TrajectoryError, validate
from pneumatic_joint_control.trajectory_file import load_trajectory_file, parse_trajectory_text
from pneumatic_joint_control.trajectory_generators import (
    _HERMITE,
    DEFAULT_REST_MOVE,
    from_joint_trajectory,
    rest_move,
    sine,
)
from pneumatic_joint_control.trajectory_request import from_request
from pneumatic_joint_description.profile import default_profile
from pneumatic_joint_description.robot import single_joint_robot

DT = 1e-3
PROFILE = default_profile()
SUITE = Path(__file__).resolve().parents[2] / "pneumatic_joint_bringup" / "trajectories"


def test_waypoints_file_is_the_rest_move_it_describes(tmp_path):
    path = tmp_path / "pick.yaml"
    path.write_text("preset: waypoints\nstart: {angle_deg: 5, hold: 0.3}\nsegments:\n"
                    "  - {angle_deg: 45, move_time: 0.7, hold: 0.8}\n"
                    "  - {angle: -0.5, move_time: 0.5}\n")
    traj = load_trajectory_file(path)
    same = rest_move([(0.3, math.radians(5)), (0.8, math.radians(45)), (0.0, -0.5)],
                     [0.7, 0.5], DT)
    assert traj.name == "pick" and traj.trajectory_id == same.trajectory_id
    assert traj.duration == pytest.approx(0.3 + 0.7 + 0.8 + 0.5)


def test_rest_move_and_sine_files():
    default = parse_trajectory_text("preset: rest_move\n")
    assert default.trajectory_id == DEFAULT_REST_MOVE.trajectory_id
    plateaus = parse_trajectory_text(
        "preset: rest_move\nmove_time: [0.4, 0.6]\nplateaus:\n  - {hold: 0.2, angle: 0}\n"
        "  - {hold: 0.1, angle_deg: 10}\n  - {hold: 0.3, angle: 0}\n")
    assert plateaus.duration == pytest.approx(0.2 + 0.4 + 0.1 + 0.6 + 0.3)
    wave = parse_trajectory_text("preset: sine\namplitude_deg: 30\nfrequency: 1\ncycles: 2\n"
                                 "offset_deg: 10\n", DT)
    same = sine(math.radians(30), 1.0, 2.0, math.radians(10), DT)
    assert wave.trajectory_id == same.trajectory_id


@pytest.mark.parametrize("text, match", [
    ("[1, 2]\n", "mapping"),
    ("preset: spline\n", "preset"),
    ("preset: waypoints\nsegments: []\n", "non-empty"),
    ("preset: waypoints\nsegments:\n  - {angle: 1}\n", "move_time is missing"),
    ("preset: waypoints\nsegments:\n  - {angle: 1, angle_deg: 2, move_time: 1}\n", "not both"),
    ("preset: waypoints\nspeed: 3\nsegments:\n  - {angle: 1, move_time: 1}\n", "unknown"),
    ("preset: waypoints\nsegments:\n  - {angle_deg: x, move_time: 1}\n", "number"),
    ("preset: sine\nfrequency: 1\ncycles: 1\n", "amplitude"),
    ("preset: sine\namplitude: 0.1\ncycles: 1\n", "frequency is missing"),
    ("preset: rest_move\nmove_time: 1\n", "needs plateaus"),
    ("preset: rest_move\ndt: 0.002\n", "sampled at"),
    ("preset: [unclosed\n", "not valid YAML"),
])
def test_bad_files_get_the_reason(text, match):
    with pytest.raises(TrajectoryError, match=match):
        parse_trajectory_text(text, DT)


def test_unreadable_file_names_it(tmp_path):
    with pytest.raises(TrajectoryError, match="cannot read"):
        load_trajectory_file(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("preset: nope\n")
    with pytest.raises(TrajectoryError, match=r"bad\.yaml"):
        load_trajectory_file(bad)


def test_every_suite_trajectory_is_valid_for_its_joint():
    names = sorted(p.name for p in SUITE.glob("*.yaml"))
    assert len(names) >= 10
    for path in SUITE.glob("*.yaml"):
        validate(load_trajectory_file(path, DT), PROFILE, 120.0)


def test_joint_trajectory_is_c3_through_its_points():
    times, positions = [0.0, 0.5, 1.2, 2.0], [0.0, 0.4, 0.5, -0.2]
    traj = from_joint_trajectory(times, positions, None, DT)
    for t, p in zip(times, positions, strict=True):
        assert traj.angle[round(t / DT)] == pytest.approx(p, abs=1e-12)
    # interior velocities: mean of the slopes where they agree in sign, else a stop
    assert traj.velocity[500] == pytest.approx(0.5 * (0.8 + 0.5 / 3.5), rel=1e-9)
    assert traj.velocity[1200] == pytest.approx(0.0, abs=1e-12)
    # continuous to the jerk: no sample-to-sample step larger than its derivative allows
    for key, rate in (("angle", "velocity"), ("velocity", "acceleration"),
                      ("acceleration", "jerk")):
        step = np.max(np.abs(np.diff(getattr(traj, key))))
        assert step <= 1.01 * np.max(np.abs(getattr(traj, rate))) * DT + 1e-12, key
    assert traj.acceleration[500] == pytest.approx(0.0, abs=1e-9)
    validate(traj, PROFILE, 10.0)  # at rest at both ends
    given = from_joint_trajectory([0.0, 1.0, 2.0], [0.0, 0.5, 1.0], [0.0, 0.7, 0.0], DT)
    assert given.velocity[1000] == pytest.approx(0.7)


def test_joint_trajectory_errors():
    with pytest.raises(TrajectoryError, match="at least 2"):
        from_joint_trajectory([0.0], [0.0], None, DT)
    with pytest.raises(TrajectoryError, match="increase"):
        from_joint_trajectory([0.0, 1.0, 1.0], [0.0, 0.1, 0.2], None, DT)
    with pytest.raises(TrajectoryError, match="at most"):
        from_joint_trajectory([0.0] * (MAX_POINTS + 1), [0.0] * (MAX_POINTS + 1), None, DT)
    # a last point in motion is not at rest: validate says so
    moving = from_joint_trajectory([0.0, 1.0], [0.0, 0.5], [0.0, 0.5], DT)
    with pytest.raises(TrajectoryError, match="at rest"):
        validate(moving, PROFILE, 10.0)


def _point(t, position, velocity=None):
    stamp = SimpleNamespace(sec=int(t), nanosec=round((t % 1) * 1e9))
    return SimpleNamespace(positions=[position],
                           velocities=[] if velocity is None else [velocity],
                           time_from_start=stamp)


def _request(points=(), names=(), definition="", preset="", parameters=()):
    return SimpleNamespace(joint_trajectory=SimpleNamespace(points=list(points),
                                                            joint_names=list(names)),
                           definition=definition, preset=preset, parameters=list(parameters),
                           waypoint_times=[], waypoint_angles=[])


def one_joint(request):
    """The trajectory ``request`` asks of the one joint of ``PROFILE`` (as a controller's)."""
    return robot_trajectory_of_request(request, single_joint_robot(PROFILE), DT, 60.0).joints[0]


def test_request_takes_one_trajectory_source():
    points = [_point(0.0, 0.0), _point(1.5, 0.3), _point(3.0, 0.0)]
    traj = one_joint(_request(points, ["joint"]))
    assert traj.samples == 3001 and traj.angle[1500] == pytest.approx(0.3)
    text = (SUITE / "open_waypoints.yaml").read_text()
    by_text = one_joint(_request(definition=text))
    assert by_text.trajectory_id == load_trajectory_file(SUITE / "open_waypoints.yaml",
                                                         DT).trajectory_id
    preset = one_joint(_request(preset="rest_move"))
    assert preset.trajectory_id == DEFAULT_REST_MOVE.trajectory_id
    with pytest.raises(TrajectoryError, match="one of"):
        one_joint(_request(points, definition=text))
    with pytest.raises(TrajectoryError, match="names joints"):
        one_joint(_request(points, ["elbow"]))
    with pytest.raises(TrajectoryError, match="velocities for every point"):
        one_joint(_request([_point(0.0, 0.0, 0.0), _point(1.0, 0.1)]))
    fast = [_point(0.0, 0.0), _point(0.1, 1.5), _point(0.2, 0.0)]
    with pytest.raises(TrajectoryError, match="over the limit"):
        one_joint(_request(fast))


def test_huge_requests_are_refused_before_anything_is_built():
    """10^5 waypoints (a request that used to take minutes to build while stop waited behind
    it) are refused by their count."""
    many = list(range(100_000))
    with pytest.raises(TrajectoryError, match="at most"):
        from_request("waypoints", [], many, many, PROFILE, DT, 600.0)
    with pytest.raises(TrajectoryError, match="at most"):
        from_request("rest_move", [0.1] * (2 * MAX_POINTS + 3), [], [], PROFILE, DT, 600.0)
    with pytest.raises(TrajectoryError, match="at most"):
        rest_move([(0.0, 0.0)] * (MAX_POINTS + 1), 0.1, DT)


def test_a_joint_trajectory_longer_than_allowed_is_refused_before_it_is_built(monkeypatch):
    """10^4 points over 600 s (a request that took half a minute of the controller before it
    was refused by its duration) are refused by their last time_from_start."""
    def never(*args, **kwargs):
        raise AssertionError("built before its duration was checked")

    points = [_point(600.0 * i / (MAX_POINTS - 1), 0.0) for i in range(MAX_POINTS)]
    monkeypatch.setattr(robot_trajectory, "from_joint_trajectory", never)
    with pytest.raises(TrajectoryError, match="joint_trajectory lasts 600 s, longer than the "
                                              "allowed 60 s"):
        one_joint(_request(points))


def test_the_largest_joint_trajectory_builds_and_its_samples_are_np_polynomial_s():
    """MAX_POINTS points over the longest duration build (O(points + samples)); every sample
    is what np.polynomial evaluates for its segment, bit for bit, so trajectory ids (which key
    the learned tables) are those of a per-segment evaluation."""
    times = np.linspace(0.0, 599.0, MAX_POINTS) + 0.5
    positions = 0.3 * np.sin(times)
    traj = from_joint_trajectory(list(times), list(positions), None, DT)
    assert traj.samples == 599_501
    small = from_joint_trajectory([0.2, 0.9, 1.4, 2.5], [0.0, 0.4, -0.2, 0.1], None, DT)
    t, p = np.array([0.2, 0.9, 1.4, 2.5]), np.array([0.0, 0.4, -0.2, 0.1])
    slopes = np.diff(p) / np.diff(t)
    v = np.zeros(4)
    v[1:-1] = np.where(slopes[:-1] * slopes[1:] > 0, 0.5 * (slopes[:-1] + slopes[1:]), 0.0)
    for k in (199, 200, 555, 900, 901, 1399, 2000, 2500):
        i = min(max(int(np.searchsorted(t, k * DT, side="right")) - 1, 0), 2)
        if k * DT < t[0]:
            assert (small.angle[k], small.velocity[k]) == (p[0], 0.0)
            continue
        span = t[i + 1] - t[i]
        poly = np.polynomial.Polynomial(
            _HERMITE.T @ np.array([p[i], v[i] * span, p[i + 1], v[i + 1] * span]))
        u = (k * DT - t[i]) / span
        for order, key in enumerate(("angle", "velocity", "acceleration", "jerk")):
            expected = poly.deriv(order)(u) / span ** order if order else poly(u)
            assert getattr(small, key)[k] == expected, (k, key)


@pytest.mark.parametrize("length", [100, 101])
def test_a_trajectory_name_is_bounded(length):
    text = f"name: {'n' * length}\npreset: sine\namplitude: 0.2\nfrequency: 1\ncycles: 2\n"
    if length <= 100:
        assert parse_trajectory_text(text).name == "n" * length
    else:
        with pytest.raises(TrajectoryError, match=f"'name' has {length} characters, more than "
                                                  "100"):
            parse_trajectory_text(text)
    with pytest.raises(TrajectoryError, match="'name' must be a text, got a list"):
        parse_trajectory_text(text.replace("n" * length, "[a, b]"))

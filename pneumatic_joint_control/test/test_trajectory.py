"""Reference trajectories: C³ smoothness, consistent derivatives, ids, validation, requests."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneumatic_joint_control.trajectory import Trajectory, TrajectoryError, validate
from pneumatic_joint_control.trajectory_generators import (
    DEFAULT_REST_MOVE,
    DEFAULT_SINE,
    SEPTIC_PEAK_ACCELERATION,
    SEPTIC_PEAK_JERK,
    SEPTIC_PEAK_VELOCITY,
    default_rest_move,
    rest_move,
    septic_blend,
    sine,
    waypoints,
)
from pneumatic_joint_control.trajectory_request import from_request
from pneumatic_joint_description.profile import default_profile, load_profile

DT = 1e-3
PROFILE = default_profile()


def generated():
    return {
        "default": DEFAULT_REST_MOVE,
        "rest_move": rest_move([(0.2, 0.0), (0.0, 0.5), (0.3, -0.4)], [0.6, 0.9], DT),
        "sine": sine(0.4, 0.5, 3, 0.2, DT),
        "short_sine": sine(0.2, 1.0, 1.5, 0.0, DT),
        "waypoints": waypoints([0.5, 1.5, 3.0], [0.0, 1.0, -0.5], DT, move_time=0.8),
    }


@pytest.fixture(params=list(generated()))
def traj(request) -> Trajectory:
    return generated()[request.param]


def test_septic_blend_is_c3_at_both_ends():
    s = septic_blend(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(s[0], [0.0, 1.0])
    for derivative in s[1:]:
        np.testing.assert_array_equal(derivative, [0.0, 0.0])
    u = np.linspace(0, 1, 100001)
    _, ds, dds, ddds = septic_blend(u)
    assert np.abs(ds).max() == pytest.approx(SEPTIC_PEAK_VELOCITY, rel=1e-6)
    assert np.abs(dds).max() == pytest.approx(SEPTIC_PEAK_ACCELERATION, rel=1e-4)
    assert np.abs(ddds).max() == pytest.approx(SEPTIC_PEAK_JERK, rel=1e-6)


def test_derivatives_match_finite_differences(traj):
    # Central differences are second-order accurate where the next derivative is smooth; the
    # snap (4th derivative) of a C³ profile jumps at move boundaries, so the jerk check is
    # first-order there: error ~ dt * snap jump / 4.
    for low, high, rel in (("angle", "velocity", 1e-3), ("velocity", "acceleration", 1e-3),
                           ("acceleration", "jerk", 1e-2)):
        fd = np.gradient(getattr(traj, low), traj.dt)[1:-1]
        exact = getattr(traj, high)[1:-1]
        assert np.max(np.abs(fd - exact)) < rel * max(1.0, np.abs(exact).max()), (low, high)


def test_c3_continuity(traj):
    """Position to jerk have no jumps: sample-to-sample changes shrink with dt (a jump would
    stay), and each trajectory starts and ends at rest."""
    fine = {"default": lambda dt: default_rest_move(dt),
            "rest_move": lambda dt: rest_move([(0.2, 0.0), (0.0, 0.5), (0.3, -0.4)],
                                              [0.6, 0.9], dt),
            "sine": lambda dt: sine(0.4, 0.5, 3, 0.2, dt),
            "short_sine": lambda dt: sine(0.2, 1.0, 1.5, 0.0, dt),
            "waypoints": lambda dt: waypoints([0.5, 1.5, 3.0], [0.0, 1.0, -0.5], dt,
                                              move_time=0.8)}
    key = next(k for k, v in generated().items() if v.trajectory_id == traj.trajectory_id)
    half = fine[key](traj.dt / 2)
    for name in ("angle", "velocity", "acceleration", "jerk"):
        jump = np.abs(np.diff(getattr(traj, name))).max()
        jump_half = np.abs(np.diff(getattr(half, name))).max()
        assert jump_half < 0.6 * jump + 1e-12, name
    for arr in (traj.velocity, traj.acceleration, traj.jerk):
        assert abs(arr[0]) < 1e-9 and abs(arr[-1]) < 1e-3
    validate(traj, PROFILE, 600.0)


def test_sampling_and_properties():
    traj = rest_move([(0.5, 0.0), (0.25, 1.0)], 1.0, DT)
    assert traj.samples == 1751 and traj.duration == pytest.approx(1.75)
    ref = traj.reference(1000)
    assert (ref.angle, ref.velocity, ref.acceleration, ref.jerk) == (
        traj.angle[1000], traj.velocity[1000], traj.acceleration[1000], traj.jerk[1000])
    assert traj.start_angle == 0.0 and traj.end_angle == 1.0
    assert traj.angle[1000] == pytest.approx(0.5)  # middle of the move
    with pytest.raises(ValueError):
        traj.angle[0] = 1.0  # read-only: the id stays the id of what is tracked


def test_default_rest_move_is_like_fig_7a():
    traj = DEFAULT_REST_MOVE
    assert 6.0 <= traj.duration <= 8.0
    assert traj.start_angle == traj.end_angle == 0.0
    assert math.radians(60) <= traj.angle.max() <= math.radians(90)
    assert traj.angle.min() == pytest.approx(math.radians(-45))
    at_rest = np.abs(traj.velocity) < 1e-9
    assert 0.4 < at_rest.mean() < 0.8  # dynamic and stationary parts
    validate(traj, PROFILE, 10.0)
    validate(traj, load_profile("hand_axis"), 10.0)


def test_waypoints_arrive_at_their_times():
    traj = waypoints([0.5, 1.5, 3.0], [0.0, 1.0, -0.5], DT, move_time=0.8, final_hold=0.4)
    assert traj.duration == pytest.approx(3.4)
    for t, a in ((0.0, 0.0), (0.5, 0.0), (0.7, 0.0), (1.5, 1.0), (2.2, 1.0), (3.0, -0.5)):
        assert traj.angle[round(t / DT)] == pytest.approx(a, abs=1e-12)
    assert traj.velocity[round(1.1 / DT)] > 0  # moving between 0.7 s and 1.5 s
    # default move time: half the shortest gap (0.5 s), so the first move starts at 1.5 s
    default_move = waypoints([0.0, 2.0, 3.0], [0.0, 0.3, 0.0], DT)
    assert np.flatnonzero(np.abs(default_move.velocity) > 0)[0] * DT == pytest.approx(1.5, abs=2e-3)
    single = waypoints([1.0], [0.2], DT, final_hold=0.5)
    assert single.duration == pytest.approx(1.5) and np.all(single.angle == 0.2)


def test_id_is_stable_and_sensitive():
    a = default_rest_move(DT)
    b = default_rest_move(DT)
    assert a.trajectory_id == b.trajectory_id == DEFAULT_REST_MOVE.trajectory_id
    assert len(a.trajectory_id) == 16 and int(a.trajectory_id, 16) >= 0
    renamed = Trajectory("other", a.dt, a.angle, a.velocity, a.acceleration, a.jerk)
    assert renamed.trajectory_id == a.trajectory_id  # the name is not the motion
    rng = np.random.default_rng(1)
    for key in ("angle", "velocity", "acceleration", "jerk"):
        arrays = {k: getattr(a, k).copy() for k in ("angle", "velocity", "acceleration", "jerk")}
        k = int(rng.integers(a.samples))
        arrays[key][k] = np.nextafter(arrays[key][k], np.inf)  # one ulp
        changed = Trajectory(a.name, a.dt, **arrays)
        assert changed.trajectory_id != a.trajectory_id, key
    other_dt = Trajectory(a.name, np.nextafter(a.dt, 1.0), a.angle, a.velocity, a.acceleration,
                          a.jerk)
    assert other_dt.trajectory_id != a.trajectory_id
    assert default_rest_move(2e-3).trajectory_id != a.trajectory_id


# --- requests and validation ---------------------------------------------------------------
def request(preset="rest_move", parameters=(), times=(), angles=(), max_duration=60.0,
            profile=PROFILE, dt=DT):
    return from_request(preset, parameters, times, angles, profile, dt, max_duration)


def test_presets():
    assert request().trajectory_id == DEFAULT_REST_MOVE.trajectory_id
    assert request("").trajectory_id == DEFAULT_REST_MOVE.trajectory_id
    assert request(dt=2e-3).dt == 2e-3
    custom = request(parameters=[0.5, 0.2, 0.0, 0.3, 0.8])
    assert custom.duration == pytest.approx(1.0) and custom.end_angle == 0.8
    default_sine = sine(*DEFAULT_SINE, DT)
    assert request("sine").trajectory_id == default_sine.trajectory_id
    slow = request("sine", [0.3, 0.25, 2])
    assert slow.duration == pytest.approx(8.0) and slow.start_angle == 0.0
    assert request("sine", [0.3, 0.25, 2, 0.4]).start_angle == pytest.approx(0.4)
    wp = request("waypoints", [], [0.0, 1.0], [0.0, 0.5])
    assert wp.end_angle == 0.5
    assert request("waypoints", [0.4, 1.0], [0.0, 1.0], [0.0, 0.5]).duration == pytest.approx(2.0)


@pytest.mark.parametrize("kwargs, match", [
    ({"preset": "spiral"}, "unknown preset 'spiral'"),
    ({"parameters": [0.5, 0.2]}, "odd count"),
    ({"parameters": [0.5, 0.2, 0.0, 0.3]}, "odd count"),
    ({"parameters": [float("nan"), 0.2, 0.0]}, r"parameters\[0\] must be finite, got nan"),
    ({"parameters": [0.5, -0.2, 0.0]}, "hold time of plateau 0"),
    ({"parameters": [0.0, 0.2, 0.0, 0.3, 0.5]}, "move time 0 must be > 0"),
    ({"parameters": [0.5, 0.2, 0.0], "times": [0.0], "angles": [0.0]}, "takes no waypoint"),
    ({"preset": "sine", "parameters": [0.3, 0.5]}, "sine parameters"),
    ({"preset": "sine", "parameters": [0.3, 0.0, 2]}, "frequency and cycles"),
    ({"preset": "sine", "parameters": [0.3, 0.5, -1]}, "frequency and cycles"),
    ({"preset": "sine", "parameters": [0.3, 0.5, 2, float("inf")]},
     r"parameters\[3\] must be finite"),
    ({"preset": "waypoints"}, "waypoint_times is empty"),
    ({"preset": "waypoints", "times": [0.0, 1.0], "angles": [0.0]}, "2 times but 1 angles"),
    ({"preset": "waypoints", "times": [0.0, 1.0, 1.0], "angles": [0.0, 0.1, 0.2]},
     "strictly increasing"),
    ({"preset": "waypoints", "times": [-1.0], "angles": [0.0]}, "first time"),
    ({"preset": "waypoints", "parameters": [2.0], "times": [0.0, 1.0], "angles": [0.0, 0.1]},
     "does not fit"),
    ({"preset": "waypoints", "parameters": [0.1, 0.2, 0.3], "times": [0.0], "angles": [0.0]},
     "waypoints parameters"),
    ({"preset": "waypoints", "times": [0.0, float("nan")], "angles": [0.0, 0.1]},
     r"waypoint_times\[1\] must be finite"),
    # validation against the joint
    ({"parameters": [1.0, 0.2, 0.0, 0.2, 2.3]}, r"\|angle\| reaches .* over the limit"),
    ({"parameters": [0.3, 0.2, 0.0, 0.2, 1.2]}, r"\|velocity\| reaches"),
    ({"preset": "sine", "parameters": [0.5, 2.0, 6]}, r"\|velocity\|"),
    ({"parameters": [0.2, 0.2, 0.0, 0.2, 0.5]}, r"\|acceleration\| reaches"),
    ({"max_duration": 5.0}, "longer than the allowed 5 s"),
    ({"parameters": [0.5, 0.002, 0.0]}, "fewer than"),
    ({"parameters": [0.5, 1e6, 0.0], "max_duration": 1e9}, "more than the cap"),
])
def test_bad_requests_are_rejected(kwargs, match):
    with pytest.raises(TrajectoryError, match=match):
        request(**kwargs)


def test_validate_rejects_non_finite_and_not_at_rest():
    base = rest_move([(0.1, 0.0), (0.1, 0.5)], 0.5, DT)
    arrays = {k: getattr(base, k).copy() for k in ("angle", "velocity", "acceleration", "jerk")}
    arrays["jerk"][7] = np.nan
    with pytest.raises(TrajectoryError, match="jerk is not finite at sample 7"):
        validate(Trajectory("x", DT, **arrays), PROFILE, 10.0)
    arrays["jerk"][7] = 0.0
    arrays["velocity"][-1] = 0.1
    with pytest.raises(TrajectoryError, match="does not end at rest"):
        validate(Trajectory("x", DT, **arrays), PROFILE, 10.0)


@pytest.mark.parametrize("dt", [0.0, -1e-3, float("nan"), True])
def test_bad_dt(dt):
    with pytest.raises(TrajectoryError, match="dt"):
        rest_move([(1.0, 0.0)], [], dt)


def test_malformed_arrays():
    with pytest.raises(TrajectoryError, match="same length"):
        Trajectory("x", DT, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(4))
    with pytest.raises(TrajectoryError, match="1-D"):
        Trajectory("x", DT, np.zeros((3, 2)), np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(TrajectoryError, match="at least one"):
        rest_move([], 1.0, DT)
    with pytest.raises(TrajectoryError, match="need 2 move times"):
        rest_move([(0.1, 0.0), (0.1, 0.2), (0.1, 0.0)], [0.5], DT)
    with pytest.raises(TrajectoryError, match="pair"):
        rest_move([(0.1, 0.0, 3.0)], [], DT)

"""The trajectory of a RunTrajectory request: a JointTrajectory, a file's text, or a preset.

Presets (``from_request``), ``parameters`` vector:

- ``"rest_move"`` (also ``""``): empty -> ``DEFAULT_REST_MOVE``; otherwise
  ``[move_time, hold_0, angle_0, hold_1, angle_1, ...]``: one move time (s) for every move,
  then one (hold time s, angle rad) pair per plateau, at least one plateau.
- ``"sine"``: empty -> ``[0.5, 0.5, 4, 0]``; otherwise ``[amplitude, frequency, cycles]`` or
  ``[amplitude, frequency, cycles, offset]`` (rad, Hz, -, rad).
- ``"waypoints"``: the plateaus come from ``waypoint_times`` / ``waypoint_angles``;
  ``parameters`` is empty or ``[move_time]`` or ``[move_time, final_hold]`` (s).

The sizes of a request are checked before anything is built, so that a huge request is
refused at once instead of tying the controller up: at most ``MAX_POINTS`` points, plateaus
or waypoints, a JointTrajectory's duration (its last ``time_from_start``) at most
``max_duration``, a definition of at most ``MAX_YAML_BYTES`` (``bounded_input``); every
trajectory is then validated against the joint (``trajectory.validate``).
"""

from __future__ import annotations

from collections.abc import Sequence

from pneumatic_joint_control.trajectory import (
    MAX_POINTS,
    Trajectory,
    TrajectoryError,
    finite_number,
    validate,
)
from pneumatic_joint_control.trajectory_generators import (
    DEFAULT_SINE,
    default_rest_move,
    rest_move,
    sine,
    waypoints,
)
from pneumatic_joint_description.profile import JointProfile


def _floats(values: Sequence[float], what: str) -> list[float]:
    return [finite_number(v, f"{what}[{i}]") for i, v in enumerate(values)]


#: The presets a request can name (the interfaces' PRESET_* constants).
PRESET_REST_MOVE, PRESET_SINE, PRESET_WAYPOINTS = "rest_move", "sine", "waypoints"


def from_request(preset: str, parameters: Sequence[float], waypoint_times: Sequence[float],
                 waypoint_angles: Sequence[float], profile: JointProfile, dt: float,
                 max_duration: float) -> Trajectory:
    """Build and validate the trajectory of a RunTrajectory request.

    Parameters:
        preset: ``"rest_move"`` (or ``""``), ``"sine"`` or ``"waypoints"``; see the module
            docstring for the ``parameters`` vector of each.
        parameters: Preset parameters, SI.
        waypoint_times, waypoint_angles: Plateaus of the ``waypoints`` preset (s, rad); must be
            empty for the other presets.
        profile: Joint the trajectory is for (limits).
        dt: Sample period, s.
        max_duration: Longest allowed trajectory, s.

    Raises:
        TrajectoryError: malformed request or a trajectory that fails ``validate``.
    """
    for values, what in ((parameters, "parameters"), (waypoint_times, "waypoint_times"),
                         (waypoint_angles, "waypoint_angles")):
        if len(values) > 2 * MAX_POINTS + 1:  # cheap checks first: nothing built yet
            raise TrajectoryError(f"{what} has {len(values)} values, at most "
                                  f"{2 * MAX_POINTS + 1}")
    params = _floats(parameters, "parameters")
    times = _floats(waypoint_times, "waypoint_times")
    angles = _floats(waypoint_angles, "waypoint_angles")
    preset = preset or PRESET_REST_MOVE
    if preset != PRESET_WAYPOINTS and (times or angles):
        raise TrajectoryError(f"preset '{preset}' takes no waypoint_times/waypoint_angles")
    if preset == PRESET_REST_MOVE:
        if not params:
            traj = default_rest_move(dt)
        else:
            if len(params) < 3 or len(params) % 2 == 0:
                raise TrajectoryError(
                    "rest_move parameters are [move_time, hold_0, angle_0, hold_1, angle_1, "
                    f"...] (an odd count >= 3), got {len(params)} values")
            pairs = list(zip(params[1::2], params[2::2], strict=True))
            traj = rest_move(pairs, params[0], dt)
    elif preset == PRESET_SINE:
        if not params:
            params = list(DEFAULT_SINE)
        if len(params) not in (3, 4):
            raise TrajectoryError("sine parameters are [amplitude, frequency, cycles] or "
                                  f"[amplitude, frequency, cycles, offset], got {len(params)} "
                                  "values")
        offset = params[3] if len(params) == 4 else 0.0
        traj = sine(params[0], params[1], params[2], offset, dt)
    elif preset == PRESET_WAYPOINTS:
        if len(params) > 2:
            raise TrajectoryError("waypoints parameters are [], [move_time] or "
                                  f"[move_time, final_hold], got {len(params)} values")
        if not times:
            raise TrajectoryError("waypoints preset: waypoint_times is empty")
        traj = waypoints(times, angles, dt, move_time=params[0] if params else None,
                         final_hold=params[1] if len(params) == 2 else 0.5)
    else:
        raise TrajectoryError(f"unknown preset '{preset}' (known: {PRESET_REST_MOVE}, "
                              f"{PRESET_SINE}, {PRESET_WAYPOINTS})")
    validate(traj, profile, max_duration)
    return traj


def request_source(request) -> str:
    """Which trajectory source a ``RunTrajectory`` request gives, by its field's name.

    ``"joint_trajectory"`` (with points), ``"definition"`` (non-empty) or ``"preset"`` (its
    name, ``parameters`` or ``waypoint_times``). A request must say what to run: an empty one
    does not stand for a default.

    Raises:
        TrajectoryError: none or more than one is given, or a joint_trajectory names joints but
            has no points.
    """
    given = [name for name, present in (
        ("joint_trajectory", bool(request.joint_trajectory.points)),
        ("definition", bool(request.definition)),
        ("preset", bool(request.preset or request.parameters or request.waypoint_times)))
        if present]
    if len(given) > 1:
        raise TrajectoryError(f"give one of joint_trajectory, definition or preset, got "
                              f"{' and '.join(given)}")
    if request.joint_trajectory.joint_names and not request.joint_trajectory.points:
        raise TrajectoryError("joint_trajectory names joints but has no points")
    if not given:
        raise TrajectoryError("the request names no trajectory: give a preset (rest_move, "
                              "sine, waypoints), a definition or a joint_trajectory with points")
    return given[0]


def joint_trajectory_points(jt, joint_names: Sequence[str]) -> tuple[
        list[float], list[list[float]], list[list[float] | None]]:
    """The points of a ``trajectory_msgs/JointTrajectory``, one column per joint.

    Args:
        jt: The JointTrajectory (duck-typed: ``points[i].positions``, ``.velocities``,
            ``.time_from_start.sec`` / ``.nanosec``).
        joint_names: The joints of each point's positions, in their order.

    Returns:
        ``(times, positions, velocities)``: every point's ``time_from_start`` (s); per joint,
        in the order of ``joint_names``, its position at every point (rad) and its velocity at
        every point (rad/s), or None when the points give no velocities.

    Raises:
        TrajectoryError: more than ``MAX_POINTS`` points, a point without one position per
            joint or with velocities for some joints only, velocities for some points only.
    """
    if len(jt.points) > MAX_POINTS:
        raise TrajectoryError(f"joint_trajectory has {len(jt.points)} points, more than "
                              f"{MAX_POINTS}")
    n = len(joint_names)
    times, positions, velocities = [], [], []
    for i, point in enumerate(jt.points):
        if len(point.positions) != n or len(point.velocities) not in (0, n):
            raise TrajectoryError(f"point {i} must have one position per joint of "
                                  f"{list(joint_names)} ({n}), and one velocity per joint or "
                                  "none")
        times.append(point.time_from_start.sec + 1e-9 * point.time_from_start.nanosec)
        positions.append(point.positions)
        velocities.append(point.velocities if len(point.velocities) else None)
    given_v = [v is not None for v in velocities]
    if any(given_v) and not all(given_v):
        raise TrajectoryError("give velocities for every point or for none")
    columns = [[p[j] for p in positions] for j in range(n)]
    if not any(given_v):
        return times, columns, [None] * n
    return times, columns, [[v[j] for v in velocities] for j in range(n)]

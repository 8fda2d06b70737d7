"""Trajectories a user writes: the YAML trajectory file and ``trajectory_msgs/JointTrajectory``.

One file format for every preset, taken by the experiment command, the demo and the
controller node (``RunTrajectory.definition`` carries a file's text); SI units, or degrees
where a key ends in ``_deg``::

    name: pick_and_place          # optional (default: the file's stem)
    dt: 0.001                     # optional sample period, s
    preset: waypoints             # waypoints | rest_move | sine

    # preset waypoints: a start, then one segment per move (move time and hold each)
    start: {angle_deg: 0, hold: 0.5}
    segments:
      - {angle_deg: 45, move_time: 0.7, hold: 0.8}
      - {angle_deg: -30, move_time: 0.7, hold: 0.8}

    # preset rest_move: plateaus joined by moves of one move time (or a list, one per move)
    move_time: 0.8
    plateaus:
      - {hold: 0.5, angle_deg: 0}
      - {hold: 1.0, angle_deg: 75}

    # preset sine: offset + amplitude sin(2 pi f t), faded in and out over one period
    amplitude_deg: 60
    frequency: 0.5                # Hz
    cycles: 4
    offset_deg: 0                 # optional

A ``JointTrajectory`` gives positions at ``time_from_start`` (optionally velocities); it is
joined by C³ septic Hermite segments (acceleration and jerk zero at every point). Where
velocities are not given, an interior point gets the mean of the slopes on either side, or 0
where they differ in sign (the joint stops there); the first and last points are at rest.
Every trajectory then passes the same ``validate``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import yaml

from pneumatic_joint_control.trajectory import (
    MAX_POINTS,
    MAX_SAMPLES,
    Trajectory,
    TrajectoryError,
    default_rest_move,
    from_request,
    rest_move,
    sine,
    validate,
)
from pneumatic_joint_description.profile import JointProfile

PRESETS = ("waypoints", "rest_move", "sine")
#: Keys each preset takes besides ``name``, ``dt`` and ``preset``.
_PRESET_KEYS = {
    "waypoints": {"start", "segments"},
    "rest_move": {"move_time", "plateaus"},
    "sine": {"amplitude", "amplitude_deg", "frequency", "cycles", "offset", "offset_deg"},
}
#: Longest ``RunTrajectory.definition`` text, characters.
MAX_DEFINITION_BYTES = 1_000_000


def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TrajectoryError(f"{what} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise TrajectoryError(f"{what} must be finite, got {value}")
    return value


def _angle(entry: Mapping, key: str, what: str, default: float | None = None) -> float:
    """``key`` (rad) or ``key_deg`` (degrees) of ``entry``; exactly one of them."""
    has_rad, has_deg = key in entry, f"{key}_deg" in entry
    if has_rad and has_deg:
        raise TrajectoryError(f"{what}: give {key} or {key}_deg, not both")
    if has_rad:
        return _number(entry[key], f"{what} {key}")
    if has_deg:
        return math.radians(_number(entry[f"{key}_deg"], f"{what} {key}_deg"))
    if default is None:
        raise TrajectoryError(f"{what}: {key} (rad) or {key}_deg is missing")
    return default


def _entries(value, what: str) -> list[Mapping]:
    if not isinstance(value, list) or not value:
        raise TrajectoryError(f"'{what}' must be a non-empty list")
    if len(value) > MAX_POINTS:
        raise TrajectoryError(f"'{what}' has {len(value)} entries, more than {MAX_POINTS}")
    for i, entry in enumerate(value):
        if not isinstance(entry, dict):
            raise TrajectoryError(f"{what}[{i}] must be a mapping, got {entry!r}")
    return value


def _only(entry: Mapping, allowed: set[str], what: str) -> None:
    unknown = set(entry) - allowed
    if unknown:
        raise TrajectoryError(f"{what}: unknown key(s) {sorted(unknown)}; known: "
                              f"{sorted(allowed)}")


def trajectory_from_mapping(data, dt: float | None = None,
                            default_name: str = "trajectory") -> Trajectory:
    """The trajectory of a parsed trajectory file (module docstring).

    Parameters:
        data: The file's top-level mapping.
        dt: Sample period, s; None: the file's ``dt``, else 1 ms. A file whose ``dt``
            differs from a given ``dt`` is refused.
        default_name: Name when the file gives none.

    Raises:
        TrajectoryError: naming what is wrong (unknown preset or key, missing or bad value).
    """
    if not isinstance(data, dict):
        raise TrajectoryError("a trajectory file must be a YAML mapping")
    preset = data.get("preset")
    if preset not in PRESETS:
        raise TrajectoryError(f"'preset' must be one of {list(PRESETS)}, got {preset!r}")
    _only(data, {"name", "dt", "preset"} | _PRESET_KEYS[preset], f"preset {preset}")
    name = str(data.get("name", default_name))
    if "dt" in data:
        file_dt = _number(data["dt"], "dt")
        if dt is not None and not math.isclose(file_dt, dt, rel_tol=1e-9):
            raise TrajectoryError(f"the file is sampled at dt = {file_dt} s, the controller "
                                  f"runs at {dt} s")
        dt = file_dt
    dt = 1e-3 if dt is None else dt
    if preset == "waypoints":
        start = data.get("start", {})
        if not isinstance(start, dict):
            raise TrajectoryError(f"'start' must be a mapping, got {start!r}")
        _only(start, {"angle", "angle_deg", "hold"}, "start")
        plateaus = [(_number(start.get("hold", 0.5), "start hold"),
                     _angle(start, "angle", "start", default=0.0))]
        moves = []
        for i, seg in enumerate(_entries(data.get("segments"), "segments")):
            _only(seg, {"angle", "angle_deg", "move_time", "hold"}, f"segments[{i}]")
            if "move_time" not in seg:
                raise TrajectoryError(f"segments[{i}]: move_time is missing")
            moves.append(_number(seg["move_time"], f"segments[{i}] move_time"))
            plateaus.append((_number(seg.get("hold", 0.0), f"segments[{i}] hold"),
                             _angle(seg, "angle", f"segments[{i}]")))
        return rest_move(plateaus, moves, dt, name=name)
    if preset == "rest_move":
        if "plateaus" not in data:
            if "move_time" in data:
                raise TrajectoryError("rest_move: move_time needs plateaus")
            return rest_move_default(dt, name)
        plateaus = []
        for i, p in enumerate(_entries(data["plateaus"], "plateaus")):
            _only(p, {"angle", "angle_deg", "hold"}, f"plateaus[{i}]")
            plateaus.append((_number(p.get("hold", 0.0), f"plateaus[{i}] hold"),
                             _angle(p, "angle", f"plateaus[{i}]")))
        move_time = data.get("move_time")
        if isinstance(move_time, list):
            moves = [_number(m, f"move_time[{i}]") for i, m in enumerate(move_time)]
        elif len(plateaus) > 1:
            moves = _number(move_time, "move_time")
        else:
            moves = []
        return rest_move(plateaus, moves, dt, name=name)
    for key in ("frequency", "cycles"):
        if key not in data:
            raise TrajectoryError(f"sine: {key} is missing")
    return sine(_angle(data, "amplitude", "sine"), _number(data["frequency"], "sine frequency"),
                _number(data["cycles"], "sine cycles"),
                _angle(data, "offset", "sine", default=0.0), dt, name=name)


def rest_move_default(dt: float, name: str) -> Trajectory:
    """The default rest-move trajectory under another name (a file ``preset: rest_move``)."""
    default = default_rest_move(dt)
    return Trajectory(name, dt, default.angle, default.velocity, default.acceleration,
                      default.jerk)


def parse_trajectory_text(text: str, dt: float | None = None,
                          default_name: str = "trajectory") -> Trajectory:
    """The trajectory of a trajectory file's YAML text (``RunTrajectory.definition``)."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise TrajectoryError(f"the trajectory definition is not valid YAML: {exc}") from None
    return trajectory_from_mapping(data, dt, default_name)


def load_trajectory_file(path: str | Path, dt: float | None = None) -> Trajectory:
    """Read a trajectory file (module docstring); errors name the file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise TrajectoryError(f"cannot read trajectory file {path}: {exc}") from None
    try:
        return parse_trajectory_text(text, dt, default_name=path.stem)
    except TrajectoryError as exc:
        raise TrajectoryError(f"{path}: {exc}") from None


# --- JointTrajectory -----------------------------------------------------------------------
def _septic_hermite_basis() -> np.ndarray:
    """Coefficients (powers u^0..u^7) of the septic with p(0), p'(0), p(1), p'(1) given and
    p'', p''' zero at both ends: rows for p0, v0 (scaled by T), p1, v1 (scaled by T)."""
    rows = []
    for u in (0.0, 1.0):
        for order in range(4):
            row = np.zeros(8)
            for n in range(order, 8):
                row[n] = math.perm(n, order) * u ** (n - order)
            rows.append(row)
    system = np.array(rows)  # conditions: p, p', p'', p''' at u = 0, then at u = 1
    rhs = np.zeros((8, 4))
    rhs[0, 0], rhs[1, 1], rhs[4, 2], rhs[5, 3] = 1.0, 1.0, 1.0, 1.0
    return np.linalg.solve(system, rhs).T


_HERMITE = _septic_hermite_basis()


def from_joint_trajectory(times: Sequence[float], positions: Sequence[float],
                          velocities: Sequence[float] | None, dt: float,
                          name: str = "joint_trajectory") -> Trajectory:
    """A C³ trajectory through the points of a ``JointTrajectory`` (module docstring).

    Parameters:
        times: ``time_from_start`` of each point, s, strictly increasing; the first >= 0 (the
            joint holds the first position until then).
        positions: Angle at each point, rad.
        velocities: Velocity at each point, rad/s, or None (estimated).
        dt: Sample period, s.
        name: Name of the trajectory.

    Raises:
        TrajectoryError: too few or too many points, lengths that differ, times not
            increasing, a non-finite value.
    """
    n = len(times)
    if n < 2:
        raise TrajectoryError(f"a joint trajectory needs at least 2 points, got {n}")
    if n > MAX_POINTS:
        raise TrajectoryError(f"a joint trajectory may have at most {MAX_POINTS} points, got {n}")
    if len(positions) != n or (velocities is not None and len(velocities) != n):
        raise TrajectoryError("every point needs one position (and one velocity, if any)")
    t = np.array([_number(x, f"point {i} time_from_start") for i, x in enumerate(times)])
    p = np.array([_number(x, f"point {i} position") for i, x in enumerate(positions)])
    if t[0] < 0 or np.any(np.diff(t) <= 0):
        raise TrajectoryError("time_from_start must start at >= 0 and increase strictly")
    if round(t[-1] / dt) + 1 > MAX_SAMPLES:
        raise TrajectoryError(f"a joint trajectory of {t[-1]:.6g} s has more than "
                              f"{MAX_SAMPLES} samples")
    slopes = np.diff(p) / np.diff(t)
    if velocities is None:
        v = np.zeros(n)
        inner = np.where(slopes[:-1] * slopes[1:] > 0, 0.5 * (slopes[:-1] + slopes[1:]), 0.0)
        v[1:-1] = inner
    else:
        v = np.array([_number(x, f"point {i} velocity") for i, x in enumerate(velocities)])
    samples = round(t[-1] / dt) + 1
    tk = np.arange(samples) * dt
    out = [np.full(samples, p[0]), np.zeros(samples), np.zeros(samples), np.zeros(samples)]
    segment = np.clip(np.searchsorted(t, tk, side="right") - 1, 0, n - 2)
    moving = tk >= t[0]
    for i in np.unique(segment[moving]):
        mask = moving & (segment == i)
        span = t[i + 1] - t[i]
        u = (tk[mask] - t[i]) / span
        coeffs = _HERMITE.T @ np.array([p[i], v[i] * span, p[i + 1], v[i + 1] * span])
        poly = np.polynomial.Polynomial(coeffs)
        for order in range(4):
            out[order][mask] = poly.deriv(order)(u) / span ** order if order else poly(u)
    return Trajectory(name, dt, *out)


# --- the RunTrajectory request -------------------------------------------------------------
def trajectory_of_request(request, joint_name: str, profile: JointProfile, dt: float,
                          max_duration: float) -> Trajectory:
    """Build and validate the trajectory a ``RunTrajectory`` request asks for.

    Exactly one of: ``joint_trajectory`` with points (its ``joint_names`` empty or
    ``[joint_name]``), a ``definition`` (a trajectory file's text), or a ``preset`` with its
    ``parameters`` (``trajectory.from_request``). Sizes are checked before anything is built.

    Raises:
        TrajectoryError: the reason, as a user should read it.
    """
    jt = request.joint_trajectory
    given = [name for name, present in (("joint_trajectory", bool(jt.points)),
                                        ("definition", bool(request.definition)),
                                        ("preset", bool(request.preset or request.parameters
                                                        or request.waypoint_times)))
             if present]
    if len(given) > 1:
        raise TrajectoryError(f"give one of joint_trajectory, definition or preset, got "
                              f"{' and '.join(given)}")
    if given == ["joint_trajectory"]:
        names = list(jt.joint_names)
        if names not in ([], [joint_name]):
            raise TrajectoryError(f"joint_trajectory names joints {names}; this controller "
                                  f"drives [{joint_name!r}]")
        if len(jt.points) > MAX_POINTS:
            raise TrajectoryError(f"joint_trajectory has {len(jt.points)} points, more than "
                                  f"{MAX_POINTS}")
        times, positions, velocities = [], [], []
        for i, point in enumerate(jt.points):
            if len(point.positions) != 1 or len(point.velocities) not in (0, 1):
                raise TrajectoryError(f"point {i} must have 1 position (and 0 or 1 velocity) "
                                      f"for joint {joint_name!r}")
            times.append(point.time_from_start.sec + 1e-9 * point.time_from_start.nanosec)
            positions.append(point.positions[0])
            velocities.append(point.velocities[0] if point.velocities else None)
        given_v = [v is not None for v in velocities]
        if any(given_v) and not all(given_v):
            raise TrajectoryError("give velocities for every point or for none")
        traj = from_joint_trajectory(times, positions, velocities if all(given_v) else None,
                                     dt)
    elif given == ["definition"]:
        if len(request.definition) > MAX_DEFINITION_BYTES:
            raise TrajectoryError(f"definition has {len(request.definition)} characters, more "
                                  f"than {MAX_DEFINITION_BYTES}")
        traj = parse_trajectory_text(request.definition, dt)
    else:
        return from_request(request.preset, request.parameters, request.waypoint_times,
                            request.waypoint_angles, profile, dt, max_duration)
    validate(traj, profile, max_duration)
    return traj

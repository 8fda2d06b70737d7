"""The YAML trajectory file a user writes, and its parser.

One file format for every preset, taken by the experiment command, the demo and the
controller node (``RunTrajectory.definition`` carries a file's text); SI units, or degrees
where a key ends in ``_deg``::

    name: pick_and_place          # optional (default: the file's stem), <= 100 characters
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

A file's trajectory is validated against the joint (``trajectory.validate``) by whoever
runs it, like any other.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TypeVar

from pneumatic_joint_control.trajectory import (
    MAX_POINTS,
    Trajectory,
    TrajectoryError,
    finite_number,
)
from pneumatic_joint_control.trajectory_generators import default_rest_move, rest_move, sine
from pneumatic_joint_description.bounded_input import (
    MAX_YAML_BYTES,
    InputError,
    load_yaml,
    read_regular_file,
    shortened,
)

T = TypeVar("T")

PRESETS = ("waypoints", "rest_move", "sine")
#: Longest trajectory name, characters.
MAX_NAME_LENGTH = 100
#: Keys each preset takes besides ``name``, ``dt`` and ``preset``.
_PRESET_KEYS = {
    "waypoints": {"start", "segments"},
    "rest_move": {"move_time", "plateaus"},
    "sine": {"amplitude", "amplitude_deg", "frequency", "cycles", "offset", "offset_deg"},
}


def trajectory_name(value) -> str:
    """A file's ``name``: a scalar of at most ``MAX_NAME_LENGTH`` characters, as text.

    A name is echoed in service answers, log lines and reports, so it is bounded.

    Raises:
        TrajectoryError: a mapping or list, or a text that is too long.
    """
    if isinstance(value, (dict, list)):
        raise TrajectoryError(f"'name' must be a text, got a {type(value).__name__}")
    name = str(value)
    if len(name) > MAX_NAME_LENGTH:
        raise TrajectoryError(f"'name' has {len(name)} characters, more than "
                              f"{MAX_NAME_LENGTH}: {shortened(name, 40)}")
    return name


def _angle(entry: Mapping, key: str, what: str, default: float | None = None) -> float:
    """``key`` (rad) or ``key_deg`` (degrees) of ``entry``; exactly one of them."""
    has_rad, has_deg = key in entry, f"{key}_deg" in entry
    if has_rad and has_deg:
        raise TrajectoryError(f"{what}: give {key} or {key}_deg, not both")
    if has_rad:
        return finite_number(entry[key], f"{what} {key}")
    if has_deg:
        return math.radians(finite_number(entry[f"{key}_deg"], f"{what} {key}_deg"))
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


def _plateau(entry: Mapping, what: str, hold: float, angle: float | None = None,
             extra: frozenset[str] = frozenset()) -> tuple[float, float]:
    """``(hold s, angle rad)`` of a plateau's entry, which may have ``extra`` keys too.

    ``hold`` and ``angle`` are the defaults of a missing ``hold`` and angle (None: required).
    """
    _only(entry, {"angle", "angle_deg", "hold"} | extra, what)
    return (finite_number(entry.get("hold", hold), f"{what} hold"),
            _angle(entry, "angle", what, default=angle))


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
    name = trajectory_name(data.get("name", default_name))
    if "dt" in data:
        file_dt = finite_number(data["dt"], "dt")
        if dt is not None and not math.isclose(file_dt, dt, rel_tol=1e-9):
            raise TrajectoryError(f"the file is sampled at dt = {file_dt} s, the controller "
                                  f"runs at {dt} s")
        dt = file_dt
    dt = 1e-3 if dt is None else dt
    if preset == "waypoints":
        start = data.get("start", {})
        if not isinstance(start, dict):
            raise TrajectoryError(f"'start' must be a mapping, got {start!r}")
        plateaus, moves = [_plateau(start, "start", 0.5, 0.0)], []
        for i, seg in enumerate(_entries(data.get("segments"), "segments")):
            plateaus.append(_plateau(seg, f"segments[{i}]", 0.0, extra=frozenset({"move_time"})))
            if "move_time" not in seg:
                raise TrajectoryError(f"segments[{i}]: move_time is missing")
            moves.append(finite_number(seg["move_time"], f"segments[{i}] move_time"))
        return rest_move(plateaus, moves, dt, name=name)
    if preset == "rest_move":
        if "plateaus" not in data:
            if "move_time" in data:
                raise TrajectoryError("rest_move: move_time needs plateaus")
            return default_rest_move(dt, name)
        plateaus = [_plateau(p, f"plateaus[{i}]", 0.0)
                    for i, p in enumerate(_entries(data["plateaus"], "plateaus"))]
        move_time = data.get("move_time")
        if isinstance(move_time, list):
            moves = [finite_number(m, f"move_time[{i}]") for i, m in enumerate(move_time)]
        elif len(plateaus) > 1:
            moves = finite_number(move_time, "move_time")
        else:
            moves = []
        return rest_move(plateaus, moves, dt, name=name)
    for key in ("frequency", "cycles"):
        if key not in data:
            raise TrajectoryError(f"sine: {key} is missing")
    return sine(_angle(data, "amplitude", "sine"),
                finite_number(data["frequency"], "sine frequency"),
                finite_number(data["cycles"], "sine cycles"),
                _angle(data, "offset", "sine", default=0.0), dt, name=name)


def definition_data(text: str):
    """The contents of a trajectory file's YAML text (``load_yaml``'s bounds).

    Raises:
        TrajectoryError: the text is too long, not YAML, or YAML the stack does not read.
    """
    try:
        return load_yaml(text, "the trajectory definition")
    except InputError as exc:
        raise TrajectoryError(str(exc)) from None


def parse_trajectory_text(text: str, dt: float | None = None,
                          default_name: str = "trajectory") -> Trajectory:
    """The trajectory of a trajectory file's YAML text (``RunTrajectory.definition``)."""
    return trajectory_from_mapping(definition_data(text), dt, default_name)


def load_trajectory_file(path: str | Path, dt: float | None = None) -> Trajectory:
    """Read a trajectory file (module docstring); errors name the file."""
    return load_definition(path, lambda text, path: parse_trajectory_text(
        text, dt, default_name=path.stem))


def load_definition(path: str | Path, parse: Callable[[str, Path], T],
                    what: str = "trajectory file") -> T:
    """``parse(text, path)`` of the file at ``path``; every TrajectoryError names the file."""
    path = Path(path)
    try:
        text = read_regular_file(path, MAX_YAML_BYTES).decode()
    except (OSError, ValueError) as exc:  # ValueError: refused (InputError) or not UTF-8
        raise TrajectoryError(f"cannot read {what} {path}: {exc}") from None
    try:
        return parse(text, path)
    except TrajectoryError as exc:
        raise TrajectoryError(f"{path}: {exc}") from None

"""Robot descriptions: named joints, each with its profile and the gravity load it carries.

A robot is a YAML file (installed under ``share/pneumatic_joint_description/robots``)::

    name: cobot6
    joints:
      - name: shoulder_pitch
        profile: default_joint        # a profile name of joints/, or a profile file's path
        load: {mass: 0.6, length: 0.25, offset_deg: 0.0}

``load`` is optional: the gravity torque of the link the joint carries,
``tau_load(phi) = -m g l sin(phi + phi0)`` (mass m in kg, length l to the link's centre of
mass in m, phi0 the link's angle from the vertical at phi = 0). A single joint is a robot of
one joint without a load (:func:`single_joint_robot`). ROS-free.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from pneumatic_joint_description.bounded_input import shortened
from pneumatic_joint_description.profile import (
    JointProfile,
    ProfileError,
    load_profile,
    profile_directory,
    read_description,
)

#: Standard gravity, m/s².
GRAVITY = 9.80665
#: The largest share of a joint's drive torque its load may take at its peak: the rest is
#: what is left to move the link.
MAX_LOAD_SHARE = 0.5
#: A joint name: what sensor_msgs/JointState and trajectory_msgs carry (a ROS name token).
JOINT_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
#: Longest joint name, characters (ASCII: bytes). A joint's learned tables persist in a
#: directory named by it (``table_dir/<joint>``), and a file system's names have at most 255
#: bytes; a longer name would learn but never save.
MAX_JOINT_NAME = 255


class RobotError(ProfileError):
    """A robot file is missing or malformed, or a joint cannot carry its load."""


@dataclass(frozen=True)
class GravityLoad:
    """The gravity torque of the link a joint carries.

    Attributes:
        mass: Link mass, kg (> 0).
        length: Distance from the joint axis to the link's centre of mass, m (> 0).
        offset: The link's angle from the vertical at a joint angle of 0, rad.
    """

    mass: float
    length: float
    offset: float = 0.0

    @property
    def peak(self) -> float:
        """The largest magnitude of the torque, m g l, N m."""
        return self.mass * GRAVITY * self.length

    def torque(self, angle: float) -> float:
        """The load torque at joint angle ``angle`` (rad), N m: -m g l sin(angle + offset)."""
        return -self.peak * math.sin(angle + self.offset)


@dataclass(frozen=True)
class RobotJoint:
    """One joint of a robot: its name, its profile and its load (None: none)."""

    name: str
    profile: JointProfile
    load: GravityLoad | None = None


@dataclass(frozen=True)
class Robot:
    """A robot: its name and its joints, in order (the order of every per-joint array)."""

    name: str
    joints: tuple[RobotJoint, ...]

    @property
    def joint_names(self) -> list[str]:
        return [joint.name for joint in self.joints]


def single_joint_robot(profile: JointProfile, name: str = "joint") -> Robot:
    """The robot of one joint without a load: what a node without ``robot`` serves."""
    return Robot(profile.name, (RobotJoint(name, profile),))


def robot_directory() -> Path:
    """Directory of the robot descriptions: beside the joint profiles."""
    return profile_directory().parent / "robots"


def load_robot(name_or_path: str) -> Robot:
    """Load a robot by name (``cobot6``) or by the path of its YAML file.

    Raises:
        RobotError: the file is missing or malformed, a joint's profile is unknown, or a
            joint's load exceeds ``MAX_LOAD_SHARE`` of its drive's torque.
    """
    data, path = read_description(name_or_path, robot_directory(), "robot", RobotError)
    return robot_from_dict(data, str(path))


def robot_from_dict(data, where: str = "robot") -> Robot:
    """A robot from the contents of its file (``where`` names it in the errors)."""
    if not isinstance(data, dict) or set(data) != {"name", "joints"}:
        raise RobotError(f"{where}: a robot is a mapping of 'name' and 'joints'")
    joints = data["joints"]
    if not isinstance(joints, list) or not joints:
        raise RobotError(f"{where}: 'joints' must be a non-empty list")
    parsed = tuple(_joint(entry, f"{where}, joint {i + 1}") for i, entry in enumerate(joints))
    names = [joint.name for joint in parsed]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise RobotError(f"{where}: joint names must be unique, {duplicates} repeat")
    return Robot(str(data["name"]), parsed)


def _joint(entry, where: str) -> RobotJoint:
    if not isinstance(entry, dict) or not {"name", "profile"} <= set(entry) \
            or not set(entry) <= {"name", "profile", "load"}:
        raise RobotError(f"{where}: a joint is a mapping of 'name', 'profile' and an "
                         "optional 'load'")
    name = entry["name"]
    if not isinstance(name, str) or not JOINT_NAME.fullmatch(name):
        raise RobotError(f"{where}: joint name {shortened(repr(name), 80)} is not a name "
                         "(letters, digits, _)")
    if len(name) > MAX_JOINT_NAME:
        raise RobotError(f"{where}: joint name {shortened(name, 40)} has {len(name)} "
                         f"characters, more than {MAX_JOINT_NAME}: its table directory could "
                         "not be created")
    try:
        profile = load_profile(str(entry["profile"]))
    except ProfileError as exc:
        raise RobotError(f"{where} ({name}): {exc}") from None
    load = None if entry.get("load") is None else _load(entry["load"], f"{where} ({name})")
    if load is not None and load.peak > MAX_LOAD_SHARE * profile.max_torque:
        raise RobotError(
            f"{where} ({name}): its load's peak {load.peak:.3f} N m is more than "
            f"{MAX_LOAD_SHARE:.0%} of the drive's {profile.max_torque:.3f} N m "
            f"('{profile.name}'): the joint could not move its link")
    return RobotJoint(name, profile, load)


def _load(entry, where: str) -> GravityLoad:
    if not isinstance(entry, dict) or not {"mass", "length"} <= set(entry) \
            or not set(entry) <= {"mass", "length", "offset_deg"}:
        raise RobotError(f"{where}: a load is a mapping of 'mass' (kg), 'length' (m) and an "
                         "optional 'offset_deg'")
    values = {}
    for key in entry:
        value = entry[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise RobotError(f"{where}: load '{key}' must be a finite number, got {value!r}")
        values[key] = float(value)
    if values["mass"] <= 0.0 or values["length"] <= 0.0:
        raise RobotError(f"{where}: load mass and length must be > 0")
    return GravityLoad(values["mass"], values["length"],
                       math.radians(values.get("offset_deg", 0.0)))

"""Robot trajectories: one reference per joint of a robot, on one common time base.

A robot trajectory file has a section per joint of the robot, each a single joint's
trajectory file (``trajectory_file``), validated against that joint's profile::

    name: cobot6_wave             # optional (default: the robot's name)
    joints:
      shoulder_pitch:             # every joint of the robot, no other
        preset: rest_move
        move_time: 0.8
        plateaus:
          - {hold: 0.3, angle_deg: 0}
          - {hold: 0.5, angle_deg: 30}
          - {hold: 0.4, angle_deg: 0}
      elbow_pitch:
        preset: sine
        amplitude_deg: 20
        frequency: 1.0            # Hz
        cycles: 2

The joints' trajectories are sampled at one ``dt`` and padded to one length (``hold_to``): a
joint whose motion ends before the longest one's holds its end angle at rest, so sample ``k``
of every joint is control step ``k`` of a trial. A robot of one joint is a single joint: its
robot trajectory has that joint's trajectory and id, and a file or a request takes what a
single joint's takes. ROS-free (messages are duck-typed).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from pneumatic_joint_control.trajectory import (
    Trajectory,
    TrajectoryError,
    check_extent,
    validate,
)
from pneumatic_joint_control.trajectory_file import (
    definition_data,
    load_definition,
    trajectory_from_mapping,
    trajectory_name,
)
from pneumatic_joint_control.trajectory_generators import from_joint_trajectory
from pneumatic_joint_control.trajectory_request import (
    from_request,
    joint_trajectory_points,
    request_source,
)
from pneumatic_joint_control.trial_cycle import hold_to
from pneumatic_joint_description.robot import Robot


@dataclass(frozen=True, eq=False)
class RobotTrajectory:
    """The references of a robot's joints, sampled on one common time base.

    Attributes:
        name: Human-readable name (not part of the id).
        joint_names: The joints, in the robot's order.
        joints: Each joint's trajectory, in the order of ``joint_names``, all sampled at one
            ``dt`` with one sample count.

    Equality is identity; compare ``trajectory_id`` for "same motion".
    """

    name: str
    joint_names: tuple[str, ...]
    joints: tuple[Trajectory, ...]
    _id: str = field(init=False, repr=False)

    def __post_init__(self) -> None:
        names, joints = tuple(self.joint_names), tuple(self.joints)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "joints", joints)
        if not joints or len(names) != len(joints):
            raise TrajectoryError("a robot trajectory needs one trajectory per joint name (at "
                                  f"least one), got {len(names)} names and {len(joints)} "
                                  "trajectories")
        if len(set(names)) != len(names):
            raise TrajectoryError(f"the joint names of a robot trajectory repeat: {list(names)}")
        if len({traj.dt for traj in joints}) != 1:
            raise TrajectoryError("the joints' trajectories must share one sample period, got "
                                  f"{_per_joint(names, [traj.dt for traj in joints])} s")
        if len({traj.samples for traj in joints}) != 1:
            raise TrajectoryError(
                "the joints' trajectories must have one sample count (hold_to pads them), "
                f"got {_per_joint(names, [traj.samples for traj in joints])}")
        if len(joints) == 1:
            # A robot of one joint is a single joint: what was learned for it stays its own.
            identity = joints[0].trajectory_id
        else:
            digest = hashlib.sha256()
            for name, traj in zip(names, joints, strict=True):
                # A joint name has no NUL and an id has 16 digits: the bytes read back one way.
                digest.update(name.encode() + b"\0" + traj.trajectory_id.encode())
            identity = digest.hexdigest()[:16]
        object.__setattr__(self, "_id", identity)

    @property
    def dt(self) -> float:
        """Sample period of every joint, s."""
        return self.joints[0].dt

    @property
    def samples(self) -> int:
        """Number of samples N of every joint."""
        return self.joints[0].samples

    @property
    def duration(self) -> float:
        """Time from the first to the last sample, (N - 1) dt, s."""
        return self.joints[0].duration

    @property
    def tracked(self) -> int:
        """Samples of the requested motion (of trial cycles: before the returns), as joint 0's.

        The joints' requested motions share one time base, so this is every joint's.
        """
        return self.joints[0].tracked

    @property
    def trajectory_id(self) -> str:
        """First 16 hex digits of the SHA-256 over the joint names and their trajectory ids.

        For a robot of one joint: that joint's ``Trajectory.trajectory_id``.
        """
        return self._id


def _per_joint(names: Sequence[str], values: Sequence) -> str:
    return ", ".join(f"{name}: {value}" for name, value in zip(names, values, strict=True))


@contextmanager
def _of_joint(name: str) -> Iterator[None]:
    """Prefix a TrajectoryError with the joint it is about."""
    try:
        yield
    except TrajectoryError as exc:
        raise TrajectoryError(f"joint {name!r}: {exc}") from None


def robot_trajectory_from_mapping(data, robot: Robot, dt: float,
                                  max_duration: float) -> RobotTrajectory:
    """The robot trajectory of a parsed robot trajectory file (module docstring).

    Args:
        data: The file's top-level mapping; for a robot of one joint, a single joint's
            trajectory file's too (``trajectory_file``), that joint's section.
        robot: The robot it is for: every joint needs a section, validated against its profile.
        dt: Sample period, s; a section whose ``dt`` differs is refused.
        max_duration: Longest allowed trajectory of a joint, s.

    Returns:
        The joints' trajectories on a common time base, in the robot's joint order.

    Raises:
        TrajectoryError: a malformed file, a joint without a section, a section for no joint
            of the robot, or a section that its joint refuses (prefixed with the joint's name).
    """
    if len(robot.joints) == 1 and isinstance(data, dict) and "joints" not in data:
        # A single joint's file: the one section, named as a single joint's file names it.
        data = {"name": data.get("name", "trajectory"), "joints": {robot.joint_names[0]: data}}
    if not isinstance(data, dict) or "joints" not in data or not set(data) <= {"name", "joints"}:
        raise TrajectoryError("a robot trajectory file is a mapping of 'joints' (a section per "
                              "joint) and an optional 'name'")
    sections = data["joints"]
    if not isinstance(sections, dict):
        raise TrajectoryError("'joints' must be a mapping of each joint's name to its "
                              f"trajectory, got {sections!r}")
    names = robot.joint_names
    unknown = [name for name in sections if name not in names]
    if unknown:
        raise TrajectoryError(f"{unknown} are no joints of robot '{robot.name}' (its joints: "
                              f"{names})")
    missing = [name for name in names if name not in sections]
    if missing:
        raise TrajectoryError(f"joints {missing} of robot '{robot.name}' have no section; every "
                              "joint needs one")
    name = trajectory_name(data.get("name", robot.name))
    joints = []
    for joint in robot.joints:
        with _of_joint(joint.name):
            traj = trajectory_from_mapping(sections[joint.name], dt, default_name=name)
            validate(traj, joint.profile, max_duration)
        joints.append(traj)
    # A shorter motion waits at its end for the longest (which is kept itself: its id too).
    longest = max(traj.samples for traj in joints)
    return RobotTrajectory(name, tuple(names), tuple(hold_to(traj, longest) for traj in joints))


def load_robot_trajectory_file(path: str | Path, robot: Robot, dt: float,
                               max_duration: float) -> RobotTrajectory:
    """Read a robot trajectory file (module docstring); errors name the file."""
    return load_definition(path, lambda text, _path: robot_trajectory_from_mapping(
        definition_data(text), robot, dt, max_duration), "robot trajectory file")


def robot_trajectory_of_request(request, robot: Robot, dt: float,
                                max_duration: float) -> RobotTrajectory:
    """Build and validate the robot trajectory a ``RunTrajectory`` request asks for.

    Exactly one of (sizes checked before anything is built):

    - ``joint_trajectory`` with points: its ``joint_names`` are the robot's joints, each once,
      in any order (empty for a robot of one joint), and every point has a position per joint
      and a velocity per joint or none; each joint's column is joined like a single joint's.
    - ``definition``: a robot trajectory file's text (``robot_trajectory_from_mapping``).
    - a ``preset`` with its ``parameters`` (``from_request``): every joint runs it.

    Args:
        request: The request (duck-typed ``RunTrajectory.Request``).
        robot: The robot it is for: every joint's trajectory is validated against its profile.
        dt: Sample period, s.
        max_duration: Longest allowed trajectory, s.

    Returns:
        The joints' trajectories on a common time base, in the robot's joint order.

    Raises:
        TrajectoryError: the reason, as a user should read it (prefixed with the joint's name
            where one joint refuses its trajectory).
    """
    source = request_source(request)
    if source == "joint_trajectory":
        return _of_joint_trajectory(request.joint_trajectory, robot, dt, max_duration)
    if source == "definition":
        return robot_trajectory_from_mapping(definition_data(request.definition), robot, dt,
                                             max_duration)
    joints = []
    for joint in robot.joints:
        with _of_joint(joint.name):
            joints.append(from_request(request.preset, request.parameters,
                                       request.waypoint_times, request.waypoint_angles,
                                       joint.profile, dt, max_duration))
    return RobotTrajectory(joints[0].name, tuple(robot.joint_names), tuple(joints))


def _of_joint_trajectory(jt, robot: Robot, dt: float, max_duration: float) -> RobotTrajectory:
    names = list(jt.joint_names)
    if not names and len(robot.joints) == 1:
        names = robot.joint_names  # an unnamed column is the one joint's, as for a single joint
    if len(names) != len(robot.joints) or set(names) != set(robot.joint_names):
        raise TrajectoryError(f"joint_trajectory names joints {names}; robot '{robot.name}' "
                              f"has {robot.joint_names} (each once, in any order)")
    times, positions, velocities = joint_trajectory_points(jt, names)
    check_extent(times[-1], dt, max_duration, "joint_trajectory")
    column = {name: j for j, name in enumerate(names)}
    joints = []
    for joint in robot.joints:
        j = column[joint.name]
        with _of_joint(joint.name):
            traj = from_joint_trajectory(times, positions[j], velocities[j], dt)
            validate(traj, joint.profile, max_duration)
        joints.append(traj)
    # Every column has the points' times: one sample count already.
    return RobotTrajectory(joints[0].name, tuple(robot.joint_names), tuple(joints))

"""Which robot a node serves: the ``robot`` parameter, or a robot of one joint.

Every plant, controller and ILC node serves a robot. ``robot`` (the group ``robot_node`` of
``params/robot_parameters.yaml``, ``ROBOT_NODE_SCHEMA``) names its description; empty, the
robot is one joint described by the node's per-joint parameters (the joint profile, its
name, its initial state and load). ROS-free: the nodes' parameter modules build the schemas.
"""

from __future__ import annotations

from pneumatic_joint_description.profile import JointProfile, load_profile
from pneumatic_joint_description.robot import Robot, load_robot, single_joint_robot

#: The schema file (package, path) of the group ``robot_node``: ``robot``, which robot.
ROBOT_NODE_SCHEMA = ("pneumatic_joint_description", "params/robot_parameters.yaml")


def node_robot(params) -> Robot:
    """The robot a node serves: ``params.robot``'s description, or one joint.

    With ``params.robot`` empty: the one joint of ``params.profile``, named
    ``params.joint_name``.

    Raises:
        ProfileError: the description or the profile cannot be loaded.
    """
    if params.robot:
        return load_robot(params.robot)
    profile: JointProfile = load_profile(params.profile)
    return single_joint_robot(profile, params.joint_name)

"""The controller node's parameters: ``params/controller_parameters.yaml`` and shared groups.

The shared groups are those of the realtime nodes and of the controller gains.
"""

from __future__ import annotations

from functools import cache

from pneumatic_joint_control.gain_parameters import GAIN_NAMES, gain_parameters
from pneumatic_joint_control.trial_cycle import DEFAULT_RETURN_HOLD
from pneumatic_joint_description.robot_node_parameters import PER_JOINT, ROBOT_NODE_SCHEMA
from pneumatic_joint_runtime.managed_node import managed_node_parameters
from pneumatic_joint_runtime.member_topics import membership_parameters
from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema
from pneumatic_joint_runtime.realtime_parameters import realtime_parameters


@cache
def controller_parameters() -> ParameterSchema:
    """The schema of the controller node; ``return_hold``'s default is the trial cycle's."""
    own = package_schema("pneumatic_joint_control", "params/controller_parameters.yaml",
                         {"return_hold": {"default_value": DEFAULT_RETURN_HOLD}})
    return own.including(managed_node_parameters(), realtime_parameters(), gain_parameters(),
                         membership_parameters())


#: ``gains_file`` of the robot nodes (they have no gain parameters).
ROBOT_GAINS_FILE = (
    "Controller gains YAML (a path, or package://<package>/<path>): overrides of the built-in "
    "gains, per joint profile under 'profiles'; every joint takes the gains of its profile. "
    "Empty: the built-in gains for every joint.")


@cache
def robot_controller_parameters() -> ParameterSchema:
    """The robot controller node's schema: the controller's, ``robot`` for the per-joint ones.

    No gain parameters: every joint's gains are ``gains_file``'s for its profile.
    """
    return controller_parameters().serving_many(
        "robot_controller", package_schema(*ROBOT_NODE_SCHEMA), (*PER_JOINT, *GAIN_NAMES),
        {"gains_file": ROBOT_GAINS_FILE})

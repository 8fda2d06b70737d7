"""The controller node's parameters: ``params/controller_parameters.yaml`` and shared groups.

The shared groups are those of the robot nodes, the realtime nodes and the controller gains.
"""

from __future__ import annotations

from functools import cache

from pneumatic_joint_control.gain_parameters import gain_parameters
from pneumatic_joint_control.trial_cycle import DEFAULT_RETURN_HOLD
from pneumatic_joint_description.robot_node_parameters import ROBOT_NODE_SCHEMA
from pneumatic_joint_runtime.managed_node import managed_node_parameters
from pneumatic_joint_runtime.member_topics import membership_parameters
from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema
from pneumatic_joint_runtime.realtime_parameters import realtime_parameters


@cache
def controller_parameters() -> ParameterSchema:
    """The schema of the controller node; ``return_hold``'s default is the trial cycle's."""
    own = package_schema("pneumatic_joint_control", "params/controller_parameters.yaml",
                         {"return_hold": {"default_value": DEFAULT_RETURN_HOLD}})
    return own.including(package_schema(*ROBOT_NODE_SCHEMA), managed_node_parameters(),
                         realtime_parameters(), gain_parameters(), membership_parameters())

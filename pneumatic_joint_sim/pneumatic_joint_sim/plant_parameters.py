"""The plant node's parameters: ``params/plant_parameters.yaml`` and the shared groups.

The shared groups are those of the robot nodes, of the lifecycle nodes, of the realtime nodes
and of the stack's members (the key file).
"""

from __future__ import annotations

from functools import cache

from pneumatic_joint_description.robot_node_parameters import ROBOT_NODE_SCHEMA
from pneumatic_joint_runtime.managed_node import managed_node_parameters
from pneumatic_joint_runtime.member_topics import membership_parameters
from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema
from pneumatic_joint_runtime.realtime_parameters import realtime_parameters


@cache
def plant_parameters() -> ParameterSchema:
    """The schema of the plant node (every default is the schema file's)."""
    return package_schema("pneumatic_joint_sim", "params/plant_parameters.yaml").including(
        package_schema(*ROBOT_NODE_SCHEMA), managed_node_parameters(), realtime_parameters(),
        membership_parameters())

"""The plant node's parameters: ``params/plant_parameters.yaml`` and the shared groups.

The shared groups are those of the lifecycle nodes, of the realtime nodes and of the
stack's members (the key file).
"""

from __future__ import annotations

from functools import cache

from pneumatic_joint_runtime.managed_node import managed_node_parameters
from pneumatic_joint_runtime.member_topics import membership_parameters
from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema
from pneumatic_joint_runtime.realtime_parameters import realtime_parameters
from pneumatic_joint_runtime.robot_parameters import robot_schema


@cache
def plant_parameters() -> ParameterSchema:
    """The schema of the plant node (every default is the schema file's)."""
    return package_schema("pneumatic_joint_sim", "params/plant_parameters.yaml").including(
        managed_node_parameters(), realtime_parameters(), membership_parameters())


@cache
def robot_plant_parameters() -> ParameterSchema:
    """The schema of the robot plant node: the plant's, ``robot`` for the per-joint ones."""
    return robot_schema(plant_parameters(), "robot_plant")

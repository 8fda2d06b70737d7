"""The parameters of the nodes that serve a whole robot: the shared group ``robot_node``."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema

#: Parameters of the single-joint nodes that the robot's description gives per joint.
PER_JOINT = ("profile", "joint_name", "initial_angle_deg", "initial_pressure_1_pa",
             "initial_pressure_2_pa", "load_torque")


@cache
def robot_parameters() -> ParameterSchema:
    """The shared group ``robot_node`` (``robot``: which robot the node serves)."""
    return package_schema("pneumatic_joint_runtime", "params/robot_parameters.yaml")


def robot_schema(joint_schema: ParameterSchema, name: str, without: tuple[str, ...] = (),
                 descriptions: dict[str, str] | None = None) -> ParameterSchema:
    """A single-joint node's schema for the node ``name`` of a robot.

    ``robot`` replaces the per-joint parameters (``PER_JOINT``) and those in ``without``;
    ``descriptions`` replaces the descriptions of parameters that mean more for a robot.
    """
    kept = joint_schema.without(p for p in (*PER_JOINT, *without) if p in joint_schema)
    described = tuple(replace(p, description=(descriptions or {}).get(p.name, p.description))
                      for p in kept.parameters)
    return replace(kept, name=name, parameters=described).including(robot_parameters())

"""The recorder node's parameters: ``params/recorder_parameters.yaml``.

With the storage presets of the bag writer and the stack's topics as the default ``topics``.
"""

from __future__ import annotations

from functools import cache

from pneumatic_joint_recorder.bag_writer import DEFAULT_STORAGE_PRESET, STORAGE_PRESETS
from pneumatic_joint_recorder.stack_topics import STACK_TOPIC_TYPES
from pneumatic_joint_runtime.member_topics import membership_parameters
from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema


@cache
def recorder_parameters() -> ParameterSchema:
    """The schema of the recorder node."""
    return package_schema("pneumatic_joint_recorder", "params/recorder_parameters.yaml", {
        "topics": {"default_value": list(STACK_TOPIC_TYPES)},
        "storage_preset": {"default_value": DEFAULT_STORAGE_PRESET,
                           "validation": {"one_of<>": [list(STORAGE_PRESETS)]}}}
    ).including(membership_parameters())

"""The parameters every node with a realtime loop has (``params/realtime_parameters.yaml``).

They are its scheduling priority and the period of its loop_timing report.
"""

from __future__ import annotations

from functools import cache

from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema


@cache
def realtime_parameters() -> ParameterSchema:
    """The shared group ``realtime_node``, for the schemas of the realtime nodes."""
    return package_schema("pneumatic_joint_runtime", "params/realtime_parameters.yaml")

"""The ILC node's parameters: ``params/ilc_parameters.yaml`` with the controller gains' group.

Also the defaults its cores own (the learner's disturbance rule, the laws' default law and "not
set" values).
"""

from __future__ import annotations

from functools import cache

from pneumatic_joint_control.gain_parameters import gain_parameters
from pneumatic_joint_description.robot_node_parameters import ROBOT_NODE_SCHEMA
from pneumatic_joint_ilc.law_config import DEFAULT_LAW, LAW_DEFAULTS, UNSET
from pneumatic_joint_ilc.learner import DEFAULT_DISTURBANCE_LIMIT, DEFAULT_DISTURBANCE_RATIO
from pneumatic_joint_runtime.managed_node import managed_node_parameters
from pneumatic_joint_runtime.member_topics import membership_parameters
from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema

#: The parameters of the learning law (settable at run time: the law is rebuilt).
LAW_PARAMETERS = ("law", *UNSET)


@cache
def ilc_parameters() -> ParameterSchema:
    """The schema of the ILC node."""
    supplied = {
        "disturbance_ratio": {"default_value": DEFAULT_DISTURBANCE_RATIO},
        "disturbance_limit": {"default_value": DEFAULT_DISTURBANCE_LIMIT},
        "law": {"default_value": DEFAULT_LAW,
                "validation": {"one_of<>": [sorted(LAW_DEFAULTS)]}},
        **{name: {"default_value": value} for name, value in UNSET.items()},
    }
    return package_schema("pneumatic_joint_ilc", "params/ilc_parameters.yaml",
                          supplied).including(package_schema(*ROBOT_NODE_SCHEMA),
                                             managed_node_parameters(), gain_parameters(),
                                             membership_parameters())

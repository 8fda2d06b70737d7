"""Declaring a node's parameters from its schema (``parameter_schema``), and enforcing it.

Each parameter gets a full ParameterDescriptor: its description, read-only flag, type, range
(inclusive bounds; a lower limit alone reaches to infinity) and its validation in words as the
additional constraints. rclpy enforces type, range and read-only flag on every set (``ros2
param set``) and answers a violation with the reason; the rest of the validation (a strict
lower limit, allowed values) is checked in a set-parameters callback here, with a reason of
the same kind. A value given at start-up under a name the node does not declare but that is
close to one it does (``kpp`` for ``kp``) is warned about, naming the parameter meant.

The node reads its parameters as one typed object (``typed_parameters``), which a
:class:`ParameterListener` keeps current: every accepted set replaces it by a copy with the
new values.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from dataclasses import replace

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.node import Node

from pneumatic_joint_runtime.parameter_schema import ParameterDefinition, ParameterSchema
from pneumatic_joint_runtime.typed_parameters import typed_parameters, typed_values

_TYPES = {"bool": ParameterType.PARAMETER_BOOL, "int": ParameterType.PARAMETER_INTEGER,
          "double": ParameterType.PARAMETER_DOUBLE, "string": ParameterType.PARAMETER_STRING,
          "string_array": ParameterType.PARAMETER_STRING_ARRAY}


def descriptor(definition: ParameterDefinition) -> ParameterDescriptor:
    """The ParameterDescriptor of ``definition``."""
    desc = ParameterDescriptor(description=definition.description,
                               read_only=definition.read_only, type=_TYPES[definition.type],
                               additional_constraints=definition.constraint())
    lower, upper = definition.lower, definition.upper
    if lower is not None and definition.type == "double":
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(lower[0]), to_value=math.inf if upper is None else float(upper),
            step=0.0)]
    elif lower is not None:  # an int parameter's bounds
        desc.integer_range = [IntegerRange(from_value=lower[0], to_value=upper, step=1)]
    return desc


class ParameterListener:
    """The typed object of a node's declared parameters, kept current.

    As generate_parameter_library's ``ParamListener``: ``params`` is the object
    (``typed_parameters``: ``params.mode``) of the values declared, and after every accepted
    set a copy with the new values (``dataclasses.replace``, checked as the first one was).
    """

    def __init__(self, schema: ParameterSchema, values: Mapping[str, object]) -> None:
        self.schema = schema
        self.params = typed_parameters(schema, values)

    def update(self, changes: Mapping[str, object]) -> None:
        """Take the set values ``changes`` (by name) of parameters of the schema."""
        self.params = replace(self.params, **typed_values(self.schema, changes))


def declare_parameters(node: Node, schema: ParameterSchema,
                       replacements: Mapping[str, object] | None = None,
                       on_set: Callable[[dict], str | None] | None = None) -> ParameterListener:
    """Declare the parameters of ``schema`` on ``node``; their typed object's listener.

    Args:
        node: The node.
        schema: Its parameters (or a part of them).
        replacements: Values that replace the defaults and any value given at start-up, by
            name (a gains file's values replace the gain parameters').
        on_set: Called with the changed values (by name) of a valid set after the declaration;
            a reason it returns refuses the set (the node's own checks, e.g. that a learning
            law converges).

    Raises:
        ValueError: naming the parameter, when a value given at start-up (``-p``, a parameter
            file) is of the wrong type or fails the validation: a node must not start with a
            setting it would refuse.
    """
    declared = False

    def validate(params) -> SetParametersResult:
        changes = {p.name: p.value for p in params if p.name in schema}
        for name, value in changes.items():
            reason = schema[name].check(value)
            if reason is not None:
                return SetParametersResult(successful=False, reason=reason)
        if declared and changes and on_set is not None:
            reason = on_set(changes)
            if reason is not None:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(validate)
    replacements = replacements or {}
    values = {}
    for definition in schema.parameters:
        replaced = definition.name in replacements
        value = replacements[definition.name] if replaced else definition.default
        try:
            param = node.declare_parameter(
                definition.name, list(value) if definition.type == "string_array" else value,
                descriptor(definition), ignore_override=replaced)
        except Exception as exc:  # rclpy raises several types for type and value violations
            raise ValueError(f"parameter {definition.name}: {exc}") from None
        values[definition.name] = param.value
    declared = True
    listener = ParameterListener(schema, values)
    node.add_post_set_parameters_callback(lambda params: listener.update(
        {p.name: p.value for p in params if p.name in schema}))
    return listener


#: How alike a name given at start-up and a declared one must be to call the first a misspelling
#: (difflib's ratio: 0.8 takes ``kpp`` for ``kp`` and ``rest_tme`` for ``rest_time``; no two
#: parameters of the stack's nodes are that alike).
MISSPELLING_RATIO = 0.8


def misspelt_overrides(node: Node) -> list[str]:
    """Warnings for misspelt parameter names given at start-up (a parameter file, ``-p``).

    A misspelling names no parameter of ``node`` but is close to one that it declares. A name
    close to none of the node's may be another node's (a parameter file's ``/**:`` section goes
    to every node), so it is not warned about.
    """
    declared = list(node._parameters)  # rclpy has no public view of either
    warnings = []
    for name in sorted(set(node._parameter_overrides) - set(declared)):
        meant = difflib.get_close_matches(name, declared, n=1, cutoff=MISSPELLING_RATIO)
        if meant:
            warnings.append(f"parameter '{name}' given at start-up is not a parameter of this "
                            f"node and is ignored: did you mean '{meant[0]}'?")
    return warnings


"""Declaring node parameters with descriptions, ranges and allowed values.

rclpy enforces a ParameterDescriptor's type, range and read-only flag when a parameter is set
at runtime (``ros2 param set``), and answers a violation with the reason. Allowed string values
are not part of the descriptor, so they are checked in a set-parameters callback here.
"""

from __future__ import annotations

from dataclasses import dataclass

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: its default (which fixes its type), its meaning and what it may be."""

    name: str
    default: bool | int | float | str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = False

    def descriptor(self) -> ParameterDescriptor:
        text = self.description
        if self.choices:
            text += f" One of: {', '.join(self.choices)}."
        desc = ParameterDescriptor(description=text, read_only=self.read_only)
        if self.minimum is not None and isinstance(self.default, float):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(self.minimum), to_value=float(self.maximum), step=0.0)]
        elif self.minimum is not None and isinstance(self.default, int) \
                and not isinstance(self.default, bool):
            desc.integer_range = [IntegerRange(
                from_value=int(self.minimum), to_value=int(self.maximum), step=1)]
        return desc


def declare_parameters(node: Node, specs: list[ParamSpec]) -> dict:
    """Declare ``specs`` on ``node`` and return their values, by name.

    Raises ValueError naming the parameter when a value given at start-up (``-p``) is out of
    its range or not one of its choices: a node must not start with a setting it would refuse.
    """
    by_name = {s.name: s for s in specs}

    def check_choices(params) -> SetParametersResult:
        for param in params:
            spec = by_name.get(param.name)
            if spec and spec.choices and param.value not in spec.choices:
                return SetParametersResult(
                    successful=False,
                    reason=f"{param.name} must be one of {list(spec.choices)}, "
                           f"got {param.value!r}")
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(check_choices)
    values = {}
    for spec in specs:
        try:
            param = node.declare_parameter(spec.name, spec.default, spec.descriptor())
        except Exception as exc:  # rclpy raises several types for range and type violations
            raise ValueError(f"parameter {spec.name}: {exc}") from None
        value = param.value
        if spec.choices and value not in spec.choices:
            raise ValueError(f"parameter {spec.name} must be one of {list(spec.choices)}, "
                             f"got {value!r}")
        values[spec.name] = value
    return values

"""The controller gains as plain values by name: what the gain parameters and a run event carry.

A value per field of ``ControllerGains``, a float; ``torque_limit`` None (automatic) is 0.0.
ROS-free: the ILC's core reads a run's gains with it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields

from pneumatic_joint_control.joint_controller import ControllerGains

#: The gains' names: the fields of ControllerGains.
GAIN_NAMES = tuple(f.name for f in fields(ControllerGains))
#: The value of ``torque_limit`` that stands for None (automatic).
AUTOMATIC_TORQUE_LIMIT = 0.0


def gain_values(gains: ControllerGains) -> dict[str, float]:
    """``gains`` as values, by name."""
    values = {name: getattr(gains, name) for name in GAIN_NAMES}
    if values["torque_limit"] is None:
        values["torque_limit"] = AUTOMATIC_TORQUE_LIMIT
    return {name: float(value) for name, value in values.items()}


def gains_of(values: Mapping[str, float]) -> ControllerGains:
    """The gains that ``values`` (by name) describe.

    Raises:
        GainsError: an invalid value (a non-finite gain).
    """
    gains = {name: values[name] for name in GAIN_NAMES}
    if gains["torque_limit"] == AUTOMATIC_TORQUE_LIMIT:
        gains["torque_limit"] = None
    return ControllerGains(**gains)

"""The live view's channels: the topics of one joint stack as JSON, each with its JSON Schema.

A message becomes a dict with the message's own field names (``/joint_states.position[0]``,
``/trial_result.e_max[0]``: a per-joint field is an array in the robot's joint order; a
trial_sample chunk's is sample-major, ``/trial_sample.reference[0]`` its first sample of the
first joint), so that a Foxglove layout's message paths fit the live view and a recorded bag
alike. Nothing here
imports ROS: a message is read by its field names, so any
object with those attributes converts.

The schemas use only what Foxglove's JSON Schema reader takes: one ``type`` per property
(``object``, ``array`` of one item type, ``number``, ``integer``, ``boolean``, ``string``).
JSON has no NaN or infinity, so a float that is not finite is sent as ``null``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass


def finite_or_none(value: float) -> float | None:
    """``value`` as a float, or None (JSON ``null``) when it is NaN or infinite."""
    number = float(value)
    return number if math.isfinite(number) else None


def header_dict(header) -> dict:
    """A std_msgs/Header as ``{"stamp": {"sec", "nanosec"}, "frame_id"}``."""
    return {"stamp": {"sec": int(header.stamp.sec), "nanosec": int(header.stamp.nanosec)},
            "frame_id": str(header.frame_id)}


_STAMP_SCHEMA = {"type": "object", "properties": {"sec": {"type": "integer"},
                                                  "nanosec": {"type": "integer"}}}

#: Each kind of field: (its JSON Schema, the conversion of a field's value into it).
FIELD_KINDS: dict[str, tuple[dict, Callable]] = {
    "integer": ({"type": "integer"}, int),
    "number": ({"type": "number"}, finite_or_none),
    "boolean": ({"type": "boolean"}, bool),
    "string": ({"type": "string"}, str),
    "number[]": ({"type": "array", "items": {"type": "number"}},
                 lambda values: [finite_or_none(v) for v in values]),
    "integer[]": ({"type": "array", "items": {"type": "integer"}},
                  lambda values: [int(v) for v in values]),
    "string[]": ({"type": "array", "items": {"type": "string"}},
                 lambda values: [str(v) for v in values]),
    "bytes": ({"type": "array", "items": {"type": "integer"}},
              lambda values: [int(v) for v in values]),
    "header": ({"type": "object", "properties": {"stamp": _STAMP_SCHEMA,
                                                 "frame_id": {"type": "string"}}},
               header_dict),
}


@dataclass(frozen=True)
class MessageFormat:
    """One ROS message type as a JSON channel.

    Attributes:
        type_name: The ROS type, ``package/msg/Name``: the schema's title, which Foxglove
            shows as the channel's schema name.
        fields: Field name -> kind (a key of :data:`FIELD_KINDS`), every field of the message.
    """

    type_name: str
    fields: dict[str, str]

    def schema(self) -> dict:
        """The JSON Schema of the dicts :meth:`to_dict` makes."""
        return {"title": self.type_name, "type": "object",
                "properties": {name: FIELD_KINDS[kind][0] for name, kind in self.fields.items()}}

    def to_dict(self, msg) -> dict:
        """``msg`` (anything with the message's fields as attributes) as a dict of the schema."""
        return {name: FIELD_KINDS[kind][1](getattr(msg, name))
                for name, kind in self.fields.items()}


JOINT_STATE = MessageFormat("sensor_msgs/msg/JointState", {
    "header": "header", "name": "string[]", "position": "number[]", "velocity": "number[]",
    "effort": "number[]"})
TRIAL_SAMPLE = MessageFormat("pneumatic_joint_msgs/msg/TrialSample", {
    "header": "header", "source": "integer", "trial": "integer", "k_first": "integer",
    "count": "integer", "trajectory_id": "string", "reference": "number[]",
    "angle": "number[]", "error": "number[]", "feedforward_torque": "number[]",
    "feedback_torque": "number[]", "mac": "bytes"})
TRIAL_RESULT = MessageFormat("pneumatic_joint_msgs/msg/TrialResult", {
    "header": "header", "source": "integer", "trial": "integer", "trajectory_id": "string",
    "name": "string[]", "joint_trajectory_id": "string[]", "learning": "boolean",
    "samples": "integer", "expected_samples": "integer", "complete": "boolean",
    "abort_reason": "string", "e_max": "number[]", "e_rms": "number[]",
    "table_trial": "integer[]", "table_source": "string[]", "start_angle_error": "number[]",
    "start_velocity": "number[]", "foreign_messages": "integer", "mac": "bytes"})
RUN_EVENT = MessageFormat("pneumatic_joint_msgs/msg/RunEvent", {
    "header": "header", "source": "integer", "event": "string", "trajectory_id": "string",
    "repetitions": "integer", "samples": "integer", "tracked_samples": "integer",
    "sample_period": "number", "learning": "boolean", "message": "string", "kp": "number[]",
    "ki": "number[]", "kd": "number[]", "pressure_gain": "number[]", "torque_limit": "number[]",
    "pressure_margin": "number[]", "integral_deadband": "number[]", "mac": "bytes"})
FEEDFORWARD_TABLE = MessageFormat("pneumatic_joint_msgs/msg/FeedforwardTable", {
    "header": "header", "trajectory_id": "string", "trial": "integer", "sample_period": "number",
    "law": "string", "name": "string[]", "delay": "integer[]", "convergence_bound": "number[]",
    "samples": "integer", "torque": "number[]", "mac": "bytes"})

#: The topics the live view serves (relative to the stack's namespace) and their formats.
LIVE_TOPICS: dict[str, MessageFormat] = {
    "joint_states": JOINT_STATE,
    "trial_sample": TRIAL_SAMPLE,
    "trial_result": TRIAL_RESULT,
    "run_event": RUN_EVENT,
    "feedforward_table": FEEDFORWARD_TABLE,
}

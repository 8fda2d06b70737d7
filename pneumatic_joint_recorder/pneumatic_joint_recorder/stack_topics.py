"""The topics of a stack and the message type the stack sends on each.

The recorder's default ``topics``. A stack topic is recorded with the stack's type only: a
publisher of another type on it (a script's ``std_msgs/String`` on ``plant_state``) is warned
about and not subscribed to, whichever appeared first.
"""

from __future__ import annotations

_MSG = "pneumatic_joint_msgs/msg"

#: Relative names (resolved in the recorder's namespace) and ``/clock``, in recording order.
STACK_TOPIC_TYPES: dict[str, str] = {
    "plant_state": f"{_MSG}/PlantState",
    "valve_command": f"{_MSG}/ValveCommand",
    "joint_states": "sensor_msgs/msg/JointState",
    "trial_sample": f"{_MSG}/TrialSample",
    "trial_result": f"{_MSG}/TrialResult",
    "feedforward_table": f"{_MSG}/FeedforwardTable",
    "run_event": f"{_MSG}/RunEvent",
    "loop_timing": f"{_MSG}/LoopTiming",
    "/clock": "rosgraph_msgs/msg/Clock",
}


def stack_type(name: str, resolved: str) -> str | None:
    """The stack's type of a wanted topic, or None for a topic not of the stack.

    ``name`` is the topic as the ``topics`` parameter gives it, ``resolved`` its full name: a
    stack topic by either or by the last part of the full name (``plant_state`` remapped
    elsewhere, ``/wrist/plant_state`` given in full, ``/clock``; not ``/wrist/clock``).
    """
    for key in (name, resolved, resolved.rsplit("/", 1)[-1]):
        if key in STACK_TOPIC_TYPES:
            return STACK_TOPIC_TYPES[key]
    return None

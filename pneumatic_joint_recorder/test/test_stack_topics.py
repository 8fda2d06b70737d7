"""Which wanted topics are the stack's, and of which type."""

from __future__ import annotations

import pytest

from pneumatic_joint_recorder.recorder_parameters import recorder_parameters
from pneumatic_joint_recorder.stack_topics import STACK_TOPIC_TYPES, stack_type


def test_the_default_topics_are_the_stacks():
    assert list(recorder_parameters()["topics"].default) == list(STACK_TOPIC_TYPES)


@pytest.mark.parametrize(("name", "resolved", "expected"), [
    ("plant_state", "/plant_state", "pneumatic_joint_msgs/msg/PlantState"),
    ("plant_state", "/somewhere/else", "pneumatic_joint_msgs/msg/PlantState"),  # remapped
    ("/wrist/plant_state", "/wrist/plant_state", "pneumatic_joint_msgs/msg/PlantState"),
    ("robot_state", "/robot_state", None),  # no topic of the stack
    ("joint_states", "/wrist/joint_states", "sensor_msgs/msg/JointState"),
    ("/clock", "/clock", "rosgraph_msgs/msg/Clock"),
    ("clock", "/wrist/clock", None),  # a namespaced clock is not the stack's /clock
    ("camera/image", "/camera/image", None),
])
def test_a_stack_topic_is_known_by_its_name(name, resolved, expected):
    assert stack_type(name, resolved) == expected


def test_every_stack_type_is_installed():
    """Each type names a message class the recorder can subscribe with."""
    import importlib

    for type_name in STACK_TOPIC_TYPES.values():
        package, namespace, name = type_name.split("/")
        assert hasattr(importlib.import_module(f"{package}.{namespace}"), name), type_name

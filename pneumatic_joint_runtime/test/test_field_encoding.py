"""The canonical encoding of a message's fields: every field counts, no two values collide."""

import copy

import pytest
from sensor_msgs.msg import JointState

from pneumatic_joint_runtime.field_encoding import field_encoder


def joint_state() -> JointState:
    msg = JointState(name=["a", "bc"], position=[0.5, -1.0], velocity=[2.0, 3.0], effort=[])
    msg.header.frame_id = "base"
    msg.header.stamp.sec, msg.header.stamp.nanosec = 5, 6
    return msg


CHANGES = [
    lambda m: setattr(m.header.stamp, "sec", 4),
    lambda m: setattr(m.header.stamp, "nanosec", 7),
    lambda m: setattr(m.header, "frame_id", "basE"),
    lambda m: setattr(m, "name", ["ab", "c"]),  # the same characters, another split
    lambda m: setattr(m, "name", ["a", "bc", ""]),
    lambda m: setattr(m, "position", [0.5, -1.0000000000000002]),
    lambda m: setattr(m, "velocity", [2.0]),
    lambda m: setattr(m, "effort", [0.0]),
]


@pytest.mark.parametrize("change", CHANGES)
def test_every_changed_field_value_changes_the_encoding(change):
    encode = field_encoder(JointState)
    changed = joint_state()
    change(changed)
    assert encode(changed) != encode(joint_state())


def test_equal_values_encode_equally_and_a_skipped_field_does_not_count():
    encode = field_encoder(JointState)
    assert encode(joint_state()) == encode(copy.deepcopy(joint_state()))
    without_effort = field_encoder(JointState, skip=("effort",))
    changed = joint_state()
    changed.effort = [1.0, 2.0]
    assert without_effort(changed) == without_effort(joint_state())


def test_the_moves_of_values_between_neighbouring_arrays_are_told_apart():
    encode = field_encoder(JointState)
    left, right = joint_state(), joint_state()
    left.position, left.velocity = [0.5, -1.0, 2.0], [3.0]
    right.position, right.velocity = [0.5, -1.0], [2.0, 3.0]
    assert encode(left) != encode(right)


class Wide:
    """A message class with a field type the encoding does not support."""

    @staticmethod
    def get_fields_and_field_types():
        return {"text": "wstring"}


def test_an_unsupported_field_type_is_refused_when_the_encoding_is_made():
    with pytest.raises(TypeError, match=r"Wide\.text: fields of type wstring"):
        field_encoder(Wide)


class Keyword:
    """A stand-in type whose field is named as a Python keyword (no slots: read by name)."""

    @staticmethod
    def get_fields_and_field_types() -> dict[str, str]:
        return {"from": "double"}


def test_a_field_name_that_is_no_attribute_path_is_refused_when_the_encoding_is_made():
    with pytest.raises(TypeError, match="'from' is not a Python attribute path"):
        field_encoder(Keyword)

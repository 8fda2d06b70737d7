"""The rclpy side of run membership: signed publishing, verified receiving, the counts."""

from types import SimpleNamespace

from pneumatic_joint_msgs.msg import PlantState, ValveCommand
from pneumatic_joint_runtime.diagnostics import OK, WARN
from pneumatic_joint_runtime.member_topics import StackMembership, type_name
from pneumatic_joint_runtime.membership import KEY_BYTES, MAC_BYTES

KEY = bytes(range(KEY_BYTES))


class Wire:
    """A node whose publishers keep what they are given (the bytes a signed one sends)."""

    def __init__(self) -> None:
        self.sent: list = []

    def create_publisher(self, _msg_type, _topic, _qos):
        return SimpleNamespace(publish=self.sent.append, topic_name="t")


def membership(key=KEY):
    lines: list[str] = []
    logger = SimpleNamespace(info=lines.append, warning=lines.append)
    return StackMembership(key, logger, "k"), lines


def test_a_signed_message_is_received_whole_and_a_changed_one_is_refused_and_counted():
    member, lines = membership()
    wire = Wire()
    publisher = member.publisher(wire, PlantState, "plant_state", 10)
    state = PlantState(source=3, step=7, epoch=2, controller=9, angle=0.25)
    state.header.frame_id = "default_joint"
    publisher.publish(state)
    publisher.publish(state)
    assert publisher.topic_name == "t"  # the rest is the rclpy publisher's
    data = wire.sent[0]
    assert isinstance(data, bytes)
    receive = member.receiver(PlantState, "plant state")
    got = receive(data + b"\x00\x00\x00")  # as Fast DDS pads it for another process
    assert (got.source, got.step, got.epoch, got.controller, got.angle,
            got.header.frame_id) == (3, 7, 2, 9, 0.25, "default_joint")
    changed = bytearray(data)
    changed[-MAC_BYTES - 1] ^= 1  # the last byte before the MAC: timing_mode
    assert receive(bytes(changed)) is None
    assert receive(bytes(data[:-1])) is None
    assert receive.refused == 2 and member.refused() == 2
    assert lines == ["ignored a plant state without a valid MAC: not a member of this stack (a "
                     "process without its key file, or another stack's) (1 so far)"]


def test_another_stacks_or_another_types_messages_are_refused():
    member, _ = membership()
    other, _ = membership(bytes(KEY_BYTES))
    wire = Wire()
    other.publisher(wire, ValveCommand, "valve_command", 10).publish(ValveCommand(step=1))
    member.publisher(wire, PlantState, "plant_state", 10).publish(PlantState(step=1))
    assert member.receiver(ValveCommand, "command")(wire.sent[0]) is None  # another key
    assert member.receiver(ValveCommand, "command")(wire.sent[1]) is None  # another type
    assert type_name(ValveCommand) == "pneumatic_joint_msgs/msg/ValveCommand"


def test_refusals_are_logged_the_first_time_then_every_1000th_and_reported():
    member, lines = membership()
    receive = member.receiver(ValveCommand, "command")
    assert member.status().level == OK
    for _ in range(2001):
        receive(b"\x00\x01\x00\x00" + bytes(40))
    assert len(lines) == 3 and "(1001 so far)" in lines[1]
    status = member.status()
    assert status.level == WARN and "2001 messages" in status.message
    assert status.values["refused_messages"] == 2001
    assert member.status().level == OK  # none since the last report


def test_with_authenticate_off_the_publishers_and_subscriptions_are_rclpys():
    member, _ = membership(None)
    wire = Wire()
    member.publisher(wire, PlantState, "plant_state", 10).publish(PlantState(step=4))
    assert isinstance(wire.sent[0], PlantState)  # the message object, no MAC
    assert member.receiver(PlantState, "plant state") is None
    assert member.status().level == WARN and not member.authenticated

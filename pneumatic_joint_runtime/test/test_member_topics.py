"""The rclpy side of run membership: signed publishing, verified receiving, the counts."""

import copy
from types import SimpleNamespace

from rclpy.serialization import serialize_message

from pneumatic_joint_msgs.msg import PlantState, ValveCommand
from pneumatic_joint_runtime.diagnostics import OK, WARN
from pneumatic_joint_runtime.member_topics import StackMembership, verify_serialized
from pneumatic_joint_runtime.membership import KEY_BYTES, MAC_BYTES, type_name

KEY = bytes(range(KEY_BYTES))


class Wire:
    """A node whose publishers keep what they are given (the messages a signed one sends)."""

    def __init__(self) -> None:
        self.sent: list = []

    def create_publisher(self, _msg_type, _topic, _qos):
        return SimpleNamespace(publish=lambda msg: self.sent.append(copy.deepcopy(msg)),
                               topic_name="t")


def membership(key=KEY):
    lines: list[str] = []
    logger = SimpleNamespace(info=lines.append, warning=lines.append)
    return StackMembership(key, logger, "k"), lines


def test_a_signed_message_is_received_whole_and_a_changed_one_is_refused_and_counted():
    member, lines = membership()
    wire = Wire()
    publisher = member.publisher(wire, PlantState, "plant_state", 10)
    state = PlantState(source=3, step=7, epoch=2, controller=9, name=["joint"], angle=[0.25])
    state.header.frame_id = "default_joint"
    publisher.publish(state)
    assert publisher.topic_name == "t"  # the rest is the rclpy publisher's
    sent = wire.sent[0]
    assert sent.mac.tobytes() != bytes(MAC_BYTES)
    receive = member.receiver(PlantState, "plant state")
    assert receive(sent) is sent
    changed = copy.deepcopy(sent)
    changed.timing_mode = 1
    assert receive(changed) is None
    copied = copy.deepcopy(sent)
    copied.step += 1  # a forger that copies every field it reads, the MAC included
    assert receive(copied) is None
    assert receive.refused == 2 and member.refused() == 2
    assert lines == ["ignored a plant state without a valid MAC: not a member of this stack (a "
                     "process without its key file, or another stack's) (1 so far)"]


def test_another_stacks_or_another_types_messages_are_refused():
    member, _ = membership()
    other, _ = membership(bytes(KEY_BYTES))
    wire = Wire()
    other.publisher(wire, ValveCommand, "valve_command", 10).publish(ValveCommand(step=1))
    assert member.receiver(ValveCommand, "command")(wire.sent[0]) is None  # another key
    assert type_name(ValveCommand) == "pneumatic_joint_msgs/msg/ValveCommand"


def test_the_recorder_check_of_serialized_bytes():
    member, _ = membership()
    wire = Wire()
    member.publisher(wire, ValveCommand, "valve_command", 10).publish(ValveCommand(step=1))
    data = serialize_message(wire.sent[0])
    signer = member.signer(ValveCommand)
    assert verify_serialized(signer, data, ValveCommand)
    assert not verify_serialized(signer, serialize_message(ValveCommand(step=1)), ValveCommand)
    assert not verify_serialized(signer, data[:7], ValveCommand)  # does not deserialize


def test_refusals_are_logged_the_first_time_then_every_1000th_and_reported():
    member, lines = membership()
    receive = member.receiver(ValveCommand, "command")
    assert member.status().level == OK
    for _ in range(2001):
        receive(ValveCommand())
    assert len(lines) == 3 and "(1001 so far)" in lines[1]
    status = member.status()
    assert status.level == WARN and "2001 messages" in status.message
    assert status.values["refused_messages"] == 2001
    assert member.status().level == OK  # none since the last report


def test_with_authenticate_off_the_publishers_and_subscriptions_are_rclpys():
    member, _ = membership(None)
    wire = Wire()
    member.publisher(wire, PlantState, "plant_state", 10).publish(PlantState(step=4))
    assert wire.sent[0].mac.tobytes() == bytes(MAC_BYTES)  # no MAC
    assert member.receiver(PlantState, "plant state") is None
    assert member.status().level == WARN and not member.authenticated

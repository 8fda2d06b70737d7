"""The lockstep nodes' message loop: every message, in order, on its own thread."""

from __future__ import annotations

import threading
import time

import pytest
from rclpy.node import Node
from std_msgs.msg import UInt64

from pneumatic_joint_sim.message_loop import WAKE_PERIOD_NS, MessageLoop
from pneumatic_joint_sim.topic_qos import STREAM_PUBLISHER_QOS, TRIAL_QOS

pytestmark = pytest.mark.integration


def test_every_message_in_order_a_failing_one_is_logged_and_the_loop_goes_on(ros_context):
    """300 messages through DDS: all handled, in publication order, on the loop's thread
    (not the caller's); the one whose handling raises is skipped, the rest go on; stop()
    ends the thread within a wake period."""
    sender = Node("loop_sender", context=ros_context)
    receiver = Node("loop_receiver", context=ros_context)
    handled, threads = [], set()
    done = threading.Event()

    def handle(msg: UInt64) -> None:
        threads.add(threading.current_thread().name)
        if msg.data == 7:
            raise ValueError("a message the node cannot use")
        handled.append(msg.data)
        if msg.data == 299:
            done.set()

    loop = MessageLoop(receiver, UInt64, "loop_test", TRIAL_QOS, handle)
    try:
        loop.start()
        pub = sender.create_publisher(UInt64, "loop_test", STREAM_PUBLISHER_QOS)
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() < 1:
            assert time.monotonic() < deadline, "the loop's subscription was not matched"
            time.sleep(0.05)
        for i in range(300):
            pub.publish(UInt64(data=i))
        assert done.wait(30.0), f"handled {len(handled)} of 300"
    finally:
        stopped = time.monotonic()
        loop.stop()
        stop_time = time.monotonic() - stopped
        sender.destroy_node()
        receiver.destroy_node()
    assert handled == [i for i in range(300) if i != 7]
    assert threads == {"message-loop loop_test"}
    assert not loop._thread.is_alive()
    assert stop_time < 2 * WAKE_PERIOD_NS / 1e9 + 0.5

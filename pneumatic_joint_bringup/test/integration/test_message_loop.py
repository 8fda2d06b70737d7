"""The lockstep nodes' message loop: every message, in order, on its own thread."""

from __future__ import annotations

import itertools
import threading
import time

import pytest
from rclpy.node import Node
from std_msgs.msg import UInt64

from pneumatic_joint_runtime.message_loop import WAKE_PERIOD, MessageLoop
from pneumatic_joint_runtime.topic_qos import STREAM_PUBLISHER_QOS, TRIAL_QOS

pytestmark = pytest.mark.integration


def matched_publisher(node: Node, topic: str):
    """A UInt64 publisher of ``node`` on ``topic``, once the loop's subscription matched it."""
    pub = node.create_publisher(UInt64, topic, STREAM_PUBLISHER_QOS)
    deadline = time.monotonic() + 30.0
    while pub.get_subscription_count() < 1:
        assert time.monotonic() < deadline, "the loop's subscription was not matched"
        time.sleep(0.05)
    return pub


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
        pub = matched_publisher(sender, "loop_test")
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
    assert stop_time < 2 * WAKE_PERIOD + 0.5


def test_on_wake_runs_without_messages_as_a_watchdog(ros_context):
    """No publisher at all: the loop still wakes every wake_period and calls on_wake (the
    realtime controller's plant watchdog runs there)."""
    node = Node("loop_watchdog", context=ros_context)
    wakes = []
    loop = MessageLoop(node, UInt64, "loop_silent", TRIAL_QOS, lambda _msg: None,
                       wake_period=0.005, on_wake=lambda: wakes.append(time.monotonic()))
    try:
        loop.start()
        # 20 wakes take 0.1 s at 5 ms; 2 s is a generous bound under load, and far below
        # the 2 s that the default wake period (0.1 s) would need.
        deadline = time.monotonic() + 2.0
        while len(wakes) < 20:
            assert time.monotonic() < deadline, f"on_wake called {len(wakes)} times in 2 s"
            time.sleep(0.01)
    finally:
        loop.stop()
        node.destroy_node()
    assert not loop._thread.is_alive()


def test_a_batching_loop_takes_what_queued_during_its_pause_in_one_wake(ros_context):
    """batch_period: after the first message the loop pauses 0.1 s; the 20 messages sent
    meanwhile, 1 ms apart (the publisher sleeps, so the loop's thread could take each at
    once), are handled, in order, after at most three wake-ups instead of one each."""
    sender = Node("batch_sender", context=ros_context)
    receiver = Node("batch_receiver", context=ros_context)
    handled, wakes = [], []
    loop = MessageLoop(receiver, UInt64, "loop_batch", TRIAL_QOS,
                       lambda msg: handled.append(msg.data), on_wake=lambda: wakes.append(
                           len(handled)), batch_period=WAKE_PERIOD)
    try:
        loop.start()
        pub = matched_publisher(sender, "loop_batch")
        deadline = time.monotonic() + 30.0
        pub.publish(UInt64(data=0))
        while not handled:
            assert time.monotonic() < deadline, "the first message was not handled"
            time.sleep(0.001)
        first_wakes = len(wakes)
        for i in range(1, 21):
            pub.publish(UInt64(data=i))
            time.sleep(0.001)
        while len(handled) < 21:
            assert time.monotonic() < deadline, f"handled {len(handled)} of 21"
            time.sleep(0.01)
    finally:
        loop.stop()
        sender.destroy_node()
        receiver.destroy_node()
    assert handled == list(range(21))
    # The wake-ups that brought messages of the 20 (each raised the count handled).
    counts = wakes[first_wakes - 1:]
    assert sum(b > a for a, b in itertools.pairwise(counts)) <= 3, counts


def test_a_wake_or_batch_period_out_of_range_is_refused(ros_context):
    node = Node("loop_bad_wake", context=ros_context)
    try:
        for bad in (0.0, -1.0, 1.0):
            with pytest.raises(ValueError, match="wake_period"):
                MessageLoop(node, UInt64, "loop_bad", TRIAL_QOS, lambda _msg: None,
                            wake_period=bad)
        for bad in (-0.01, 1.0):
            with pytest.raises(ValueError, match="batch_period"):
                MessageLoop(node, UInt64, "loop_bad", TRIAL_QOS, lambda _msg: None,
                            batch_period=bad)
    finally:
        node.destroy_node()

"""The reorder buffer releases messages in log-time order, each with its own log time."""

from __future__ import annotations

from pneumatic_joint_recorder.log_order import LogTimeOrder


def released(messages) -> list[tuple[str, int]]:
    return [(m.topic, m.log_time) for m in messages]


def test_two_queues_taken_one_after_the_other_come_out_interleaved_by_log_time():
    order = LogTimeOrder()
    for t in (10, 30, 50):  # the first topic's queue
        order.push("/a", b"a", t, t - 1)
    for t in (20, 40, 60):  # then the second's
        order.push("/b", b"b", t, t - 1)
    assert released(order.release(45)) == [("/a", 10), ("/b", 20), ("/a", 30), ("/b", 40)]
    assert len(order) == 2
    assert released(order.drain()) == [("/a", 50), ("/b", 60)]
    assert order.moved == 0


def test_equal_log_times_keep_the_taking_order_and_the_payloads():
    order = LogTimeOrder()
    order.push("/b", b"first", 5, 1)
    order.push("/a", b"second", 5, 2)
    assert [(m.topic, m.data, m.publish_time) for m in order.drain()] \
        == [("/b", b"first", 1), ("/a", b"second", 2)]


def test_a_message_behind_what_was_released_goes_out_at_the_last_log_time():
    order = LogTimeOrder()
    order.push("/a", b"", 100, 100)
    assert released(order.release(101)) == [("/a", 100)]
    order.push("/b", b"", 70, 70)  # taken too late
    order.push("/a", b"", 120, 120)
    assert released(order.drain()) == [("/b", 100), ("/a", 120)]
    assert (order.moved, order.moved_by_max) == (1, 30)


def test_clear_forgets_what_is_held():
    order = LogTimeOrder()
    order.push("/a", b"", 1, 1)
    order.push("/a", b"", 2, 2)
    assert order.clear() == 2
    assert len(order) == 0 and released(order.drain()) == []

"""The one sender a receiver follows: the first source, until it is silent or gone."""

from types import SimpleNamespace

from pneumatic_joint_runtime.message_source import MessageSource

SILENCE = 2.0  # above the floor MIN_SILENCE
A, B = 0x1111, 0x2222


def follower(others_present: list[bool]):
    lines: list[str] = []
    logger = SimpleNamespace(info=lines.append, warning=lines.append)
    return MessageSource(lambda: SILENCE, lambda: others_present[0], "command",
                         logger), lines


def test_the_first_source_is_followed_and_a_second_is_ignored_while_both_publish():
    source, lines = follower([True])
    assert source.accept(A, 0.0) and source.source == A
    assert not source.accept(B, 0.1)  # another publisher answers the same states
    assert source.accept(A, 0.2)
    for i in range(2000):  # 1 kHz of both, for 2 s
        now = 0.2 + i * 1e-3
        assert source.accept(A, now) and not source.accept(B, now)
    assert source.foreign == 2001 and source.source == A
    assert len(lines) == 3  # the first foreign command, then one line per 1000


def test_a_source_silent_longer_than_the_timeout_is_replaced():
    source, lines = follower([True])
    assert source.accept(A, 0.0)
    assert not source.accept(B, SILENCE)  # silent for exactly the limit: still followed
    assert source.accept(B, SILENCE + 0.01)  # a restarted controller, the old one killed
    assert source.source == B and not source.accept(A, SILENCE + 0.02)
    assert "is gone" in lines[-1]


def test_a_source_gone_from_the_graph_is_replaced_after_min_silence():
    present = [True]
    source, _ = follower(present)
    assert source.accept(A, 0.0)
    present[0] = False  # the topic has one publisher left: the old controller stopped
    assert not source.accept(B, 0.5)  # (or B's first message beat the graph to it)
    assert source.accept(B, 1.01) and source.source == B  # silent for MIN_SILENCE: gone

"""The realtime watchdog's silence, counted in the listener's waking time."""

from __future__ import annotations

import pytest

from pneumatic_joint_runtime.silence_watchdog import SilenceWatchdog

PERIOD = 1e-3


def test_a_dead_talker_is_noticed_at_the_wake_rate():
    watch = SilenceWatchdog(max_step=5 * PERIOD)
    watch.heard(0.0)
    silent = [watch.wake(k * PERIOD) for k in range(1, 22)]
    assert silent[19] == pytest.approx(20 * PERIOD)  # 20 ms after the last message
    assert silent[20] > 0.02  # a 20 ms watchdog fires on the 21st wake-up


def test_a_pause_of_the_listener_counts_as_max_step():
    """The machine paused the listener for 100 ms (and the talker with it): that is no
    evidence against the talker, only the periods awake are."""
    watch = SilenceWatchdog(max_step=5 * PERIOD)
    watch.heard(0.0)
    assert watch.wake(PERIOD) == pytest.approx(PERIOD)
    assert watch.wake(0.101) == pytest.approx(6 * PERIOD)  # 100 ms paused: +5 ms
    assert watch.wake(0.102) == pytest.approx(7 * PERIOD)
    watch.heard(0.1025)  # the talker's queued message: the silence is over
    assert watch.wake(0.103) == pytest.approx(0.0005)


def test_before_any_message_and_bad_steps():
    watch = SilenceWatchdog(max_step=PERIOD)
    assert watch.wake(5.0) == 0.0  # the first wake-up starts the count
    assert watch.wake(4.0) == 0.0  # a clock going back adds nothing
    for bad in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="max_step"):
            SilenceWatchdog(bad)
